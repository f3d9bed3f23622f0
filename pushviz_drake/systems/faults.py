"""Fault injection systems, added when a scenario's ``faults`` section asks for them (the
controller's own systems are not told; see ``FaultConfig``).

- ``ImageFaults`` (station): RgbdSensor image -> degraded image (rendered mode).
- ``FeatureFaults`` (the controller half's perception, between its feature source and the
  systems that use the features: that is where a detector's noise and a pipeline's delay
  arise): features after dropped frames, latency, corner noise and (projected mode) the
  occluder hiding markers.
- ``WheelFaults`` (station, in front of the drive servos): one robot's wheel commands
  replaced by a backing-off motion for a while (the robot loses contact with the object).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem
from pydrake.systems.sensors import ImageRgba8U

from pushviz_drake.perception.extract import features_from_corners
from pushviz_drake.perception.faults import (
    Occluder,
    degrade_image,
    frame_dropped,
    frame_rng,
    occlude_corners,
    perturb_corners,
)
from pushviz_drake.perception.features import ImageFeatures

#: The default: no occluder.
NO_OCCLUDER = Occluder()


def _frame(t: float, period: float) -> int:
    return int(math.floor(t / period + 1e-6))


class ImageFaults(LeafSystem):
    """Brightness, blur, intensity noise and a moving occluder on every camera image.

    .. pydrake_system::

        name: ImageFaults
        input_ports:
        - color_image
        output_ports:
        - color_image

    Both ports carry ``ImageRgba8U``. The noise of frame k (t = k * ``period``) is drawn from
    ``frame_rng(seed, k)``, so a frame's image is the same whenever it is evaluated.
    """

    def __init__(self, *, period: float, seed: int, brightness: float = 1.0,
                 blur_px: float = 0.0, noise: float = 0.0, occluder: Occluder = NO_OCCLUDER):
        super().__init__()
        self._period, self._seed = float(period), int(seed)
        self._brightness, self._blur, self._noise = float(brightness), float(blur_px), float(noise)
        self._occluder = occluder
        self._input = self.DeclareAbstractInputPort(
            name="color_image", model_value=AbstractValue.Make(ImageRgba8U())
        )
        self.DeclareAbstractOutputPort(
            name="color_image",
            alloc=lambda: AbstractValue.Make(ImageRgba8U()),
            calc=self._calc,
            prerequisites_of_calc={self._input.ticket(), self.time_ticket()},
        )

    def _calc(self, context, output):
        image = self._input.Eval(context)
        t = context.get_time()
        degraded = degrade_image(
            image.data, brightness=self._brightness, blur_px=self._blur, noise=self._noise,
            occluder=self._occluder.columns(t),
            rng=frame_rng(self._seed, _frame(t, self._period), stream=2),
        )
        out = ImageRgba8U(image.width(), image.height())
        out.mutable_data[:] = degraded
        output.set_value(out)


class FeatureFaults(LeafSystem):
    """Dropped frames, latency, corner noise and (optionally) occluded markers on features.

    .. pydrake_system::

        name: FeatureFaults
        input_ports:
        - features
        output_ports:
        - features

    - Latency of L = round(``latency`` / ``period``) frames: a queue in the abstract state,
      filled once per frame with the source's held features (a frame's features reach this
      system's update one frame after capture, so the queue holds L frames). The features
      keep their ``capture_time``: the delayed image carries the time it was taken.
    - Frame k is dropped (all features invalid, as if no image came) with probability
      ``drop_rate``; otherwise its marker corners get N(0, ``pixel_noise_px``^2) noise per
      coordinate and, with ``occluder`` set, lose the markers under the bar, and the features
      are recomputed from them with the same ``features_from_corners`` as the sources.
    """

    def __init__(self, *, period: float, seed: int, object_layout, footprint, pusher_layouts,
                 drop_rate: float = 0.0, latency: float = 0.0, pixel_noise_px: float = 0.0,
                 occluder: Occluder = NO_OCCLUDER):
        super().__init__()
        self._period, self._seed = float(period), int(seed)
        self._layouts = dict(object_layout=object_layout, footprint=np.asarray(footprint),
                             pusher_layouts=tuple(pusher_layouts))
        self._drop_rate, self._noise = float(drop_rate), float(pixel_noise_px)
        self._occluder = occluder
        self._latency_frames = int(round(latency / self._period))
        self._input = self.DeclareAbstractInputPort(
            name="features", model_value=AbstractValue.Make(ImageFeatures())
        )
        # Not the time: the frame number (which the faults depend on) changes only at the
        # frame updates, and so do the source's held features; leaving the time out keeps the
        # recomputation to once per frame instead of once per plant step.
        prerequisites = {self._input.ticket()}
        if self._latency_frames > 0:
            self._queue = self.DeclareAbstractState(
                AbstractValue.Make((ImageFeatures(),) * self._latency_frames)
            )
            self.DeclarePeriodicUnrestrictedUpdateEvent(
                period_sec=self._period, offset_sec=self._period, update=self._push
            )
            prerequisites.add(self.all_state_ticket())
        self.DeclareAbstractOutputPort(
            name="features",
            alloc=lambda: AbstractValue.Make(ImageFeatures()),
            calc=self._calc,
            prerequisites_of_calc=prerequisites,
        )

    def _push(self, context, state):
        queue = context.get_abstract_state(int(self._queue)).get_value()
        state.get_mutable_abstract_state(int(self._queue)).set_value(
            queue[1:] + (self._input.Eval(context),)
        )

    def _calc(self, context, output):
        t = context.get_time()
        frame = _frame(t, self._period)
        if self._latency_frames > 0:
            features = context.get_abstract_state(int(self._queue)).get_value()[0]
        else:
            features = self._input.Eval(context)
        if frame_dropped(self._seed, frame, self._drop_rate):
            output.set_value(ImageFeatures())
            return
        if self._noise > 0.0 or self._occluder.enabled:
            corners = occlude_corners(features.marker_corners, self._occluder.columns(t))
            corners = perturb_corners(corners, sigma_px=self._noise,
                                      rng=frame_rng(self._seed, frame, stream=3))
            features = replace(features_from_corners(corners, **self._layouts),
                               capture_time=features.capture_time)
        output.set_value(features)


class WheelFaults(LeafSystem):
    """Robot ``robot`` backs off at ``speed`` (m/s) from ``start`` for ``duration`` seconds,
    whatever its controller commands (it loses contact with the object); the other robot and
    all other times pass through.

    .. pydrake_system::

        name: WheelFaults
        input_ports:
        - wheel_speeds_in_0
        - wheel_speeds_in_1
        output_ports:
        - wheel_speeds_0
        - wheel_speeds_1
    """

    def __init__(self, *, robot: int, start: float, duration: float, speed: float,
                 wheel_radius: float):
        super().__init__()
        self._robot, self._start, self._end = int(robot), float(start), float(start + duration)
        self._reverse = -abs(float(speed)) / float(wheel_radius)
        self._inputs = [self.DeclareVectorInputPort(f"wheel_speeds_in_{i}", 2) for i in (0, 1)]
        for i in (0, 1):
            self.DeclareVectorOutputPort(
                f"wheel_speeds_{i}", BasicVector(2),
                lambda context, output, i=i: self._calc(context, output, i),
                prerequisites_of_calc={self._inputs[i].ticket(), self.time_ticket()},
            )

    def active(self, t: float) -> bool:
        return self._start <= t < self._end

    def _calc(self, context, output, i: int):
        if i == self._robot and self.active(context.get_time()):
            output.SetFromVector([self._reverse, self._reverse])
        else:
            output.SetFromVector(self._inputs[i].Eval(context))
