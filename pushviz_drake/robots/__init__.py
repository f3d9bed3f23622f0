"""Robot kinds: the one place that maps a scenario's ``robots`` value to its implementation
(see :mod:`pushviz_drake.robots.base` for the interface). A new kind is a module here with a
:class:`~pushviz_drake.robots.base.RobotKind` subclass and one line in :data:`ROBOT_KINDS`."""

from __future__ import annotations

from pushviz_drake.robots.base import RobotKind
from pushviz_drake.robots.dual_arm import DualArm
from pushviz_drake.robots.khepera import Khepera

#: Every robot kind by its ``robots`` name.
ROBOT_KINDS: dict[str, RobotKind] = {kind.name: kind for kind in (Khepera(), DualArm())}


def robot_kind(scenario_or_name) -> RobotKind:
    """The robot kind of a Scenario (or of a ``robots`` name)."""
    name = getattr(scenario_or_name, "robots", scenario_or_name)
    try:
        return ROBOT_KINDS[name]
    except KeyError:
        raise ValueError(
            f"robots: {name!r} is not one of {', '.join(ROBOT_KINDS)}"
        ) from None
