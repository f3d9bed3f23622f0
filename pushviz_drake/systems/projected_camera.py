"""The projected mode's camera (station side): exact pinhole projection of the markers."""

from __future__ import annotations

from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.systems.framework import LeafSystem

from pushviz_drake.core.camera_model import PinholeCamera
from pushviz_drake.perception.markers import MarkerLayout
from pushviz_drake.perception.projected import SharedCorners, project_corners


class ProjectedMarkerCamera(LeafSystem):
    """Body poses -> the marker corners an ideal camera would see (projected mode; station).

    .. pydrake_system::

        name: ProjectedMarkerCamera
        input_ports:
        - body_poses
        output_ports:
        - marker_corners

    - ``body_poses``: the plant's ``body_poses`` output (ground truth: this system stands in
      for the camera and sits on the station's side of the uncalibrated boundary).
    - ``marker_corners``: marker id -> (4, 2) pixel corners (u, v) of every visible marker,
      the exact pinhole projection (``project_corners``), refreshed once per frame (a
      zero-order hold at the camera rate, as the rendered camera's frames), as a read-only
      ``SharedCorners`` mapping stamped with the frame's capture time (``capture_time``, s),
      as a camera driver stamps its frames.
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
        pusher_layouts: tuple[MarkerLayout, ...],
    ):
        super().__init__()
        self._camera = camera
        self._object_index = int(object_body_index)
        self._pusher_indices = tuple(int(i) for i in pusher_body_indices)
        self._object_height = float(object_height)
        self._pusher_height = float(pusher_height)
        self._object_layout = object_layout
        self._pusher_layouts = tuple(pusher_layouts)
        self._poses = self.DeclareAbstractInputPort(
            name="body_poses", model_value=AbstractValue.Make([RigidTransform()])
        )
        self._state = self.DeclareAbstractState(AbstractValue.Make({}))
        self.DeclareInitializationUnrestrictedUpdateEvent(update=self._update)
        self.DeclarePeriodicUnrestrictedUpdateEvent(
            period_sec=period, offset_sec=period, update=self._update
        )
        self.DeclareStateOutputPort(name="marker_corners", state_index=self._state)

    def _update(self, context, state):
        poses = self._poses.Eval(context)
        corners = project_corners(
            self._camera,
            object_pose_W=poses[self._object_index].GetAsMatrix4(),
            object_height=self._object_height,
            object_layout=self._object_layout,
            pusher_poses=[poses[i].GetAsMatrix4() for i in self._pusher_indices],
            pusher_height=self._pusher_height,
            pusher_layouts=self._pusher_layouts,
        )
        state.get_mutable_abstract_state(int(self._state)).set_value(
            SharedCorners(corners, capture_time=context.get_time())
        )
