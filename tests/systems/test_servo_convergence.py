"""The servo stops once the means of rho_bar and |phi_bar| over the last CONVERGE_FRAMES frames
are within its tolerances: a single frame read near the target (noisy corners) does not stop
it, readings that straddle the tolerance do."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from pydrake.common.value import AbstractValue

from pushviz_drake.core.selection import select_task
from pushviz_drake.core.unicycle import pose_matrix
from pushviz_drake.perception.features import ImageFeatures
from pushviz_drake.scenario_io import load_scenario
from pushviz_drake.systems.controller import (
    CONVERGE_FRAMES,
    SelectionStatus,
    SelectorParams,
    ServoParams,
    VisualServoController,
)

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
BOX = np.array([[-0.4, -0.2], [0.4, -0.2], [0.4, 0.2], [-0.4, 0.2]])
#: A metric image (1 px per mm) of the object at a planar pose.
SCALE = np.diag([1000.0, 1000.0, 1.0])


def _features(x, y, yaw):
    return ImageFeatures(valid=True, object_homography=SCALE @ pose_matrix((x, y, yaw)))


def _servo():
    scenario = load_scenario(EXAMPLES / "khepera_fig12.yaml")
    target = _features(0.0, 0.0, 0.0)
    servo = VisualServoController(params=ServoParams.from_scenario(scenario),
                                  target_features=target)
    settings = SelectorParams.from_scenario(scenario, pusher_radius=0.065).select_task_settings()
    far = _features(-0.3, 0.0, 0.0)
    selection = select_task(far.object_homography, target.object_homography, BOX, **settings)
    context = servo.CreateDefaultContext()
    servo.get_input_port(1).FixValue(context, AbstractValue.Make(
        SelectionStatus(selection=selection, count=1, final=True)))
    return servo, context, far


def _frame(servo, context, features) -> bool:
    """One camera frame: the features in, the periodic update applied; converged after it."""
    servo.get_input_port(0).FixValue(context, AbstractValue.Make(features))
    context.SetDiscreteState(servo.EvalUniquePeriodicDiscreteUpdate(context).value())
    return servo.get_output_port(0).Eval(context).converged


def test_one_frame_at_the_target_among_frames_away_from_it_does_not_stop_the_servo():
    servo, context, far = _servo()
    at_target = _features(0.0, 0.0, 0.0)
    assert not _frame(servo, context, far)
    # A frame read at the target, then the object where it really is (30 cm short): no stop.
    assert not _frame(servo, context, at_target)
    assert not _frame(servo, context, far)
    # At the target frame after frame: the stop comes with the CONVERGE_FRAMES-th.
    stopped = [_frame(servo, context, at_target) for _ in range(CONVERGE_FRAMES)]
    assert stopped == [False] * (CONVERGE_FRAMES - 1) + [True]
    # Latched: the object seen away again does not restart the servo.
    assert _frame(servo, context, far)
    assert servo.get_output_port(0).Eval(context).command.v == 0.0
    assert math.isfinite(servo.get_output_port(0).Eval(context).lyapunov)


def test_readings_that_straddle_the_tolerance_stop_the_servo_on_their_mean():
    servo, context, far = _servo()
    tolerance = ServoParams.from_scenario(
        load_scenario(EXAMPLES / "khepera_fig12.yaml")).rho_tolerance  # px, 1 px per mm here
    # The object 0.5 mm inside the tolerance, read 1.5 mm either side of it in turn: every
    # other frame alone is beyond the tolerance.
    offsets = [(tolerance - 0.5 + (1.5 if k % 2 else -1.5)) / 1000.0 for k in range(12)]
    stopped = [_frame(servo, context, _features(-d, 0.0, 0.0)) for d in offsets]
    assert any(stopped)
    assert stopped.index(True) <= CONVERGE_FRAMES
