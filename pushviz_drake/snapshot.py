"""Snapshots: the scenario camera's rendered image of a static scene (``pushviz snapshot``).

:func:`snapshot` renders what the scenario's camera sees with the object at its target (or
initial) pose, with or without the robots at their start poses, through the same renderer as
the run (:func:`pushviz_drake.scene.builder.render_image`; no image faults). The default, the
target pose without the robots, is exactly the target image a run renders for itself
(:func:`pushviz_drake.station.target_observation`), so the PNG written by :func:`write_png`
can be given as ``object.target_image`` in place of ``object.target_pose``: the task stated as
an image, as with a real camera.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from pushviz_drake.scenario import Scenario

#: The poses a snapshot can show the object at.
POSES = ("target", "initial")


def snapshot(scenario: Scenario, *, pose: str = "target", robots: bool | None = None
             ) -> np.ndarray:
    """The camera's RGB image (H, W, 3) uint8 with the object at ``pose`` (``"target"``:
    ``object.target_pose``; ``"initial"``: ``object.initial_pose``) and, with ``robots``
    (default: only for the initial pose), the robots at their start poses.

    Raises ScenarioError naming the pose field when the object at that pose is not entirely
    in the image (or, with ``robots``, the robot kind's start checks fail), and
    TargetImageError when a target snapshot shows no detectable object (it could not serve
    as a target image).
    """
    from pushviz_drake.robots import robot_kind  # noqa: PLC0415
    from pushviz_drake.scene.builder import render_image  # noqa: PLC0415
    from pushviz_drake.scene.camera import pinhole_camera  # noqa: PLC0415
    from pushviz_drake.scene.object_model import footprint_vertices  # noqa: PLC0415
    from pushviz_drake.station import require_in_view  # noqa: PLC0415

    if pose not in POSES:
        raise ValueError(f"pose: one of {', '.join(POSES)}, not {pose!r}")
    robots = pose == "initial" if robots is None else bool(robots)
    field_name = f"object.{pose}_pose"
    footprint = footprint_vertices(scenario.object)
    require_in_view(scenario, footprint, field_name)
    if robots:
        robot_kind(scenario).check_start(scenario, footprint, pinhole_camera(scenario))
    image = render_image(scenario, object_pose=getattr(scenario.object, f"{pose}_pose"),
                         pushers=robots)
    if pose == "target" and not robots:
        from pushviz_drake.controller import target_features  # noqa: PLC0415

        # The same check as a run's: the image must show the object's markers.
        plain = dataclasses.replace(
            scenario, object=dataclasses.replace(scenario.object, target_image=""))
        target_features(plain, image)
    return image


def write_png(image: np.ndarray, path: str | Path) -> None:
    """Write an RGB uint8 image as a lossless PNG (``load_rgb`` reads it back unchanged).
    Raises OSError when the file cannot be written."""
    import cv2  # noqa: PLC0415

    ok, data = cv2.imencode(".png", cv2.cvtColor(np.asarray(image, dtype=np.uint8),
                                                 cv2.COLOR_RGB2BGR))
    if not ok:
        raise OSError(f"{path}: PNG encoding failed")
    Path(path).write_bytes(data.tobytes())
