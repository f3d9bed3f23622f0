"""What a run produced (any mode): :class:`RunResult`."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from pushviz_drake.scenario import Scenario
from pushviz_drake.systems.controller import CONTROLLER_TELEMETRY


@dataclass
class RunResult:
    """Everything a run produced. Arrays are sampled once per camera frame."""

    scenario: Scenario
    times: np.ndarray
    #: (N, 3) object (x, y, yaw) and (N, 2, 3) pushers, ground truth.
    object_poses: np.ndarray
    pusher_poses: np.ndarray
    #: (N, k) controller / adapter telemetry, columns as named.
    controller: np.ndarray
    adapter: np.ndarray
    controller_columns: tuple = CONTROLLER_TELEMETRY
    #: The robot kind's adapter columns (``RobotKind.telemetry_columns``).
    adapter_columns: tuple = ()
    #: Simulated and wall-clock time (s), and the number of camera frames processed.
    sim_time: float = 0.0
    wall_time: float = 0.0
    frames: int = 0
    #: Simulated time at which the servo reported convergence (None: never).
    converged_time: float | None = None
    #: How the run ended: "converged" (servo within tolerance), "stopped" (a stall with no
    #: re-selection left, or sight lost: robots halted), "infeasible" (the planner found no
    #: way to the target: robots never moved) or "timeout" (the scenario's duration ran out).
    termination: str = "timeout"
    #: For "stopped": "stalled", "lost sight" or "cannot move"; for "infeasible": "infeasible"
    #: (see core.approach.STOP_REASONS); else "".
    stop_reason: str = ""
    selection_message: str = ""
    selection: object | None = None
    #: Number of selections made (1 + the re-selections after stalls; with the ``auto``
    #: planner also one per new face).
    selections: int = 0
    #: The ``auto`` planner's final state (:class:`~pushviz_drake.core.manoeuvre.Manoeuvre`:
    #: the legs started, replans, planning time); None for ``paper``.
    manoeuvre: object | None = None
    target_image: np.ndarray | None = None
    #: (N, 2) object footprint in its own frame (m).
    footprint: np.ndarray | None = None
    metrics: dict = field(default_factory=dict)
    #: robots: dual_arm: (M, 3) forbidden arm contacts (``ARM_CONTACTS``) and (M, 2, 14) arm
    #: joint states [q, v], sampled every plant step; empty otherwise.
    arm_contacts: np.ndarray | None = None
    arm_states: np.ndarray | None = None

    def column(self, name: str) -> np.ndarray:
        """One telemetry column by name (controller first, then adapter)."""
        if name in self.controller_columns:
            return self.controller[:, self.controller_columns.index(name)]
        return self.adapter[:, self.adapter_columns.index(name)]
