"""The controller's feature sources. Rendered mode: :class:`CameraFeatureExtractor` finds the
markers in the station's images. Projected mode: :class:`MarkerCornerReader` turns the
station's exact marker corners (``systems.projected_camera``) into features with the same
code. The images and corners are refreshed once per camera frame, so everything downstream
sees a zero-order hold at the camera rate."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem
from pydrake.systems.sensors import ImageRgba8U

from pushviz_drake.perception.extract import (
    MarkerDetector,
    extract_features,
    features_from_corners,
)
from pushviz_drake.perception.features import ImageFeatures
from pushviz_drake.perception.markers import MarkerLayout


class CameraFeatureExtractor(LeafSystem):
    """RGB image -> object and pusher features (OpenCV markers; no ground truth).

    .. pydrake_system::

        name: CameraFeatureExtractor
        input_ports:
        - color_image
        output_ports:
        - features

    - ``color_image``: ``ImageRgba8U`` from an ``RgbdSensor``; read (hence rendered) only
      once per frame, at ``t = k * period``.
    - ``features``: ``ImageFeatures`` (image frame, px) of the latest frame, with its
      ``capture_time`` (s): the time the image was read.

    The marker layouts and footprint are the object's and pushers' own geometry in their body
    frames (not camera calibration).
    """

    def __init__(
        self,
        *,
        period: float,
        object_layout: MarkerLayout,
        footprint: np.ndarray,
        pusher_layouts: tuple[MarkerLayout, ...],
    ):
        super().__init__()
        self._detector = MarkerDetector()
        self._object_layout = object_layout
        self._footprint = np.asarray(footprint, dtype=float)
        self._pusher_layouts = tuple(pusher_layouts)
        self._image = self.DeclareAbstractInputPort(
            name="color_image", model_value=AbstractValue.Make(ImageRgba8U())
        )
        self._state = self.DeclareAbstractState(AbstractValue.Make(ImageFeatures()))
        self.DeclareInitializationUnrestrictedUpdateEvent(update=self._update)
        self.DeclarePeriodicUnrestrictedUpdateEvent(
            period_sec=period, offset_sec=period, update=self._update
        )
        self.DeclareStateOutputPort(name="features", state_index=self._state)

    def extract(self, rgb: np.ndarray) -> ImageFeatures:
        """Features of one RGB(A) image with this extractor's layouts (used for target images)."""
        return extract_features(
            rgb,
            detector=self._detector,
            object_layout=self._object_layout,
            footprint=self._footprint,
            pusher_layouts=self._pusher_layouts,
        )

    def _update(self, context, state):
        image = self._image.Eval(context)
        features = replace(self.extract(image.data), capture_time=context.get_time())
        state.get_mutable_abstract_state(int(self._state)).set_value(features)


class MarkerCornerReader(LeafSystem):
    """Marker corners -> object and pusher features (projected mode; controller).

    .. pydrake_system::

        name: MarkerCornerReader
        input_ports:
        - marker_corners
        output_ports:
        - features

    - ``marker_corners``: marker id -> (4, 2) pixel corners, as the detector gives them.
    - ``features``: ``ImageFeatures`` by the same ``features_from_corners`` as the
      extractor's, with the object's and pushers' own marker layouts (no camera model),
      carrying the corners' ``capture_time`` (s; NaN for a plain mapping).
    """

    def __init__(
        self,
        *,
        object_layout: MarkerLayout,
        footprint: np.ndarray,
        pusher_layouts: tuple[MarkerLayout, ...],
    ):
        super().__init__()
        self._layouts = dict(
            object_layout=object_layout,
            footprint=np.asarray(footprint, dtype=float),
            pusher_layouts=tuple(pusher_layouts),
        )
        self._corners = self.DeclareAbstractInputPort(
            name="marker_corners", model_value=AbstractValue.Make({})
        )
        self.DeclareAbstractOutputPort(
            name="features",
            alloc=lambda: AbstractValue.Make(ImageFeatures()),
            calc=self._calc,
            prerequisites_of_calc={self._corners.ticket()},
        )

    def _calc(self, context, output):
        corners = self._corners.Eval(context)
        features = features_from_corners(corners, **self._layouts)
        stamp = getattr(corners, "capture_time", math.nan)
        output.set_value(replace(features, capture_time=stamp))
