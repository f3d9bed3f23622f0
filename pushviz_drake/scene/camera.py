"""The fixed camera: a VTK-rendered ``RgbdSensor`` at the scenario's look-at pose.

Ground truth: only the scene (and evaluation/tests) may use this module; the controller side
sees the images only.

Intrinsics follow Drake's ``CameraInfo`` (and :mod:`pushviz_drake.core.camera_model`): a focal
length of 0 in the config means "from ``fov_y_deg``", f = (height / 2) / tan(fov_y / 2), and a
negative principal point means the image centre (width / 2 - 0.5, height / 2 - 0.5), the value
``CameraInfo(width, height, fov_y)`` uses.

Lighting: RenderEngineVtk's default is a single white directional head light fixed to the
camera, intensity 1. For the horizontal top-face markers that gives an even, shadow-free
illumination (Lambertian, so the brightness depends only on the viewing elevation, not on
where a body is on the table). We keep that light, stated explicitly in
:func:`render_engine_params`, and raise its intensity to :data:`HEAD_LIGHT_INTENSITY` so that the
white tops stay clearly brighter than the table at oblique views. Measured at the default
camera (1.56 m from the table centre, 50 degrees elevation): white tops 225/255, black marker
cells 0, table 87; all 6 markers are detected with corner errors ~1 px
(``tests/scene/test_scene_render.py``). A camera looking straight down saturates the white tops
(255), which the detector does not mind.
"""

from __future__ import annotations

import math

import numpy as np

from pushviz_drake.core.camera_model import look_at_rotation
from pushviz_drake.scenario import CameraConfig

#: Name under which the VTK render engine is added to the SceneGraph (once).
RENDERER_NAME = "pushviz_vtk"
#: Colour clipping planes (m): everything from 0.1 m to 20 m from the camera is drawn.
CLIPPING_NEAR = 0.05
CLIPPING_FAR = 25.0
#: Depth image range (m) of the sensor's (rarely used) depth output.
DEPTH_MIN = 0.1
DEPTH_MAX = 20.0
#: Intensity of the camera-fixed head light (VTK default: 1.0).
HEAD_LIGHT_INTENSITY = 1.15
#: Background colour (RGB in [0, 1]) for whatever is outside the table.
CLEAR_COLOR = (0.55, 0.6, 0.65)
#: Principal-point shift (px) between the pinhole model and what RenderEngineVtk draws.
RENDER_PIXEL_OFFSET = 0.5


def intrinsics(camera_config: CameraConfig) -> tuple[float, float, float, float]:
    """(fx, fy, cx, cy) in pixels, resolving the config's "0" and "negative" defaults."""
    f_fov = 0.5 * camera_config.height / math.tan(0.5 * math.radians(camera_config.fov_y_deg))
    fx = camera_config.fx if camera_config.fx > 0 else f_fov
    fy = camera_config.fy if camera_config.fy > 0 else f_fov
    cx = camera_config.cx if camera_config.cx >= 0 else 0.5 * camera_config.width - 0.5
    cy = camera_config.cy if camera_config.cy >= 0 else 0.5 * camera_config.height - 0.5
    return float(fx), float(fy), float(cx), float(cy)


def camera_pose(camera_config: CameraConfig):
    """X_WC (pydrake ``RigidTransform``) of the camera frame (Drake: +z forward, +y down)."""
    from pydrake.math import RigidTransform, RotationMatrix  # noqa: PLC0415

    R_WC = look_at_rotation(
        camera_config.position, camera_config.look_at, math.radians(camera_config.roll_deg)
    )
    return RigidTransform(R=RotationMatrix(R_WC), p=np.asarray(camera_config.position, float))


def render_engine_params():
    """The ``RenderEngineVtkParams`` used for the camera (head light, clear colour)."""
    from pydrake.geometry import LightParameter, RenderEngineVtkParams  # noqa: PLC0415

    return RenderEngineVtkParams(
        default_clear_color=list(CLEAR_COLOR),
        lights=[LightParameter(type="directional", frame="camera",
                               intensity=HEAD_LIGHT_INTENSITY)],
    )


def ensure_renderer(scene_graph) -> str:
    """Add the VTK render engine to ``scene_graph`` under :data:`RENDERER_NAME` if missing."""
    from pydrake.geometry import MakeRenderEngineVtk  # noqa: PLC0415

    if not scene_graph.HasRenderer(RENDERER_NAME):
        scene_graph.AddRenderer(RENDERER_NAME, MakeRenderEngineVtk(render_engine_params()))
    return RENDERER_NAME


def color_camera(camera_config: CameraConfig):
    """The ``(ColorRenderCamera, DepthRenderCamera)`` pair for the config's intrinsics."""
    from pydrake.geometry import (  # noqa: PLC0415
        ClippingRange,
        ColorRenderCamera,
        DepthRange,
        DepthRenderCamera,
        RenderCameraCore,
    )
    from pydrake.math import RigidTransform  # noqa: PLC0415
    from pydrake.systems.sensors import CameraInfo  # noqa: PLC0415

    fx, fy, cx, cy = intrinsics(camera_config)
    core = RenderCameraCore(
        renderer_name=RENDERER_NAME,
        intrinsics=CameraInfo(
            width=camera_config.width, height=camera_config.height,
            # RenderEngineVtk draws the scene half a pixel up-left of the pinhole model
            # u = fx X / Z + cx (measured: an edge predicted at u = 319.25 lands at 318.75),
            # so the renderer gets the principal point shifted by +0.5 px to make rendered
            # images, projected mode and core.camera_model agree.
            focal_x=fx, focal_y=fy, center_x=cx + RENDER_PIXEL_OFFSET,
            center_y=cy + RENDER_PIXEL_OFFSET,
        ),
        clipping=ClippingRange(near=CLIPPING_NEAR, far=CLIPPING_FAR),
        X_BS=RigidTransform(),
    )
    return (
        ColorRenderCamera(core=core, show_window=False),
        # DepthRange's binding names its arguments (min_in, min_out): pass them by position.
        DepthRenderCamera(core=core, depth_range=DepthRange(DEPTH_MIN, DEPTH_MAX)),
    )


def add_camera(builder, scene_graph, camera_config: CameraConfig):
    """Add a world-fixed ``RgbdSensor`` named ``camera``, wired to ``scene_graph``; return it.

    The render engine is added to ``scene_graph`` once (:func:`ensure_renderer`). The sensor's
    body frame B is the camera frame C (X_BS = identity), posed at :func:`camera_pose`. It renders
    whenever its ``color_image`` port is evaluated: the consumer decides the frame rate.
    """
    from pydrake.systems.sensors import RgbdSensor  # noqa: PLC0415

    ensure_renderer(scene_graph)
    color, depth = color_camera(camera_config)
    sensor = builder.AddSystem(
        RgbdSensor(
            parent_id=scene_graph.world_frame_id(),
            X_PB=camera_pose(camera_config),
            color_camera=color,
            depth_camera=depth,
        )
    )
    sensor.set_name("camera")
    builder.Connect(scene_graph.get_query_output_port(), sensor.query_object_input_port())
    return sensor


def pinhole_camera(scenario):
    """The scenario's camera as a pure-NumPy pinhole (station side: the projected camera,
    layout checks and evaluation; never the controller)."""
    from pushviz_drake.core.camera_model import PinholeCamera  # noqa: PLC0415

    fx, fy, cx, cy = intrinsics(scenario.camera)
    return PinholeCamera(
        width=scenario.camera.width,
        height=scenario.camera.height,
        fx=fx,
        fy=fy,
        cx=cx,
        cy=cy,
        X_WC=camera_pose(scenario.camera).GetAsMatrix4(),
    )
