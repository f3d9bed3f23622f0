"""Feature sources: the camera feature extractor (rendered mode) and the exact projection
(projected mode). Both hold the latest ``ImageFeatures`` as abstract state, refreshed once per
camera frame, so everything downstream sees a zero-order hold at the camera rate."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.systems.framework import LeafSystem
from pydrake.systems.sensors import ImageRgba8U

from pushviz_drake.core.camera_model import PinholeCamera
from pushviz_drake.perception.extract import MarkerDetector, extract_features
from pushviz_drake.perception.features import ImageFeatures
from pushviz_drake.perception.markers import MarkerLayout
from pushviz_drake.perception.projected import projected_features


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
    - ``features``: ``ImageFeatures`` (image frame, px) of the latest frame.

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
        state.get_mutable_abstract_state(int(self._state)).set_value(self.extract(image.data))


class ProjectedFeatureSource(LeafSystem):
    """Body poses -> the features an ideal camera would give (projected mode; plant side).

    .. pydrake_system::

        name: ProjectedFeatureSource
        input_ports:
        - body_poses
        output_ports:
        - features

    - ``body_poses``: the plant's ``body_poses`` output (ground truth: this system stands in
      for the camera and sits on the plant's side of the uncalibrated boundary).
    - ``features``: ``ImageFeatures`` computed by the same ``features_from_corners`` as the
      extractor, from the exact pinhole projection of every marker corner.
    """

    def __init__(
        self,
        *,
        period: float,
        camera: PinholeCamera,
        object_body_index,
        pusher_body_indices: tuple,
        object_height: float,
        pusher_height: float,
        object_layout: MarkerLayout,
        footprint: np.ndarray,
        pusher_layouts: tuple[MarkerLayout, ...],
    ):
        super().__init__()
        self._camera = camera
        self._object_index = int(object_body_index)
        self._pusher_indices = tuple(int(i) for i in pusher_body_indices)
        self._object_height = float(object_height)
        self._pusher_height = float(pusher_height)
        self._object_layout = object_layout
        self._footprint = np.asarray(footprint, dtype=float)
        self._pusher_layouts = tuple(pusher_layouts)
        self._poses = self.DeclareAbstractInputPort(
            name="body_poses", model_value=AbstractValue.Make([RigidTransform()])
        )
        self._state = self.DeclareAbstractState(AbstractValue.Make(ImageFeatures()))
        self.DeclareInitializationUnrestrictedUpdateEvent(update=self._update)
        self.DeclarePeriodicUnrestrictedUpdateEvent(
            period_sec=period, offset_sec=period, update=self._update
        )
        self.DeclareStateOutputPort(name="features", state_index=self._state)

    def _update(self, context, state):
        poses = self._poses.Eval(context)
        features = projected_features(
            self._camera,
            object_pose_W=poses[self._object_index].GetAsMatrix4(),
            object_height=self._object_height,
            object_layout=self._object_layout,
            footprint=self._footprint,
            pusher_poses=[poses[i].GetAsMatrix4() for i in self._pusher_indices],
            pusher_height=self._pusher_height,
            pusher_layouts=self._pusher_layouts,
        )
        state.get_mutable_abstract_state(int(self._state)).set_value(features)
