"""Scenario files: one dataclass tree, loaded from YAML with pydrake's ``yaml_load_typed``.

Unknown keys are errors. Lengths are metres, angles degrees, times seconds, unless a field's
comment says otherwise. Poses on the table are ``{x, y, yaw_deg}`` in the world frame W, whose
origin is the centre of the table top (z up, table top at z = 0).

Ground-truth fields (``object.initial_pose``, ``object.target_pose``, the camera) configure the
*simulation*; the controller side never sees them: it sees images (or, in projected mode, image
points) only.
"""


import dataclasses
from dataclasses import dataclass, field
from pathlib import Path

from pydrake.common.yaml import yaml_load_typed

from pushviz_drake.core.selection import DIRECTION_MODES


class ScenarioError(ValueError):
    """A scenario is invalid. The message names the field and the problem, on one line."""


@dataclass
class Pose2d:
    """A pose on the table: position (m) and yaw about +z (degrees)."""

    x: float = 0.0
    y: float = 0.0
    yaw_deg: float = 0.0


@dataclass
class ObjectConfig:
    """The pushed object: a prism with a convex footprint standing on the table."""

    #: "box" (``size`` gives its footprint) or "polygon" (``vertices`` gives it).
    shape: str = "box"
    #: Box footprint [length along the body x axis, width along y] (paper: 0.8 x 0.4).
    size: list[float] = field(default_factory=lambda: [0.8, 0.4])
    #: Polygon footprint vertices [[x, y], ...] in the body frame, convex, either orientation;
    #: they are re-centred on their centroid.
    vertices: list[list[float]] = field(default_factory=list)
    #: Prism height. The default equals the pushers' height, so the object's top-face markers
    #: and the pushers' markers lie in one plane (see docs/model.md).
    height: float = 0.07
    #: Mass (kg). 1.5 kg on mu = 0.3 needs about 4.4 N of push: easy for two small robots.
    mass: float = 1.5
    #: Coulomb friction coefficient object-table.
    friction_table: float = 0.3
    #: Coulomb friction coefficient object-pusher (also the mu of the pushing region, eq. 59).
    friction_pusher: float = 0.6
    #: Where the object starts (ground truth, for the simulation only).
    initial_pose: Pose2d = field(default_factory=Pose2d)
    #: Where the object should end. Used to render the target image unless ``target_image``
    #: names a PNG file, and by the evaluation.
    target_pose: Pose2d = field(default_factory=Pose2d)
    #: Optional PNG target image (taken by the same camera). Empty: render it from target_pose.
    target_image: str = ""


@dataclass
class PusherConfig:
    """The two pushers. ``robots: khepera`` uses the differential-drive fields."""

    #: Body radius and height (paper: 13 cm diameter, 7 cm high).
    radius: float = 0.065
    height: float = 0.07
    mass: float = 0.7
    #: Wheel radius and axle length (distance between the wheels).
    wheel_radius: float = 0.021
    axle_length: float = 0.088
    #: Wheel speed limit (rad/s): 0.5 m/s at the rim with the default wheel radius.
    max_wheel_speed: float = 23.8
    #: Longest drive force the motors give (N) before the wheels slip.
    max_force: float = 8.0
    #: Start poses of the left and right pusher.
    left_start: Pose2d = field(default_factory=lambda: Pose2d(-0.3, -0.6, 90.0))
    right_start: Pose2d = field(default_factory=lambda: Pose2d(0.3, -0.6, 90.0))


@dataclass
class CameraConfig:
    """The fixed camera. Unknown to the controller."""

    #: Camera centre in W.
    position: list[float] = field(default_factory=lambda: [0.0, -1.0, 1.2])
    #: The point in W the optical axis goes through.
    look_at: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    #: Rotation about the optical axis (degrees).
    roll_deg: float = 0.0
    width: int = 1280
    height: int = 960
    #: Focal lengths (px). 0: use ``fov_y_deg`` for both.
    fx: float = 0.0
    fy: float = 0.0
    #: Principal point (px). Negative: the image centre.
    cx: float = -1.0
    cy: float = -1.0
    #: Vertical field of view (degrees), used when fx or fy is 0.
    fov_y_deg: float = 60.0
    #: Frame rate (Hz): the controller runs once per frame (paper: 10 Hz Kheperas, 25 Hz arms).
    rate_hz: float = 10.0


@dataclass
class ControllerConfig:
    """Visual-servo gains and limits. Image quantities are in pixels of this camera."""

    #: Gains of (24)-(25): v = k_rho rho_bar cos(alpha_bar) (px/s), omega = k_phi phi_bar -
    #: k_alpha alpha_bar (rad/s). Paper, Kheperas: 0.2, 1, 0.4.
    k_rho: float = 0.2
    k_alpha: float = 1.0
    k_phi: float = 0.4
    #: Heading gain of (64) (1/s). Paper: 2.
    k_omega: float = 2.0
    #: Robot speed per image speed (m/s per px/s): the documented gain of the design's units
    #: rule. 0.001 sends 1 px/s as 1 mm/s, the paper's Khepera setting.
    speed_scale: float = 0.001
    #: Pusher speed cap (m/s); (v, omega) are scaled together to respect it (paper: 0.1).
    max_speed: float = 0.1
    #: How the motion direction is chosen: "face_normal" (the best inward face normal, Sec.
    #: 6.1's equal-depth pushing points, for robots that only push forwards) or "optimal" (the
    #: exact optimum of (53), any pushable direction).
    directions: str = "face_normal"
    #: Margin (degrees) kept inside the forward-motion limits (42) when choosing the direction.
    direction_margin_deg: float = 5.0
    #: Angle (degrees) taken off the friction cone half-angle atan(mu) of (59) when choosing
    #: the direction and the points, so pushes do not sit on the edge of slipping.
    friction_margin_deg: float = 5.0
    #: Delta gamma of (60)-(61) (degrees).
    delta_gamma_deg: float = 10.0
    #: Inside this image distance (px) of the goal the servo steers phi_bar to zero directly
    #: (omega = -k_phi phi_bar) instead of (25); 0 turns it off. See core.control_law.
    terminal_radius_px: float = 30.0
    #: Stop when rho_bar < rho_tolerance_px and |phi_bar| < phi_tolerance_deg.
    rho_tolerance_px: float = 3.0
    phi_tolerance_deg: float = 0.7
    #: Approach: distance (m, in the object's frame) behind each pushing point where the pusher
    #: lines up before pushing, and the approach speed cap (m/s).
    approach_standoff: float = 0.12
    approach_speed: float = 0.1
    #: While pushing, each robot steers (64) at the point this far (m, object frame) beyond its
    #: pushing point along the motion direction (0: at the point itself, as printed).
    aim_ahead: float = 5.0
    #: Stall recovery: pushing counts as stalled when the Lyapunov value (54) falls by less
    #: than the fraction stall_decrease over stall_window seconds; the pushers then back off,
    #: the direction and points are chosen again from the current image, and the approach
    #: restarts, at most max_reselections times (0: stop at the first stall).
    stall_window: float = 4.0
    #: Seconds the object or a robot may stay unseen before the robots are halted (STOPPED).
    lost_timeout: float = 5.0
    stall_decrease: float = 0.05
    max_reselections: int = 3


@dataclass
class SuccessConfig:
    """Tolerances for judging a run against ground truth."""

    position_tolerance: float = 0.02
    yaw_tolerance_deg: float = 2.0


@dataclass
class Scenario:
    """One run. See the field classes for units and meaning."""

    name: str = "scenario"
    #: "khepera" (two differential-drive bases).
    robots: str = "khepera"
    #: "rendered" (RGB images + OpenCV), "projected" (exact pinhole projection of the
    #: markers, no rendering) or "kinematic" (the object as the unicycle (7), no contact
    #: physics and no robots; see pushviz_drake.kinematic_run).
    mode: str = "rendered"
    object: ObjectConfig = field(default_factory=ObjectConfig)
    pushers: PusherConfig = field(default_factory=PusherConfig)
    camera: CameraConfig = field(default_factory=CameraConfig)
    controller: ControllerConfig = field(default_factory=ControllerConfig)
    success: SuccessConfig = field(default_factory=SuccessConfig)
    #: Simulated time limit (s).
    duration: float = 120.0
    #: Plant time step (s).
    time_step: float = 0.01
    random_seed: int = 0


ROBOTS = ("khepera",)
MODES = ("rendered", "projected", "kinematic")
SHAPES = ("box", "polygon")


def load_scenario(path: str | Path) -> Scenario:
    """Load and validate a scenario file. Raises ScenarioError with a one-line message."""
    path = Path(path)
    if not path.is_file():
        raise ScenarioError(f"{path}: no such scenario file")
    try:
        scenario = yaml_load_typed(schema=Scenario, filename=str(path))
    except Exception as e:  # yaml_load_typed raises RuntimeError/TypeError/yaml errors
        raise ScenarioError(f"{path}: {_schema_message(e)}") from None
    if scenario.object.target_image:
        image = Path(scenario.object.target_image)
        if not image.is_absolute():
            scenario.object.target_image = str((path.parent / image).resolve())
    validate_scenario(scenario)
    return scenario


def load_scenario_text(text: str) -> Scenario:
    """Load and validate a scenario from a YAML string."""
    try:
        scenario = yaml_load_typed(schema=Scenario, data=text)
    except Exception as e:
        raise ScenarioError(_schema_message(e)) from None
    validate_scenario(scenario)
    return scenario


def _schema_message(error: Exception) -> str:
    """One line from a yaml_load_typed failure (some carry no text, e.g. a section given as a
    scalar such as ``object: ""``)."""
    message = " ".join(str(error).split())
    return message or (
        f"does not match the scenario schema ({type(error).__name__}; a section such as "
        "object or camera given as a plain value?)"
    )


def _require(condition: bool, name: str, problem: str) -> None:
    if not condition:
        raise ScenarioError(f"{name}: {problem}")


def validate_scenario(s: Scenario) -> None:
    """Check values the schema cannot express. Raises ScenarioError naming the field."""
    _require(s.robots in ROBOTS, "robots", f"must be one of {ROBOTS}, got {s.robots!r}")
    _require(s.mode in MODES, "mode", f"must be one of {MODES}, got {s.mode!r}")
    o = s.object
    _require(o.shape in SHAPES, "object.shape", f"must be one of {SHAPES}, got {o.shape!r}")
    if o.shape == "box":
        _require(len(o.size) == 2 and min(o.size) > 0, "object.size", "needs two positive lengths")
    else:
        _require(
            len(o.vertices) >= 3 and all(len(v) == 2 for v in o.vertices),
            "object.vertices",
            "needs at least three [x, y] vertices",
        )
    _require(o.height > 0, "object.height", "must be positive")
    _require(o.mass > 0, "object.mass", "must be positive")
    _require(o.friction_table >= 0, "object.friction_table", "must be >= 0")
    _require(o.friction_pusher > 0, "object.friction_pusher", "must be positive")
    p = s.pushers
    for name in ("radius", "height", "mass", "wheel_radius", "axle_length", "max_wheel_speed",
                 "max_force"):
        _require(getattr(p, name) > 0, f"pushers.{name}", "must be positive")
    c = s.camera
    _require(len(c.position) == 3, "camera.position", "needs [x, y, z]")
    _require(len(c.look_at) == 3, "camera.look_at", "needs [x, y, z]")
    _require(c.position[2] > 0, "camera.position", "the camera must be above the table (z > 0)")
    _require(c.width > 0 and c.height > 0, "camera.width/height", "must be positive")
    _require(c.fx >= 0 and c.fy >= 0, "camera.fx/fy", "must be >= 0 (0: use fov_y_deg)")
    _require(0 < c.fov_y_deg < 170, "camera.fov_y_deg", "must be in (0, 170)")
    _require(c.rate_hz > 0, "camera.rate_hz", "must be positive")
    k = s.controller
    for name in ("k_rho", "k_alpha", "k_phi", "k_omega", "speed_scale", "max_speed",
                 "approach_speed", "approach_standoff", "rho_tolerance_px",
                 "phi_tolerance_deg", "stall_window", "lost_timeout"):
        _require(getattr(k, name) > 0, f"controller.{name}", "must be positive")
    _require(0 <= k.direction_margin_deg < 45, "controller.direction_margin_deg",
             "must be in [0, 45)")
    _require(0 <= k.friction_margin_deg < 30, "controller.friction_margin_deg",
             "must be in [0, 30)")
    _require(0 < k.delta_gamma_deg < 45, "controller.delta_gamma_deg", "must be in (0, 45)")
    _require(k.terminal_radius_px >= 0, "controller.terminal_radius_px", "must be >= 0")
    _require(k.aim_ahead >= 0, "controller.aim_ahead", "must be >= 0")
    _require(0 < k.stall_decrease < 1, "controller.stall_decrease", "must be in (0, 1)")
    _require(k.max_reselections >= 0, "controller.max_reselections", "must be >= 0")
    _require(k.directions in DIRECTION_MODES, "controller.directions",
             f"must be one of {', '.join(DIRECTION_MODES)}")
    _require(s.duration > 0, "duration", "must be positive")
    _require(0 < s.time_step <= 0.01, "time_step", "must be in (0, 0.01]")
    _require(s.success.position_tolerance > 0, "success.position_tolerance", "must be positive")
    _require(s.success.yaw_tolerance_deg > 0, "success.yaw_tolerance_deg", "must be positive")


def replace(s: Scenario, **changes) -> Scenario:
    """A copy of ``s`` with top-level fields replaced (nested dataclasses are deep-copied)."""
    import copy

    return dataclasses.replace(copy.deepcopy(s), **changes)
