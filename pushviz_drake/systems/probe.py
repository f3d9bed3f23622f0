"""Ground-truth probe for evaluation and plots (plant side: never wired to the controller)."""

from __future__ import annotations

import math

from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.systems.framework import BasicVector, LeafSystem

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



def _wrap(angle: float) -> float:
    """Wrap to (-pi, pi]."""
    a = math.remainder(angle, 2.0 * math.pi)
    return math.pi if a == -math.pi else a


def planar_pose(X) -> tuple[float, float, float]:
    """(x, y, yaw) of a pydrake RigidTransform (yaw about +z, wrapped to (-pi, pi])."""
    R = X.rotation().matrix()
    return float(X.translation()[0]), float(X.translation()[1]), _wrap(
        math.atan2(R[1, 0], R[0, 0])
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


#: Layout of :class:`ArmContactProbe`'s output: contact pairs (point or hydroelastic) that
#: must never happen with the dual arm.
ARM_CONTACTS = ("arm_arm", "arm_table", "arm_object")


class ArmContactProbe(LeafSystem):
    """Contact results -> counts of forbidden arm contacts (evaluation only).

    .. pydrake_system::

        name: ArmContactProbe
        input_ports:
        - contact_results
        output_ports:
        - contacts

    - ``contact_results``: the plant's ``ContactResults``.
    - ``contacts`` (3,): ``ARM_CONTACTS``: pairs between two arm geometries (links, tools, the
      torso: self-collision, the arms touching each other), between an arm geometry and the
      table, and between an arm geometry other than a finger's contact tip and the object.

    ``categories``: geometry id -> "tip", "arm", "table", "object" (others are ignored).
    """

    def __init__(self, *, categories: dict):
        super().__init__()
        from pydrake.multibody.plant import ContactResults  # noqa: PLC0415

        self._categories = dict(categories)
        self._results = self.DeclareAbstractInputPort(
            name="contact_results", model_value=AbstractValue.Make(ContactResults())
        )
        self.DeclareVectorOutputPort(
            name="contacts",
            model_value=BasicVector(len(ARM_CONTACTS)),
            calc=self._calc,
            prerequisites_of_calc={self._results.ticket()},
        )

    def _pairs(self, results):
        for i in range(results.num_point_pair_contacts()):
            info = results.point_pair_contact_info(i)
            yield info.point_pair().id_A, info.point_pair().id_B
        for i in range(results.num_hydroelastic_contacts()):
            surface = results.hydroelastic_contact_info(i).contact_surface()
            yield surface.id_M(), surface.id_N()

    def _calc(self, context, output):
        counts = [0, 0, 0]
        for a, b in self._pairs(self._results.Eval(context)):
            pair = {self._categories.get(a, ""), self._categories.get(b, "")}
            arm_like = pair & {"arm", "tip"}
            if pair <= {"arm", "tip"} and len(self._categories.get(a, "")) and len(
                self._categories.get(b, "")
            ):
                counts[0] += 1
            elif arm_like and "table" in pair:
                counts[1] += 1
            elif "arm" in pair and "object" in pair:
                counts[2] += 1
        output.SetFromVector(counts)
