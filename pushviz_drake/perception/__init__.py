"""Marker layouts, OpenCV feature extraction, and pinhole models for projected mode."""
