"""The FeatureFilter system: its frame clock, the delay it measures from the time stamps, and
that a frame is used in the interval it arrives in (no frame of delay added)."""

import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from pushviz_drake.core.alpha_beta import AlphaBetaGains
from pushviz_drake.perception.feature_filter import FeatureFilterParams
from pushviz_drake.perception.features import ImageFeatures, PusherFeatures
from pushviz_drake.systems.feature_filter import FeatureFilter

PERIOD = 0.1
FOOTPRINT = np.array([[-0.4, -0.2], [0.4, -0.2], [0.4, 0.2], [-0.4, 0.2]])


def _features(x: float, capture_time: float) -> ImageFeatures:
    H = np.array([[1000.0, 0.0, x], [0.0, 1000.0, -400.0], [0.0, 0.0, 1.0]])
    pusher = PusherFeatures(valid=True, position=np.array([x, -700.0]),
                            heading=np.array([0.0, 1.0]))
    return ImageFeatures(valid=True, object_homography=H, centre=np.array([x, -400.0]),
                         pushers=(pusher, pusher), capture_time=capture_time)


def _simulate(params, frames, x_of, delay_frames=0):
    builder = DiagramBuilder()
    system = builder.AddSystem(FeatureFilter(period=PERIOD, footprint=FOOTPRINT, params=params))
    simulator = Simulator(builder.Build())
    root = simulator.get_mutable_context()
    context = system.GetMyMutableContextFromRoot(root)
    system.get_input_port().FixValue(context, ImageFeatures())
    outputs = []
    for k in range(frames):
        # As in a diagram: the source's frame k appears with the update at k * PERIOD, so
        # the filter's update then still reads frame k - 1.
        simulator.AdvanceTo(k * PERIOD + 1e-4)
        captured = (k - delay_frames) * PERIOD
        system.get_input_port().FixValue(context, _features(x_of(captured), captured))
        outputs.append((system.filter_state(context), system.get_output_port().Eval(context)))
    return outputs


def test_unit_gains_pass_each_frame_on_as_it_arrives():
    params = FeatureFilterParams(gains=AlphaBetaGains(alpha=1.0, beta=1.0), timeout=0.0)
    for k, (state, out) in enumerate(_simulate(params, 8, lambda t: 600.0 + 50.0 * t)):
        assert state.clock == pytest.approx(k * PERIOD)
        assert out.valid and out.centre == pytest.approx([600.0 + 5.0 * k, -400.0], abs=1e-9)
        assert out.pushers[1].heading == pytest.approx([0.0, 1.0], abs=1e-12)


def test_the_delay_is_measured_and_compensated():
    # Frames three periods old (0.3 s): the filter measures 0.3 s and, compensating,
    # hands on the object where it is at the clock (50 px/s: 15 px ahead of the frame).
    params = FeatureFilterParams(compensate=True)
    outputs = _simulate(params, 40, lambda t: 600.0 + 50.0 * t, delay_frames=3)
    state, out = outputs[-1]
    assert state.delay == pytest.approx(0.3, abs=1e-9)
    assert out.capture_time == pytest.approx(3.9)
    assert out.centre[0] == pytest.approx(600.0 + 50.0 * 3.9, abs=0.1)
    assert out.pushers[0].position[0] == pytest.approx(600.0 + 50.0 * 3.9, abs=0.1)
    assert math.isclose(out.pushers[0].heading[1], 1.0, abs_tol=1e-9)
