"""The annotated video of the Fig. 12 run in docs/: ``pushviz servo`` on the camera frames of a
simulated rendered closed-loop run.

    python tools/make_servo_video.py [--scenario examples/khepera_fig12.yaml]
                                     [--out docs/servo_fig12.mp4] [--width 640] [--speed 2]

1. Simulates the scenario (rendered mode) frame by frame, keeping each camera image the
   controller's feature extractor read (``build_diagram(on_frame=...)``; frame k at
   t_k = k / rate_hz), until the pushers are done (plus a second) or the scenario's
   duration; also keeps the closed loop's adapter telemetry after each frame's update.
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

from pushviz_drake.robots import robot_kind
from pushviz_drake.scenario_io import load_scenario
from pushviz_drake.servo import FootageServo, closed_loop_footage
from pushviz_drake.viz.annotate import annotate_frame

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--scenario", default=str(ROOT / "examples" / "khepera_fig12.yaml"))
    parser.add_argument("--out", default=str(ROOT / "docs" / "servo_fig12.mp4"))
    parser.add_argument("--width", type=int, default=640, help="video width (px)")
    parser.add_argument("--speed", type=float, default=2.0, help="playback speed-up")
    args = parser.parse_args()

    scenario = load_scenario(args.scenario)
    start = time.perf_counter()
    target, frames, _, telemetry = closed_loop_footage(scenario, settle=1.0)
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
