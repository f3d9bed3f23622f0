"""The annotated video of the Fig. 12 run in docs/: ``pushviz servo`` on the camera frames of a
simulated rendered closed-loop run.

    python tools/make_servo_video.py [--scenario examples/khepera_fig12.yaml]
                                     [--out docs/servo_fig12.mp4] [--width 640] [--speed 2]

1. Simulates the scenario (rendered mode) frame by frame, keeping each camera image the
   controller's feature extractor read (frame k at t_k = k / rate_hz), until the pushers are
   done (plus a second) or the scenario's duration; also keeps the closed loop's adapter
   telemetry.
2. Runs the controller alone on those frames (:func:`pushviz_drake.servo.servo_footage`),
   annotates each (:func:`pushviz_drake.viz.annotate.annotate_frame`), downscales it to
   ``--width`` px and writes an MP4 (mp4v) played ``--speed`` times faster than real time.
3. Prints how many frames the servo's commands differ from the closed loop's (0 expected).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import cv2
import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.sensors import ImageRgba8U

from pushviz_drake.controller import MakePushController, target_features
from pushviz_drake.core.approach import Phase
from pushviz_drake.robots import robot_kind
from pushviz_drake.scenario_io import load_scenario
from pushviz_drake.servo import FootageServo
from pushviz_drake.station import MakePushStation, target_observation
from pushviz_drake.viz.annotate import annotate_frame

ROOT = Path(__file__).resolve().parents[1]


class ImageTap(LeafSystem):
    """Keeps the last camera image read at the feature extractor's own events (the same
    initialization and periodic unrestricted updates, period and offset one period, so the
    same event times and the same simultaneous batch): exactly the image it read. Sampling
    the camera at ``k / rate_hz`` instead differs in about one frame in five, where the
    rounding of the event times puts a plant step between the two."""

    def __init__(self, *, period: float):
        super().__init__()
        self._image = self.DeclareAbstractInputPort(
            name="color_image", model_value=AbstractValue.Make(ImageRgba8U()))
        self._state = self.DeclareAbstractState(AbstractValue.Make(ImageRgba8U()))
        self.DeclareInitializationUnrestrictedUpdateEvent(update=self._update)
        self.DeclarePeriodicUnrestrictedUpdateEvent(period_sec=period, offset_sec=period,
                                                    update=self._update)

    def _update(self, context, state):
        state.get_mutable_abstract_state(int(self._state)).set_value(self._image.Eval(context))

    def image(self, context) -> np.ndarray:
        return np.array(context.get_abstract_state(int(self._state)).get_value().data[:, :, :3])


def closed_loop_frames(scenario, *, settle: float = 1.0):
    """(target image, frames, adapter telemetry per frame) of a rendered closed-loop run:
    the station and the controller wired as ``build_diagram`` does, plus an ImageTap."""
    kind = robot_kind(scenario)
    station = MakePushStation(scenario)
    target_image = target_observation(scenario)
    controller = MakePushController(scenario, target=target_features(scenario, target_image))
    period = 1.0 / scenario.camera.rate_hz
    builder = DiagramBuilder()
    builder.AddSystem(station.diagram)
    builder.AddSystem(controller.diagram)
    tap = builder.AddSystem(ImageTap(period=period))
    camera = station.diagram.GetOutputPort(station.camera_port)
    builder.Connect(camera, controller.diagram.GetInputPort(station.camera_port))
    builder.Connect(camera, tap.get_input_port())
    for name in kind.command_ports:
        builder.Connect(controller.diagram.GetOutputPort(name),
                        station.diagram.GetInputPort(name))
    simulator = Simulator(builder.Build())
    context = simulator.get_mutable_context()
    station.set_initial_state(context, scenario)
    tap_context = tap.GetMyContextFromRoot(context)
    controller_context = controller.diagram.GetMyContextFromRoot(context)
    telemetry = controller.diagram.GetOutputPort("adapter_telemetry")
    simulator.Initialize()
    frames, rows, done_at = [], [], None
    k = 0
    while k * period <= scenario.duration:
        simulator.AdvanceTo((k + 0.5) * period)  # after the events of t_k
        frames.append(tap.image(tap_context))
        rows.append(np.array(telemetry.Eval(controller_context)))
        if rows[-1][0] == Phase.DONE and done_at is None:
            done_at = k * period
        if done_at is not None and k * period - done_at >= settle:
            break
        k += 1
    return target_image, frames, np.array(rows)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--scenario", default=str(ROOT / "examples" / "khepera_fig12.yaml"))
    parser.add_argument("--out", default=str(ROOT / "docs" / "servo_fig12.mp4"))
    parser.add_argument("--width", type=int, default=640, help="video width (px)")
    parser.add_argument("--speed", type=float, default=2.0, help="playback speed-up")
    args = parser.parse_args()

    scenario = load_scenario(args.scenario)
    start = time.perf_counter()
    target, frames, telemetry = closed_loop_frames(scenario)
    print(f"closed loop: {len(frames)} frames, {time.perf_counter() - start:.0f} s")

    servo = FootageServo(scenario, target_image=target)
    height = round(args.width * target.shape[0] / target.shape[1])
    out = Path(args.out)
    writer = cv2.VideoWriter(str(out), cv2.VideoWriter_fourcc(*"mp4v"),
                             args.speed * scenario.camera.rate_hz, (args.width, height))
    columns = robot_kind(scenario).telemetry_columns
    differ = 0
    for image, expected in zip(frames, telemetry, strict=True):
        frame = servo.step(image)
        row = np.array([frame.adapter_telemetry[c] for c in columns])
        differ += not np.allclose(row, expected, rtol=0, atol=1e-9, equal_nan=True)
        bgr = annotate_frame(image, frame, target=servo.target,
                             footprint=servo.geometry.footprint)
        writer.write(cv2.resize(bgr, (args.width, height), interpolation=cv2.INTER_AREA))
    writer.release()
    print(f"servo: commands differ from the closed loop's in {differ} of {len(frames)} frames; "
          f"wrote {out} ({out.stat().st_size / 1e6:.1f} MB)")


if __name__ == "__main__":
    main()
