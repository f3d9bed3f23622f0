"""The controller half alone on camera footage: images in, robot commands out, no plant.

:class:`FootageServo` builds :func:`~pushviz_drake.controller.MakePushController` for a
scenario (the object's geometry, the robot kind and the controller settings; its poses and
camera model are never read) and a target image, and steps it one frame at a time in a Drake
``Simulator`` over a Diagram that is the controller alone. Frame ``k`` (time ``t_k = k /
rate_hz``) is fixed on the ``camera.rgb_image`` input as an ``ImageRgba8U`` (RGBA uint8, alpha
255, as the station's ``RgbdSensor`` gives), then the simulator advances to ``(k + 1/2) /
rate_hz``. So every periodic event of the controller fires exactly as in the closed loop: the
feature extractor reads frame 0 at initialization and frame ``k`` at its event at ``t_k``
(offset one period), the selector, the servo and the adapter update at ``t_k`` (offset 0),
and the outputs read half a period later are the commands the closed loop holds from ``t_k``
to ``t_{k+1}``. Advancing to mid-period, not to ``t_{k+1}``, keeps each frame's events inside
its own step whatever the rounding of the event times.

:func:`servo_footage` runs it over frames with a callback per frame (the place to send the
commands to real robots, see docs/footage.md); :func:`servo_to_files` is ``pushviz servo``:
the per-frame CSV and the annotated MP4.

Robot kinds whose adapter needs the robots' own feedback (the dual arm's ``arm_status_i``: tip
height, reach) are refused: footage has no such measurement, and a stand-in would make up the
arms' state.
"""

from __future__ import annotations

import copy
import csv
import math
import sys
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.sensors import ImageRgba8U

from pushviz_drake.controller import MakePushController, ObjectGeometry, target_features
from pushviz_drake.core.approach import Phase
from pushviz_drake.perception.features import ImageFeatures
from pushviz_drake.perception.footage import FootageError
from pushviz_drake.perception.images import TargetImageError
from pushviz_drake.robots import robot_kind
from pushviz_drake.scenario import FaultConfig, Scenario, ScenarioError
from pushviz_drake.systems.controller import (
    CONTROLLER_TELEMETRY,
    SelectionStatus,
    ServoOutput,
)

#: The annotated video's codec (OpenCV fourcc) and the names of the outputs in ``--out``.
VIDEO_FOURCC = "mp4v"
CSV_NAME = "servo.csv"
VIDEO_NAME = "servo.mp4"


@dataclass(frozen=True)
class ServoFrame:
    """What the controller saw and did at one frame.

    ``features``: the feature source's output (image frame: x right, y up, px);
    ``selection``, ``servo``: the selector's and the servo's outputs; ``controller_telemetry``
    and ``adapter_telemetry``: their telemetry rows by column name; ``commands``: each command
    port's value (for the Khepera kind, ``wheel_speeds_i``: [left, right] wheel speeds,
    rad/s), held from ``time`` to the next frame.
    """

    index: int
    time: float
    features: ImageFeatures
    selection: SelectionStatus
    servo: ServoOutput
    controller_telemetry: dict
    adapter_telemetry: dict
    commands: dict

    @property
    def phase(self) -> Phase:
        return Phase(int(self.adapter_telemetry["phase"]))

    def row(self) -> dict:
        """The frame's CSV row (see :func:`csv_columns`)."""
        f, g = self.features, self.servo.geometry
        G = f.centre if f.valid else (math.nan, math.nan)
        y = g.y_bar if g is not None else (math.nan, math.nan)
        row = {
            "frame": self.index, "time_s": self.time, "valid": int(f.valid),
            "num_object_markers": f.num_object_markers,
            "G_x": float(G[0]), "G_y": float(G[1]), "y_x": float(y[0]), "y_y": float(y[1]),
        }
        row.update(self.controller_telemetry)
        row.update(self.adapter_telemetry)
        row["phase_name"] = self.phase.name
        for name, value in self.commands.items():
            for j, v in enumerate(value):
                row[f"{name}_{j}"] = float(v)
        return row


def csv_columns(kind) -> list[str]:
    """The CSV's columns for a robot kind, in order."""
    columns = ["frame", "time_s", "valid", "num_object_markers", "G_x", "G_y", "y_x", "y_y",
               *CONTROLLER_TELEMETRY]
    columns += [c for c in kind.telemetry_columns if c not in columns] + ["phase_name"]
    return columns  # the command ports' columns follow, from the first row


def footage_scenario(scenario: Scenario, *, rate_hz: float, width: int, height: int) -> Scenario:
    """A copy of ``scenario`` for footage: rendered mode, the footage's rate and image size,
    and no simulated faults (the footage has whatever faults the real camera had). Raises
    ScenarioError for a robot kind that needs feedback from the robots."""
    kind = robot_kind(scenario)
    if kind.feedback_ports:
        raise ScenarioError(
            f"robots: {kind.name}: the controller on footage needs a robot kind without "
            f"feedback inputs; this one reads {', '.join(kind.feedback_ports)} from the robots"
        )
    s = copy.deepcopy(scenario)
    s.mode = "rendered"
    s.camera.rate_hz, s.camera.width, s.camera.height = float(rate_hz), int(width), int(height)
    s.faults = FaultConfig()
    return s


def rgba_image(rgb: np.ndarray) -> ImageRgba8U:
    """An RGB(A) uint8 array as the ``ImageRgba8U`` an RgbdSensor gives (alpha 255)."""
    rgb = np.asarray(rgb)
    image = ImageRgba8U(width=rgb.shape[1], height=rgb.shape[0])
    data = image.mutable_data
    data[:, :, :3] = rgb[:, :, :3]
    data[:, :, 3] = 255
    return image


class FootageServo:
    """The controller stepped frame by frame (see the module docstring).

    ``target_image``: RGB uint8 of the object at its target pose, from the same camera;
    ``rate_hz``: frames per second (default: the scenario's ``camera.rate_hz``). Raises
    TargetImageError when the target image has no object, ScenarioError for a robot kind
    with feedback inputs.
    """

    def __init__(self, scenario: Scenario, *, target_image: np.ndarray,
                 rate_hz: float | None = None, target_name: str = "the target image"):
        target_image = np.asarray(target_image)[:, :, :3]
        height, width = target_image.shape[:2]
        self.scenario = footage_scenario(
            scenario, rate_hz=rate_hz or scenario.camera.rate_hz, width=width, height=height
        )
        self.scenario.object.target_image = ""
        self.kind = robot_kind(self.scenario)
        self.target_image = target_image
        try:
            self.target = target_features(self.scenario, target_image)
        except TargetImageError:
            raise TargetImageError(f"{target_name}: no object detected (its top-face markers "
                                   "must be visible)") from None
        self.geometry = ObjectGeometry.from_scenario(self.scenario)
        self.controller = MakePushController(self.scenario, target=self.target)
        self.period = 1.0 / self.scenario.camera.rate_hz
        diagram = self.controller.diagram
        self._simulator = Simulator(diagram)
        self._context = self._simulator.get_mutable_context()
        self._camera = diagram.GetInputPort("camera.rgb_image")
        self._outputs = {name: diagram.GetOutputPort(name) for name in (
            "controller_telemetry", "adapter_telemetry", "selection", *self.kind.command_ports)}
        c = self.controller
        self._features = (c.feature_source.GetOutputPort("features"),
                          c.feature_source.GetMyContextFromRoot(self._context))
        self._servo = (c.servo.GetOutputPort("servo"), c.servo.GetMyContextFromRoot(self._context))
        self._k = 0

    @property
    def size(self) -> tuple[int, int]:
        """(width, height) px every frame must have: the target image's."""
        return int(self.target_image.shape[1]), int(self.target_image.shape[0])

    def step(self, rgb: np.ndarray) -> ServoFrame:
        """Feed the next frame; return what the controller did. Raises FootageError for a
        frame whose size differs from the target image's."""
        rgb = np.asarray(rgb)
        if (rgb.shape[1], rgb.shape[0]) != self.size:
            raise FootageError(
                f"frame {self._k} is {rgb.shape[1]} x {rgb.shape[0]} px, the target image "
                f"{self.size[0]} x {self.size[1]} px (the same camera must take both)"
            )
        k = self._k
        self._camera.FixValue(self._context, rgba_image(rgb))
        if k == 0:
            self._simulator.Initialize()  # the extractor reads frame 0 here
        # The events of t_k fire on the way (the extractor's reads frame k for k >= 1).
        self._simulator.AdvanceTo((k + 0.5) * self.period)
        self._k += 1
        ctx = self._context
        out = self._outputs
        return ServoFrame(
            index=k, time=k * self.period,
            features=self._features[0].Eval(self._features[1]),
            selection=out["selection"].Eval(ctx),
            servo=self._servo[0].Eval(self._servo[1]),
            controller_telemetry=dict(zip(CONTROLLER_TELEMETRY,
                                          map(float, out["controller_telemetry"].Eval(ctx)),
                                          strict=True)),
            adapter_telemetry=dict(zip(self.kind.telemetry_columns,
                                       map(float, out["adapter_telemetry"].Eval(ctx)),
                                       strict=True)),
            commands={name: np.array(out[name].Eval(ctx), dtype=float)
                      for name in self.kind.command_ports},
        )


def servo_footage(
    scenario: Scenario,
    frames: Iterable[np.ndarray],
    *,
    target_image: np.ndarray,
    rate_hz: float | None = None,
    on_frame: Callable[[ServoFrame, np.ndarray], bool | None] | None = None,
) -> list[ServoFrame]:
    """Run the controller over ``frames`` (RGB uint8 images, frame k at ``k / rate_hz``);
    return one :class:`ServoFrame` per frame. ``on_frame(frame, image)`` is called after
    each frame (send ``frame.commands`` to the robots there); a true return value stops."""
    servo = FootageServo(scenario, target_image=target_image, rate_hz=rate_hz)
    result = []
    for image in frames:
        frame = servo.step(image)
        result.append(frame)
        if on_frame is not None and on_frame(frame, image):
            break
    return result


@dataclass
class ServoSummary:
    frames: int
    rate_hz: float
    last: ServoFrame | None
    written: list


def servo_to_files(scenario: Scenario, footage, *, target_image: np.ndarray, out_dir,
                   target_name: str = "the target image", max_frames: int | None = None,
                   progress: bool = False) -> ServoSummary:
    """``pushviz servo``: the controller over ``footage`` (an opened
    :class:`~pushviz_drake.perception.footage.Footage`), writing ``out_dir/servo.csv`` and
    the annotated ``out_dir/servo.mp4`` all or nothing. Ctrl-C ends a live run and keeps the
    frames so far. Raises FootageError, TargetImageError, ScenarioError (nothing written)."""
    import cv2  # noqa: PLC0415

    from pushviz_drake.outputs import OutputFiles  # noqa: PLC0415
    from pushviz_drake.viz.annotate import annotate_frame  # noqa: PLC0415

    out_dir = Path(out_dir)
    servo = FootageServo(scenario, target_image=target_image, rate_hz=footage.rate_hz,
                         target_name=target_name)
    if footage.size != servo.size:
        raise FootageError(
            f"{footage.description}: frames are {footage.size[0]} x {footage.size[1]} px, "
            f"{target_name} {servo.size[0]} x {servo.size[1]} px (the same camera must take both)"
        )
    csv_key, video_key = f"--out/{CSV_NAME}", f"--out/{VIDEO_NAME}"
    outputs = OutputFiles({csv_key: str(out_dir / CSV_NAME), video_key: str(out_dir / VIDEO_NAME)})
    rows, last = [], None
    writer = None
    try:
        writer = cv2.VideoWriter(str(outputs.temp(video_key)), cv2.VideoWriter_fourcc(
            *VIDEO_FOURCC), footage.rate_hz, servo.size)
        if not writer.isOpened():
            raise OSError(f"cannot open a {VIDEO_FOURCC} video writer for {out_dir / VIDEO_NAME}")
        try:
            for k, _, image in footage.frames(max_frames):
                last = servo.step(image)
                rows.append(last.row())
                writer.write(annotate_frame(image, last, target=servo.target,
                                            footprint=servo.geometry.footprint))
                if progress and k % 10 == 0:
                    print(f"\rframe {k}  t = {last.time:6.1f} s  {last.phase.name:8s}", end="",
                          file=sys.stderr, flush=True)
        except KeyboardInterrupt:
            pass
        if progress:
            print(file=sys.stderr)
        writer.release()
        _write_csv(outputs.temp(csv_key), rows, csv_columns(servo.kind))
        written = outputs.commit()
    finally:
        if writer is not None:
            writer.release()
        outputs.discard()
    return ServoSummary(frames=len(rows), rate_hz=footage.rate_hz, last=last, written=written)


class ServoInputError(ValueError):
    """Bad input to :func:`servo_command`: one line naming the option or field."""


def servo_command(scenario_path, *, video, target, out_dir, rate_hz: float | None = None,
                  max_frames: int | None = None, progress: bool = False) -> ServoSummary:
    """``pushviz servo``: load the scenario and the target image, open the footage and run
    :func:`servo_to_files`. Raises ServoInputError (``--video: ...``, ``--target: ...``, a
    scenario field, ``--out: ...``) with nothing written."""
    from pushviz_drake.outputs import OutputPathError  # noqa: PLC0415
    from pushviz_drake.perception.footage import open_footage  # noqa: PLC0415
    from pushviz_drake.perception.images import load_rgb  # noqa: PLC0415
    from pushviz_drake.scenario_io import load_scenario  # noqa: PLC0415

    if rate_hz is not None and not rate_hz > 0:
        raise ServoInputError(f"--rate-hz: must be positive, got {rate_hz:g}")
    if max_frames is not None and max_frames < 1:
        raise ServoInputError(f"--max-frames: must be at least 1, got {max_frames}")
    try:
        scenario = load_scenario(scenario_path)
        image = load_rgb(target)
    except TargetImageError as e:  # load_rgb names object.target_image
        raise ServoInputError("--target: " + str(e).split(": ", 1)[1]) from None
    except ScenarioError as e:
        raise ServoInputError(str(e)) from None
    try:
        footage = open_footage(video, rate_hz=rate_hz, default_rate_hz=scenario.camera.rate_hz)
        return servo_to_files(scenario, footage, target_image=image, out_dir=out_dir,
                              target_name=str(target), max_frames=max_frames,
                              progress=progress)
    except FootageError as e:
        raise ServoInputError(f"--video: {e}") from None
    except TargetImageError as e:
        raise ServoInputError(f"--target: {e}") from None
    except (ScenarioError, OutputPathError) as e:
        raise ServoInputError(str(e)) from None
    except OSError as e:
        raise ServoInputError(f"--out: {' '.join(str(e).split())}") from None


def _write_csv(path, rows: list[dict], columns: list[str]) -> None:
    if rows:
        columns = columns + [c for c in rows[0] if c not in columns]
    with open(path, "w", newline="", encoding="utf-8") as f:
        writer = csv.DictWriter(f, fieldnames=columns)
        writer.writeheader()
        for row in rows:
            writer.writerow({c: (repr(v) if isinstance(v, float) else v) for c, v in row.items()})


def read_servo_csv(path) -> tuple[list[str], np.ndarray]:
    """The numeric columns of a servo CSV (``phase_name`` dropped): names and an array."""
    with open(path, newline="", encoding="utf-8") as f:
        reader = csv.reader(f)
        header = next(reader)
        keep = [i for i, c in enumerate(header) if c != "phase_name"]
        data = [[float(row[i]) for i in keep] for row in reader]
    return [header[i] for i in keep], np.array(data, dtype=float).reshape(-1, len(keep))


def closed_loop_footage(scenario: Scenario, *, settle: float | None = None):
    """A simulated rendered closed-loop run as footage for :class:`FootageServo`: the target
    image, the frames the controller's feature extractor read (``build_diagram(on_frame=)``'s
    CameraFrameRecorder, on the extractor's own events), their times, and the adapter
    telemetry the closed loop held after each frame, one row per frame.

    Frames k = 0, 1, ... below ``scenario.duration * rate_hz`` or, with ``settle`` (s), until
    that long after the pushers are DONE. Timing: the extractor (and the recorder) read the
    camera at initialization (frame 0) and at t_k = k * period (offset one period); the
    selector, the servo and the adapter update at t_k (offset 0) and the commands hold until
    t_{k+1}, so each row is read at (k + 1/2) * period, after every event of t_k, as the
    servo on footage reads it. (The run's adapter log, sampled at t_k itself, sees the
    adapter before its update there.)"""
    from pushviz_drake.diagram import build_diagram  # noqa: PLC0415

    read = []
    built = build_diagram(scenario, on_frame=lambda t, rgb: read.append((t, rgb)))
    simulator = Simulator(built.diagram)
    context = simulator.get_mutable_context()
    built.station.set_initial_state(context, scenario)
    controller = built.controller.diagram
    controller_context = controller.GetMyContextFromRoot(context)
    telemetry = controller.GetOutputPort("adapter_telemetry")
    period = 1.0 / scenario.camera.rate_hz
    simulator.Initialize()
    rows, done_at = [], None
    for k in range(int(round(scenario.duration * scenario.camera.rate_hz))):
        simulator.AdvanceTo((k + 0.5) * period)  # after the events of t_k
        rows.append(np.array(telemetry.Eval(controller_context)))
        if settle is not None:
            if done_at is None and rows[-1][0] == Phase.DONE:
                done_at = k * period
            if done_at is not None and k * period - done_at >= settle:
                break
    if len(read) != len(rows):
        raise RuntimeError(f"{len(read)} frames recorded for {len(rows)} frames simulated")
    times = np.array([t for t, _ in read])
    return built.target_image, [image for _, image in read], times, np.array(rows)
