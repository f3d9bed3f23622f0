"""Ground-truth probe for evaluation and plots (plant side: never wired to the controller)."""

from __future__ import annotations

from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.systems.framework import BasicVector, LeafSystem

from pushviz_drake.scene.builder import planar_pose

#: Layout of the probe's output.
GROUND_TRUTH = (
    "object_x",
    "object_y",
    "object_yaw",
    "p0_x",
    "p0_y",
    "p0_yaw",
    "p1_x",
    "p1_y",
    "p1_yaw",
)


class GroundTruthProbe(LeafSystem):
    """Body poses -> planar poses (x, y, yaw) of the object and the pushers.

    .. pydrake_system::

        name: GroundTruthProbe
        input_ports:
        - body_poses
        output_ports:
        - planar_poses

    - ``body_poses``: the plant's ``body_poses`` output.
    - ``planar_poses`` (3 + 3 n,): object then each pusher, (m, m, rad).
    """

    def __init__(self, *, object_body_index, pusher_body_indices: tuple = ()):
        super().__init__()
        self._indices = (int(object_body_index), *(int(i) for i in pusher_body_indices))
        self._poses = self.DeclareAbstractInputPort(
            name="body_poses", model_value=AbstractValue.Make([RigidTransform()])
        )
        self.DeclareVectorOutputPort(
            name="planar_poses",
            model_value=BasicVector(3 * len(self._indices)),
            calc=self._calc,
            prerequisites_of_calc={self._poses.ticket()},
        )

    def _calc(self, context, output):
        poses = self._poses.Eval(context)
        output.SetFromVector([value for i in self._indices for value in planar_pose(poses[i])])
