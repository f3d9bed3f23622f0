"""Thin Drake LeafSystems over ``core`` and ``perception``: the controller's (feature
sources, selector, servo, pusher adapters with their shared push phases) and the station's
(projected camera, faults, ground-truth probes, the arms' differential IK)."""
