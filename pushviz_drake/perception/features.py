"""What a feature source (the OpenCV extractor, or the exact projection in projected mode)
hands to the controller side: image-frame measurements only.

All coordinates are in the right-handed image frame (x right, y up; pixel v negated), pixels.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from pushviz_drake.core.values import SharedValue


@dataclass(frozen=True)
class PusherFeatures(SharedValue):
    """One pusher's marker as seen in the image."""

    valid: bool = False
    #: (2,) image position of the pusher's top-face centre.
    position: np.ndarray = field(default_factory=lambda: np.zeros(2))
    #: (2,) unit image direction of the pusher's forward axis (+x of its body frame).
    heading: np.ndarray = field(default_factory=lambda: np.array([1.0, 0.0]))


@dataclass(frozen=True)
class ImageFeatures(SharedValue):
    """Object and pusher features of one image."""

    #: True when the object's markers gave a well-conditioned homography.
    valid: bool = False
    #: 3 x 3 map from object-frame top-face points (m) to image-frame points (px).
    object_homography: np.ndarray = field(default_factory=lambda: np.eye(3))
    #: (2,) image of the footprint centroid (the paper's G).
    centre: np.ndarray = field(default_factory=lambda: np.zeros(2))
    #: (N, 2) image of the footprint polygon (CCW in the image, since the camera is above).
    contour: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    #: Features of the left (index 0) and right (index 1) pusher.
    pushers: tuple[PusherFeatures, ...] = (PusherFeatures(), PusherFeatures())
    #: How many object markers were detected (diagnostics).
    num_object_markers: int = 0
    #: Root-mean-square reprojection error of the object's marker corners (px).
    reprojection_error: float = 0.0
    #: The marker corners these features were computed from: id -> (4, 2) pixel (u, v)
    #: corners, as detected (or projected). Lets a sensor-fault stage perturb the detections
    #: and recompute (see pushviz_drake.systems.faults).
    marker_corners: dict = field(default_factory=dict, compare=False)
    #: When the image these features come from was captured (s, the simulation clock; NaN:
    #: not known, e.g. a dropped frame). It travels with the image through the pipeline,
    #: so a consumer measures the delay as its own clock minus this.
    capture_time: float = math.nan
