"""Recording the camera's frames as the controller reads them (``pushviz run --video``).

The recorder sits beside the controller, on the station's ``camera.rgb_image`` output, never
inside the controller half; it hands each frame to a callback (for example a
:class:`pushviz_drake.viz.video.VideoWriter`) so that a long run is streamed to disk instead of
being held in memory.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem
from pydrake.systems.sensors import ImageRgba8U


class CameraFrameRecorder(LeafSystem):
    """Hands each camera frame to ``on_frame(t, rgb)`` at the controller's frame times.

    .. pydrake_system::

        name: CameraFrameRecorder
        input_ports:
        - color_image

    - ``color_image``: ``ImageRgba8U``, the station's ``camera.rgb_image`` (after the image
      faults).
    - ``on_frame(t, rgb)``: ``t`` the frame's time (s), ``rgb`` an (H, W, 3) uint8 copy.

    Its events are those of the controller's
    :class:`~pushviz_drake.systems.features.CameraFeatureExtractor` (an initialization update
    and periodic unrestricted updates at ``t = k * period``, k >= 1), not publish events: the
    Simulator handles unrestricted updates first, all on the same context, so the recorder
    reads the very image the extractor reads (a publish event would see the plant after its
    discrete step at ``t``). Its one state, the number of frames recorded, is what the
    updates change.
    """

    def __init__(self, *, period: float, on_frame: Callable[[float, np.ndarray], None]):
        super().__init__()
        self._on_frame = on_frame
        self._image = self.DeclareAbstractInputPort(
            name="color_image", model_value=AbstractValue.Make(ImageRgba8U())
        )
        self._count = self.DeclareDiscreteState(1)
        self.DeclareInitializationUnrestrictedUpdateEvent(update=self._record)
        self.DeclarePeriodicUnrestrictedUpdateEvent(
            period_sec=period, offset_sec=period, update=self._record
        )

    def frames_recorded(self, context) -> int:
        """How many frames this recorder has handed on in ``context``."""
        return int(context.get_discrete_state(self._count).get_value()[0])

    def _record(self, context, state):
        image = self._image.Eval(context)
        self._on_frame(context.get_time(), np.array(image.data[:, :, :3], dtype=np.uint8))
        state.get_mutable_discrete_state(self._count).set_value(
            [self.frames_recorded(context) + 1])
