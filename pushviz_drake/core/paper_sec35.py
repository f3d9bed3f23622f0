"""The paper's Sec. 3.5 illustrative scenario: gains, camera, start, target and printed numbers.

Used as the defaults of ``pushviz check-gains`` and by its tests.
"""

from __future__ import annotations

import math

from pushviz_drake.core.camera_model import PinholeCamera
from pushviz_drake.core.control_law import Gains
from pushviz_drake.core.stability_bounds import PlanarPose, TBounds, Workspace
from pushviz_drake.core.stability_conditions import PaperReference

PAPER_SEC35_GAINS = Gains(k_rho=0.2, k_alpha=0.7, k_phi=0.4)
"""Gains of Sec. 3.5."""

PAPER_SEC35_FOCAL_LENGTH = 6e-3
"""Focal length of Sec. 3.5 (m)."""

PAPER_SEC35_PIXEL_PITCH = 8e-6
"""Pixel pitch (m) we assume for Sec. 3.5 (the paper gives none): fx = fy = 6 mm / 8 um = 750 px.

The 640 x 640 image then sees the whole default workspace, and T_rho (proportional to fx, the
only T that depends on it) comes out close to the paper's 0.22-0.25 px/mm."""

PAPER_SEC35_CAMERA_POSITION = (-2.0, 1.0, 2.0)
"""Camera position of Sec. 3.5 (m)."""

PAPER_SEC35_LOOK_AT = (-0.25, 0.5, 0.0)
"""Our reading of the camera orientation of Sec. 3.5: aimed at the midpoint of start and target.

The printed "orientation angles (-20, -10, 0) deg" come without a convention or a reference
orientation. Applied (as x-y-z Euler angles, about world or camera axes, either order) to a
nadir camera or to a horizontal one, they leave both object and target outside a 750 px / 640 px
image; applied as an offset to a camera already aimed at the target or at the object, some
conventions see both, some do not. We keep the sense of the scenario (a camera above and beside
the workspace looking at object and target) and aim it at the centre of the task, roll 0."""

PAPER_SEC35_START = PlanarPose(-0.5, 1.0, math.radians(45.0))
"""Object start of Sec. 3.5: (-500, 1000) mm, phi = 45 deg (target yaw 0)."""

PAPER_SEC35_TARGET = PlanarPose(0.0, 0.0, 0.0)
"""Target of Sec. 3.5: the origin."""

PAPER_SEC35_WORKSPACE = Workspace(
    x_range=(-0.6, 0.1), y_range=(-0.1, 1.1), yaw_range=(math.radians(-45.0), math.radians(90.0)),
    target=PAPER_SEC35_TARGET, start=PAPER_SEC35_START,
)
"""Our workspace for Sec. 3.5: the box around start and target with a 0.1 m margin, yaw from
-45 to 90 deg (the run goes from 45 deg to 0 and may overshoot)."""

PAPER_SEC35_REFERENCE = PaperReference(
    bounds=TBounds(T_rho=(0.223, 0.247), T_alpha=(0.885, 1.070), T_phi=(0.888, 1.043),
                   T_0=(2.546, 5.193)),
    lambda_max_P=0.733,
    note="Sec. 3.5 prints these bounds along its run and lambda_max(P) = 0.733, and states "
    "that (26) and (30) hold",
)
"""The numbers printed in Sec. 3.5 (T_rho in px/mm, T_0 in the paper's unspecified unit)."""


def paper_sec35_camera(pixel_pitch: float = PAPER_SEC35_PIXEL_PITCH) -> PinholeCamera:
    """The Sec. 3.5 camera: 6 mm focal length, 640 x 640 px, at (-2, 1, 2) m (see above)."""
    f_px = PAPER_SEC35_FOCAL_LENGTH / pixel_pitch
    return PinholeCamera.from_look_at(
        position=PAPER_SEC35_CAMERA_POSITION, look_at=PAPER_SEC35_LOOK_AT, roll=0.0,
        width=640, height=640, fx=f_px, fy=f_px,
    )
