"""Snapshots: the scenario camera's rendered image of a static scene (``pushviz snapshot``).

:func:`snapshot` renders what the scenario's camera sees with the object at its target (or
initial) pose, with or without the robots at their start poses, through the same renderer as
the run (:func:`pushviz_drake.scene.builder.render_image`; no image faults). The default, the
target pose without the robots, is exactly the target image a run renders for itself
(:func:`pushviz_drake.station.target_observation`), so the PNG written by :func:`write_png`
(lossless; from :mod:`pushviz_drake.perception.images`) can be given as
``object.target_image`` in place of ``object.target_pose``: the task stated as an image, as
with a real camera.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from pushviz_drake.perception.images import write_png
from pushviz_drake.scenario import Scenario

__all__ = ["POSES", "snapshot", "write_png"]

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

