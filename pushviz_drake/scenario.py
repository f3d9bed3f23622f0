"""Scenario files: one dataclass tree, loaded from YAML with pydrake's ``yaml_load_typed``
(:mod:`pushviz_drake.scenario_io` reads and checks them).

Unknown keys are errors. Lengths are metres, angles degrees, times seconds, unless a field's
comment says otherwise. Poses on the table are ``{x, y, yaw_deg}`` in the world frame W, whose
origin is the centre of the table top (z up, table top at z = 0).

Ground-truth fields (``object.initial_pose``, ``object.target_pose``, the camera) configure the
*simulation*; the controller side never sees them: it sees images (or, in projected mode, image
points) only.
"""


import copyreg
import dataclasses
import math
from dataclasses import dataclass, field

from pydrake.multibody.plant import MultibodyPlantConfig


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
    #: Number of top-face markers: 4 (2 x 2) or 6 (3 x 2, for when arms hide part of the top).
    markers: int = 4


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
class ArmConfig:
    """The dual-arm pusher (``robots: dual_arm``): two 7-DOF arms with the KUKA LBR iiwa's
    layout and limits on a torso at the table's edge, each ending in a vertical finger. See
    :mod:`pushviz_drake.scene.dual_arm`. Positions in W (m)."""

    #: Arm bases at (-mount_x, mount_y, mount_z) (left) and (+mount_x, mount_y, mount_z).
    mount_x: float = 0.28
    mount_y: float = -0.74
    mount_z: float = 0.3
    #: Home joint positions of the left arm (deg); the right arm mirrors them. The default
    #: holds the tip 18 cm above the table, 48 cm in front of the base, finger down.
    home_deg: list[float] = field(
        default_factory=lambda: [100.1, 68.3, -24.4, 100.0, 60.5, 26.1, 122.9]
    )
    #: Flange to the centre of the finger's contact cylinder (m).
    tool_length: float = 0.15
    #: Contact cylinder at the finger's end: radius and length (m).
    tip_radius: float = 0.02
    tip_length: float = 0.05
    #: Marker plate radius (m) and its centre's distance behind the finger axis (m).
    marker_radius: float = 0.035
    marker_offset: float = 0.065
    #: Height of the tip (contact cylinder centre) while pushing; 0: half the object height.
    contact_height: float = 0.0
    #: Tip height while travelling over the table to the pushing points (m).
    travel_height: float = 0.14
    #: Tip speed caps (m/s): while pushing (the pushing-point speeds of (5) are scaled
    #: together to respect it) and during the approach.
    max_tip_speed: float = 0.05
    approach_speed: float = 0.06
    #: Tracking gain k_e of (65) (1/s: lateral tip error in m -> m/s; the paper's 0.003). It
    #: must stay small: the arms are position-controlled, so (65) also caps the sideways
    #: force a tip can put on the object (a stiff k_e lets the tips slide along the face
    #: instead of carrying the object sideways in the oblique end game).
    k_e: float = 0.003
    #: Rate of the differential IK (Hz) between the camera frames.
    ik_rate_hz: float = 100.0
    #: Within ``controller.terminal_radius_px`` of the goal, push obliquely (inside the
    #: friction cone) straight towards the goal instead of only along the face normal; see
    #: ``ArmPusherAdapter._oblique``. An addition to the paper for the last pixels.
    oblique_end_game: bool = True
    #: With ``controller.planner: auto``, a leg that starts with the goal's bearing
    #: |alpha_bar| beyond the friction cone less its margin is pushed obliquely from its
    #: start (see ``ArmPusherAdapter._oblique``): the law alone keeps that bearing and
    #: passes the goal to the side.
    oblique_wide_legs: bool = True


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
    #: Gap-closing gain (1/s): a pushing robot more than 5 mm behind its contact position
    #: (after slip, or knocked off the object) speeds up by k_contact times the gap. Not in
    #: the paper; 0 turns it off.
    k_contact: float = 0.5
    #: Robot speed per image speed (m/s per px/s): the documented gain of the design's units
    #: rule. 0.001 sends 1 px/s as 1 mm/s, the paper's Khepera setting.
    speed_scale: float = 0.001
    #: Pusher speed cap (m/s); (v, omega) are scaled together to respect it (paper: 0.1).
    max_speed: float = 0.1
    #: How the motion direction is chosen: "face_normal" (the best inward face normal, Sec.
    #: 6.1's equal-depth pushing points, for robots that only push forwards), "optimal" (the
    #: exact optimum of (53), any pushable direction) or "face_normal_centre" (face normals
    #: with the object's centre G as the servo's point, for pushers that can also push
    #: sideways: the dual arm's finger tips).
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
    #: An object that has not moved more than still_distance (m; its centre and its farthest
    #: corner, measured through its homography) over cannot_move_time seconds of pushing,
    #: summed over re-selections, halts the robots with stop reason "cannot move" (0: never).
    cannot_move_time: float = 10.0
    still_distance: float = 0.005
    #: What drives the legs: "auto" (a plan of legs from the first image and the target
    #: image: pushed faces, turns in place, face switches, intermediate image goals,
    #: replanned after a stall or a drift off the plan; the paper's single leg whenever that
    #: reaches the target; see docs/planner.md) or "paper" (one leg, the motion direction and
    #: pushing points of Secs. 4-5 chosen once from the first image and re-chosen only after
    #: a stall: the paper's own behaviour, kept for fidelity).
    planner: str = "auto"
    #: Where the object may go (``auto``): a convex polygon of image pixels [[u, v], ...]
    #: (u right, v down), for example the table top's corners as seen in the image; empty:
    #: the whole image. Either way the image frame less ``workspace_margin_px`` bounds it.
    workspace_px: list[list[float]] = field(default_factory=list)
    workspace_margin_px: float = 20.0
    #: Free space (m) the plan keeps around the object's footprint for the pushers' centres,
    #: beyond their radius (the robots' centres, where their markers are, stay in the
    #: workspace: the approach passes the object this far out).
    plan_clearance: float = 0.05
    #: The turning radius the plan uses, over the friction limit D / mu of one face (the
    #: measured one: docs/planner.md).
    turn_radius_factor: float = 1.25
    #: Plans may turn the object in place, the two robots on opposite faces (``auto``,
    #: Khepera robots; see docs/planner.md).
    turn_in_place: bool = True
    #: Drift-, stall- and leg-caused replans at most (``auto``); then a stall stops.
    max_replans: int = 8
    #: Feature filter (docs/feature_filter.md): a constant-velocity alpha-beta filter on the
    #: object's and pushers' image features that predicts through dropped frames for up to
    #: filter_timeout seconds and, with filter_alpha < 1, smooths corner noise.
    feature_filter: bool = True
    #: Latency compensation: the features predicted forward over each frame's delay, measured
    #: as the controller's frame clock minus the frame's capture time: the Kheperas by their
    #: own past commands (a Smith predictor), the object and the arms' tips by the tracked
    #: image velocity (without feature_filter the last finite difference, and nothing is
    #: predicted through dropped frames).
    latency_compensation: bool = True
    #: The filter's gains (0, 1]: alpha on the position (1: as measured), beta on the rate.
    filter_alpha: float = 1.0
    filter_beta: float = 0.15
    filter_timeout: float = 0.5
    #: ``pushviz run`` checks these gains against the stability conditions (26), (29), (45),
    #: (46) for the scenario's camera and task before simulating (see
    #: :mod:`pushviz_drake.evaluation.gain_check`) and warns about each failing one; true makes
    #: a failing condition an error (exit status 2, nothing simulated or written).
    strict_gains: bool = False


@dataclass
class FaultConfig:
    """Faults injected on the plant's side (the controller is not told). All off by default.

    Image faults (``rendered`` mode; they act on the RGB image the extractor gets):
    ``brightness``, ``blur_px``, ``image_noise``. Point and frame faults (both modes):
    ``pixel_noise_px``, ``drop_rate``, ``latency``. The occluder: a dark vertical bar moving
    across the image, painted over the image in rendered mode, hiding every marker it covers
    in projected mode. Physical faults: ``pusher_friction`` (the real box-pusher friction;
    the controller still plans with ``object.friction_pusher``), a heavier box is simply
    ``object.mass``, and ``contact_loss_*`` (one robot pulled off the object for a while).
    Random draws come from ``random_seed`` and the frame number (runs repeat exactly).
    """

    #: Intensity gain of the image (1: none; 0.5 darker, 1.5 brighter, clipped at 255).
    brightness: float = 1.0
    #: Standard deviation (px) of a Gaussian blur of the image (0: none).
    blur_px: float = 0.0
    #: Standard deviation (grey levels of 0-255) of Gaussian noise added to the image.
    image_noise: float = 0.0
    #: Standard deviation (px) of Gaussian noise on each coordinate of every detected marker
    #: corner (the detector's localisation noise).
    pixel_noise_px: float = 0.0
    #: Probability that a frame is lost (no features that frame).
    drop_rate: float = 0.0
    #: Delay (s) between taking an image and its features reaching the controller (rounded
    #: to whole frames).
    latency: float = 0.0
    #: Occluder: width (px; 0: none), left edge at start_time (px from the image's left),
    #: speed (px/s, positive to the right), and the time (s) it appears.
    occluder_width_px: float = 0.0
    occluder_start_px: float = 0.0
    occluder_speed_px_s: float = 0.0
    occluder_start_time: float = 0.0
    #: Real object-pusher friction coefficient in the plant (0: object.friction_pusher).
    pusher_friction: float = 0.0
    #: Robot (0 or 1; -1: none) driven backwards at contact_loss_speed (m/s) from
    #: contact_loss_start (s) for contact_loss_duration (s), whatever it is commanded.
    contact_loss_robot: int = -1
    contact_loss_start: float = 0.0
    contact_loss_duration: float = 0.0
    contact_loss_speed: float = 0.05

    @property
    def image_faults(self) -> bool:
        return (self.brightness != 1.0 or self.blur_px > 0 or self.image_noise > 0
                or self.occluder_width_px > 0)

    @property
    def feature_faults(self) -> bool:
        return self.pixel_noise_px > 0 or self.drop_rate > 0 or self.latency > 0


@dataclass
class SuccessConfig:
    """Tolerances for judging a run against ground truth."""

    position_tolerance: float = 0.02
    yaw_tolerance_deg: float = 2.0


@dataclass
class Scenario:
    """One run. See the field classes for units and meaning."""

    name: str = "scenario"
    #: "khepera" (two differential-drive bases) or "dual_arm" (two 7-DOF arms, ``arms``).
    robots: str = "khepera"
    #: "rendered" (RGB images + OpenCV), "projected" (exact pinhole projection of the
    #: markers, no rendering) or "kinematic" (the object as the unicycle (7), no contact
    #: physics and no robots; see pushviz_drake.kinematic_run).
    mode: str = "rendered"
    object: ObjectConfig = field(default_factory=ObjectConfig)
    pushers: PusherConfig = field(default_factory=PusherConfig)
    #: Used with ``robots: dual_arm``.
    arms: ArmConfig = field(default_factory=ArmConfig)
    camera: CameraConfig = field(default_factory=CameraConfig)
    controller: ControllerConfig = field(default_factory=ControllerConfig)
    success: SuccessConfig = field(default_factory=SuccessConfig)
    faults: FaultConfig = field(default_factory=FaultConfig)
    #: Simulated time limit (s).
    duration: float = 120.0
    #: The MultibodyPlant's settings, Drake's own config struct (as in ``hardware_sim``): time
    #: step (s, at most 0.01), contact model and discrete approximation, output ports computed
    #: when read rather than sampled at every step (see :mod:`pushviz_drake.scene.contact` for
    #: why these defaults).
    plant: MultibodyPlantConfig = field(default_factory=lambda: MultibodyPlantConfig(
        time_step=0.01,
        use_sampled_output_ports=False,
        contact_model="hydroelastic_with_fallback",
        discrete_contact_approximation="lagged",
        contact_surface_representation="polygon",
    ))
    random_seed: int = 0


MODES = ("rendered", "projected", "kinematic")
SHAPES = ("box", "polygon")
PLANNERS = ("auto", "paper")


def _reduce_plant_config(config: MultibodyPlantConfig):
    """Pickle support for MultibodyPlantConfig (scenarios go to worker processes)."""
    values = {f.name: getattr(config, f.name) for f in MultibodyPlantConfig.__fields__}
    return _plant_config, (values,)


def _plant_config(values: dict) -> MultibodyPlantConfig:
    return MultibodyPlantConfig(**values)


copyreg.pickle(MultibodyPlantConfig, _reduce_plant_config)


def replace(s: Scenario, **changes) -> Scenario:
    """A copy of ``s`` with top-level fields replaced (nested dataclasses are deep-copied)."""
    import copy

    return dataclasses.replace(copy.deepcopy(s), **changes)


def pushing_mu(scenario: Scenario) -> float:
    """The mu of the pushing region (59): the object-pusher friction cone less the margin."""
    cone = math.atan(scenario.object.friction_pusher)
    margin = math.radians(scenario.controller.friction_margin_deg)
    if cone - margin <= math.radians(1.0):
        raise ValueError(
            "controller.friction_margin_deg: leaves less than 1 deg of the friction cone "
            f"(atan(mu) = {math.degrees(cone):.1f} deg)"
        )
    return math.tan(cone - margin)


#: CameraConfig fields the controller may know: the image size and the frame rate (both in
#: the images themselves). Everything else of the camera is calibration.
CAMERA_FIELDS_SEEN = ("width", "height", "rate_hz")


def without_ground_truth(scenario: Scenario) -> Scenario:
    """A copy of ``scenario`` as the controller may see it: the object's initial and target
    poses and the camera's pose and intrinsics replaced by NaN (the image size and frame rate
    stay). The controller half is built from this copy, so whatever it computed from
    ground truth would be NaN."""
    nan = math.nan
    blind = replace(scenario)
    blind.object.initial_pose = Pose2d(nan, nan, nan)
    blind.object.target_pose = Pose2d(nan, nan, nan)
    camera = blind.camera
    for f in dataclasses.fields(camera):
        if f.name not in CAMERA_FIELDS_SEEN:
            value = getattr(camera, f.name)
            setattr(camera, f.name, [nan] * len(value) if isinstance(value, list) else nan)
    return blind
