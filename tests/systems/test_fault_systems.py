"""Fault systems on bare contexts: dropped frames, latency, corner noise, wheel override."""

import math
from dataclasses import replace

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from pushviz_drake.perception.extract import features_from_corners
from pushviz_drake.perception.features import ImageFeatures
from pushviz_drake.perception.markers import object_marker_layout, pusher_marker_layout
from pushviz_drake.systems.faults import FeatureFaults, WheelFaults

PERIOD = 0.1
FOOTPRINT = np.array([[-0.4, -0.2], [0.4, -0.2], [0.4, 0.2], [-0.4, 0.2]])


def _layouts():
    return dict(object_layout=object_marker_layout(FOOTPRINT), footprint=FOOTPRINT,
                pusher_layouts=(pusher_marker_layout(0, 0.065), pusher_marker_layout(1, 0.065)))


def _features(shift_px: float) -> ImageFeatures:
    """Features of the object seen 1000 px/m, centred at (640 + shift, 480)."""
    layouts = _layouts()
    corners = {}
    for marker_id, quad in layouts["object_layout"].corners_by_id().items():
        corners[marker_id] = np.column_stack([640 + shift_px + 1000 * quad[:, 0],
                                              480 - 1000 * quad[:, 1]])
    return features_from_corners(corners, **layouts)


def test_source_features_are_valid():
    f = _features(0.0)
    assert f.valid and f.centre == pytest.approx([640, -480], abs=1e-6)


def test_dropped_frames_are_invalid_and_others_pass_unchanged():
    system = FeatureFaults(period=PERIOD, seed=0, drop_rate=0.5, **_layouts())
    context = system.CreateDefaultContext()
    results = []
    for k in range(40):
        context.SetTime(k * PERIOD)
        system.get_input_port().FixValue(context, _features(float(k)))
        results.append(system.get_output_port().Eval(context))
    dropped = [not f.valid for f in results]
    assert 5 < sum(dropped) < 35
    for k, f in enumerate(results):
        if f.valid:
            assert f.centre[0] == pytest.approx(640 + k, abs=1e-6)


def test_latency_delays_by_whole_frames():
    builder = DiagramBuilder()
    frames = []
    faults = builder.AddSystem(FeatureFaults(period=PERIOD, seed=0, latency=0.3, **_layouts()))
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    faults_context = faults.GetMyMutableContextFromRoot(context)
    for k in range(1, 10):
        faults.get_input_port().FixValue(faults_context, _features(float(k)))
        simulator.AdvanceTo(k * PERIOD + 1e-4)  # the frame update at k * PERIOD has run
        frames.append(faults.get_output_port().Eval(faults_context))
    # The queue holds 3 frames and the output is its oldest entry: the features fixed 2 frames
    # ago. In a diagram the entry pushed at frame k is the source's frame k - 1 (the source
    # updates at the same time), which makes the 3 frames of 0.3 s.
    for k, f in zip(range(1, 10), frames, strict=True):
        if k <= 2:
            assert not f.valid
        else:
            assert f.valid and f.centre[0] == pytest.approx(640 + k - 2, abs=1e-6)


def test_corner_noise_moves_the_centre_by_about_its_sigma():
    system = FeatureFaults(period=PERIOD, seed=0, pixel_noise_px=1.0, **_layouts())
    context = system.CreateDefaultContext()
    system.get_input_port().FixValue(context, _features(0.0))
    offsets = []
    for k in range(60):
        context.SetTime(k * PERIOD)
        system.get_input_port().FixValue(context, _features(0.0))
        offsets.append(system.get_output_port().Eval(context).centre - [640, -480])
    offsets = np.array(offsets)
    rms = float(np.sqrt(np.mean(offsets**2)))
    assert 0.1 < rms < 1.0  # moved, and by less than one corner's noise (16 corners fit)
    assert np.abs(offsets.mean(axis=0)).max() < 0.3


def test_wheel_faults_back_one_robot_off_for_the_window():
    builder = DiagramBuilder()
    faults = builder.AddSystem(WheelFaults(robot=1, start=2.0, duration=1.5, speed=0.05,
                                           wheel_radius=0.025))
    for i in (0, 1):
        source = builder.AddSystem(ConstantVectorSource([3.0 + i, 4.0 + i]))
        builder.Connect(source.get_output_port(), faults.GetInputPort(f"wheel_speeds_in_{i}"))
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    sub = faults.GetMyContextFromRoot(context)
    for t, expected in ((1.9, [4.0, 5.0]), (2.0, [-2.0, -2.0]), (3.4, [-2.0, -2.0]),
                        (3.5, [4.0, 5.0])):
        context.SetTime(t)
        assert faults.GetOutputPort("wheel_speeds_1").Eval(sub) == pytest.approx(expected)
        assert faults.GetOutputPort("wheel_speeds_0").Eval(sub) == pytest.approx([3.0, 4.0])


def test_delayed_and_noisy_features_keep_their_capture_time():
    # The time stamp is when the image was taken: latency delays it with the image, and the
    # corner noise's recomputation keeps it.
    builder = DiagramBuilder()
    faults = builder.AddSystem(FeatureFaults(period=PERIOD, seed=0, latency=0.3,
                                             pixel_noise_px=1.0, **_layouts()))
    simulator = Simulator(builder.Build())
    context = faults.GetMyMutableContextFromRoot(simulator.get_mutable_context())
    for k in range(1, 8):
        faults.get_input_port().FixValue(
            context, replace(_features(float(k)), capture_time=k * PERIOD))
        simulator.AdvanceTo(k * PERIOD + 1e-4)
        out = faults.get_output_port().Eval(context)
        if k > 2:
            assert out.valid and out.capture_time == pytest.approx((k - 2) * PERIOD)


def test_the_corner_reader_stamps_features_with_the_frame_time():
    from pushviz_drake.perception.projected import SharedCorners  # noqa: PLC0415
    from pushviz_drake.systems.features import MarkerCornerReader  # noqa: PLC0415

    reader = MarkerCornerReader(**_layouts())
    context = reader.CreateDefaultContext()
    corners = _features(0.0).marker_corners
    reader.get_input_port().FixValue(context, SharedCorners(corners, capture_time=1.7))
    assert reader.get_output_port().Eval(context).capture_time == 1.7
    reader.get_input_port().FixValue(context, dict(corners))
    assert math.isnan(reader.get_output_port().Eval(context).capture_time)
