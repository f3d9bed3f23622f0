"""Reading scenario files: ``yaml_load_typed`` into the :class:`~pushviz_drake.scenario.Scenario`
tree, one-line errors naming the field (with line and column for malformed YAML), and the
checks of every value (:func:`validate_scenario`)."""

from __future__ import annotations

import copy
import dataclasses
import math
import typing
from pathlib import Path

import numpy as np
from pydrake.common.yaml import yaml_load_typed

from pushviz_drake.core.polygon import convex_polygon
from pushviz_drake.core.selection import DIRECTION_MODES
from pushviz_drake.robots import ROBOT_KINDS, robot_kind
from pushviz_drake.scenario import MODES, PLANNERS, SHAPES, Scenario, ScenarioError
from pushviz_drake.scene.object_model import footprint_vertices

#: The MultibodyPlantConfig strings Drake accepts (checked here so that a typo is a one-line
#: error at load time, not an exception when the plant is built).
PLANT_CHOICES = {
    "contact_model": ("hydroelastic", "hydroelastic_with_fallback", "point"),
    "discrete_contact_approximation": ("lagged", "sap", "similar", "tamsi"),
    "contact_surface_representation": ("polygon", "triangle"),
}


def load_scenario(path: str | Path) -> Scenario:
    """Load and validate a scenario file. Raises ScenarioError with a one-line message."""
    path = Path(path)
    scenario = load_typed_file(path, Scenario, "scenario")
    if scenario.object.target_image:
        image = Path(scenario.object.target_image)
        if not image.is_absolute():
            scenario.object.target_image = str((path.parent / image).resolve())
    validate_scenario(scenario)
    return scenario


def load_typed_file(path: Path, schema, kind: str):
    """``yaml_load_typed`` of file ``path`` into dataclass ``schema``; a missing file or a
    schema failure raises ScenarioError with a one-line message naming the field."""
    if not path.is_file():
        raise ScenarioError(f"{path}: no such {kind} file")
    try:
        return yaml_load_typed(schema=schema, filename=str(path))
    except Exception as e:  # yaml_load_typed raises RuntimeError/TypeError/yaml errors
        text = path.read_text(encoding="utf-8", errors="replace")
        raise ScenarioError(f"{path}: {_schema_message(e, text, schema)}") from None


def load_scenario_text(text: str) -> Scenario:
    """Load and validate a scenario from a YAML string."""
    try:
        scenario = yaml_load_typed(schema=Scenario, data=text)
    except Exception as e:
        raise ScenarioError(_schema_message(e, text)) from None
    validate_scenario(scenario)
    return scenario


def _schema_message(error: Exception, text: str, schema=None) -> str:
    """One line for a yaml_load_typed failure: ``field.path: problem`` when the document parses
    as YAML and :func:`_schema_problem` finds the offending field, else the parser's message
    (malformed YAML: it gives the line and column), else a generic text (some failures carry
    none)."""
    import yaml  # noqa: PLC0415 (PyYAML, which pydrake's yaml_load_typed uses)

    try:
        data = yaml.safe_load(text)
    except Exception:  # noqa: BLE001 (YAMLError, or e.g. ValueError for a bad timestamp)
        data = _UNPARSED
    if data is not _UNPARSED:
        problem = _schema_problem(data, schema or Scenario, "")
        if problem:
            return problem
    message = " ".join(str(error).split())
    return message or (
        f"does not match the scenario schema ({type(error).__name__}; a section such as "
        "object or camera given as a plain value?)"
    )


_UNPARSED = object()


def _short(value) -> str:
    text = " ".join(repr(value).split())
    return text if len(text) <= 40 else text[:37] + "..."


def _converts(kind, text: str) -> bool:
    try:
        kind(text)
    except ValueError:
        return False
    return True


def _schema_problem(data, schema, path: str) -> str | None:
    """The first field of ``data`` (parsed YAML) that does not fit ``schema`` (a dataclass or
    a field type), as ``path: problem``; None when nothing is found."""
    where = path or "the scenario"
    if dataclasses.is_dataclass(schema):
        if not isinstance(data, dict):
            return f"{where}: expected a mapping of fields, got {_short(data)}"
        hints = typing.get_type_hints(schema)
        names = [f.name for f in dataclasses.fields(schema)]
        for key in data:
            if key not in names:
                return (f"{path + '.' if path else ''}{key}: unknown field (known: "
                        f"{', '.join(names)})")
        for key, value in data.items():
            problem = _schema_problem(value, hints[key], f"{path + '.' if path else ''}{key}")
            if problem:
                return problem
        return None
    if typing.get_origin(schema) is list:
        if not isinstance(data, list):
            return f"{where}: expected a list, got {_short(data)}"
        (item,) = typing.get_args(schema)
        for i, value in enumerate(data):
            problem = _schema_problem(value, item, f"{path}[{i}]")
            if problem:
                return problem
        return None
    if schema is float:  # yaml_load_typed also takes text that float() reads, e.g. 1e3
        ok = isinstance(data, int | float) and not isinstance(data, bool) or (
            isinstance(data, str) and _converts(float, data))
        return None if ok else f"{where}: expected a number, got {_short(data)}"
    if schema is int:
        ok = (isinstance(data, int) and not isinstance(data, bool)) or (
            isinstance(data, float) and data.is_integer()) or (
            isinstance(data, str) and _converts(int, data))
        return None if ok else f"{where}: expected an integer, got {_short(data)}"
    if schema is bool:
        return None if isinstance(data, bool) else \
            f"{where}: expected true or false, got {_short(data)}"
    if schema is str:
        return None if isinstance(data, str) else f"{where}: expected a string, got {_short(data)}"
    return None


def _require(condition: bool, name: str, problem: str) -> None:
    if not condition:
        raise ScenarioError(f"{name}: {problem}")


def _non_finite_field(value, path: str) -> str | None:
    """The first float field under ``value`` (a dataclass tree) that is NaN or infinite."""
    if dataclasses.is_dataclass(value):
        for f in dataclasses.fields(value):
            found = _non_finite_field(getattr(value, f.name), f"{path + '.' if path else ''}"
                                      f"{f.name}")
            if found:
                return found
    elif isinstance(value, list):
        for i, item in enumerate(value):
            found = _non_finite_field(item, f"{path}[{i}]")
            if found:
                return found
    elif isinstance(value, float) and not math.isfinite(value):
        return path
    return None


def _check_footprint_on_table(s: Scenario) -> None:
    """The object's footprint (a simple convex polygon) lies on the table top at its initial
    and target pose."""
    o = s.object
    try:
        footprint = footprint_vertices(o)
    except ValueError as e:  # zero area (e.g. a self-intersecting "bow tie"), non-convex
        message = str(e)
        raise ScenarioError(
            message if message.startswith("object.") else
            f"object.vertices: {message}: the footprint must be a simple convex polygon"
        ) from None
    table = robot_kind(s).table_size
    half_x, half_y = 0.5 * table[0], 0.5 * table[1]
    for name in ("initial_pose", "target_pose"):
        if name == "target_pose" and o.target_image:
            continue  # the target image defines the task; target_pose only scores the run
        pose = getattr(o, name)
        c, si = math.cos(math.radians(pose.yaw_deg)), math.sin(math.radians(pose.yaw_deg))
        x = pose.x + c * footprint[:, 0] - si * footprint[:, 1]
        y = pose.y + si * footprint[:, 0] + c * footprint[:, 1]
        _require(
            bool((abs(x) <= half_x).all() and (abs(y) <= half_y).all()),
            f"object.{name}",
            f"the object's footprint does not fit on the {table[0]:g} x {table[1]:g} m "
            f"table (it spans x [{x.min():.3g}, {x.max():.3g}] m, y [{y.min():.3g}, "
            f"{y.max():.3g}] m; the table top is |x| <= {half_x:g}, |y| <= {half_y:g})",
        )


def validate_scenario(s: Scenario) -> None:
    """Check values the schema cannot express. Raises ScenarioError naming the field.

    Besides the per-field ranges: every number must be finite, a polygon footprint must be a
    simple convex polygon, the footprint must lie on the table top at the initial and target
    pose, and a ``target_image`` file must exist. The camera view of the start layout is checked
    when the diagram is built (:func:`pushviz_drake.station.check_layout`).
    """
    non_finite = _non_finite_field(s, "")
    _require(non_finite is None, str(non_finite), "must be a finite number")
    _require(s.robots in ROBOT_KINDS, "robots",
             f"must be one of {tuple(ROBOT_KINDS)}, got {s.robots!r}")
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
    _require(o.markers in (4, 6), "object.markers", "must be 4 or 6")
    _require(o.mass > 0, "object.mass", "must be positive")
    _require(o.friction_table >= 0, "object.friction_table", "must be >= 0")
    _require(o.friction_pusher > 0, "object.friction_pusher", "must be positive")
    p = s.pushers
    for name in ("radius", "height", "mass", "wheel_radius", "axle_length", "max_wheel_speed",
                 "max_force"):
        _require(getattr(p, name) > 0, f"pushers.{name}", "must be positive")
    a = s.arms
    for name in ("tool_length", "tip_radius", "tip_length", "marker_radius", "travel_height",
                 "max_tip_speed", "approach_speed", "k_e", "ik_rate_hz"):
        _require(getattr(a, name) > 0, f"arms.{name}", "must be positive")
    _require(len(a.home_deg) == 7, "arms.home_deg", "needs 7 joint angles")
    _require(a.contact_height >= 0, "arms.contact_height", "must be >= 0 (0: half the height)")
    _require(a.marker_offset > a.marker_radius, "arms.marker_offset",
             "must exceed arms.marker_radius (the plate must clear the finger)")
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
    _require(k.k_contact >= 0, "controller.k_contact", "must be >= 0")
    _require(k.aim_ahead >= 0, "controller.aim_ahead", "must be >= 0")
    _require(0 < k.stall_decrease < 1, "controller.stall_decrease", "must be in (0, 1)")
    _require(k.max_reselections >= 0, "controller.max_reselections", "must be >= 0")
    _require(k.cannot_move_time >= 0, "controller.cannot_move_time", "must be >= 0 (0: never)")
    _require(k.still_distance > 0, "controller.still_distance", "must be positive")
    _require(k.planner in PLANNERS, "controller.planner",
             f"must be one of {', '.join(PLANNERS)}")
    _require(k.workspace_margin_px >= 0, "controller.workspace_margin_px", "must be >= 0")
    _require(k.plan_clearance >= 0, "controller.plan_clearance", "must be >= 0")
    _require(k.turn_radius_factor >= 1, "controller.turn_radius_factor", "must be >= 1")
    _require(k.max_replans >= 0, "controller.max_replans", "must be >= 0")
    for name in ("filter_alpha", "filter_beta"):
        _require(0 < getattr(k, name) <= 1, f"controller.{name}", "must be in (0, 1]")
    _require(k.filter_timeout >= 0, "controller.filter_timeout", "must be >= 0")
    if k.workspace_px:
        _require(len(k.workspace_px) >= 3 and all(len(p) == 2 for p in k.workspace_px),
                 "controller.workspace_px", "must be at least 3 points [u, v]")
        try:
            convex_polygon(np.asarray(k.workspace_px, dtype=float))
        except ValueError as e:
            raise ScenarioError(f"controller.workspace_px: not a convex polygon ({e})") from None
    _require(k.directions in DIRECTION_MODES, "controller.directions",
             f"must be one of {', '.join(DIRECTION_MODES)}")
    _require(s.duration > 0, "duration", "must be positive")
    _require(0 < s.plant.time_step <= 0.01, "plant.time_step", "must be in (0, 0.01]")
    for name, allowed in PLANT_CHOICES.items():
        value = getattr(s.plant, name)
        _require(value in allowed, f"plant.{name}",
                 f"must be one of {', '.join(allowed)}, got {value!r}")
    f = s.faults
    _require(f.brightness > 0, "faults.brightness", "must be positive")
    for name in ("blur_px", "image_noise", "pixel_noise_px", "latency", "occluder_width_px",
                 "occluder_start_time", "pusher_friction", "contact_loss_start",
                 "contact_loss_duration", "contact_loss_speed"):
        _require(getattr(f, name) >= 0, f"faults.{name}", "must be >= 0")
    _require(0 <= f.drop_rate <= 1, "faults.drop_rate", "must be in [0, 1]")
    _require(f.contact_loss_robot in (-1, 0, 1), "faults.contact_loss_robot",
             "must be 0, 1 or -1 (none)")
    _require(f.contact_loss_robot < 0 or robot_kind(s).supports_contact_loss,
             "faults.contact_loss_robot",
             "pulls a Khepera robot off the object: needs robots: khepera")
    _require(s.success.position_tolerance > 0, "success.position_tolerance", "must be positive")
    _require(s.success.yaw_tolerance_deg > 0, "success.yaw_tolerance_deg", "must be positive")
    _check_footprint_on_table(s)
    if o.target_image:
        _require(Path(o.target_image).is_file(), "object.target_image",
                 f"no such file: {o.target_image}")


def apply_overrides(scenario: Scenario, assignments) -> Scenario:
    """A copy of ``scenario`` with each ``"a.b=value"`` of ``assignments`` set (the field's
    own type: numbers, true/false, text), validated. ScenarioError names a bad one."""
    scenario = copy.deepcopy(scenario)
    for assignment in assignments:
        key, sep, text = assignment.partition("=")
        if not sep:
            raise ScenarioError(f"--set {assignment}: expected KEY=VALUE")
        *parents, name = key.strip().split(".")
        owner = scenario
        for part in parents:
            owner = getattr(owner, part, None)
        if owner is None or not hasattr(owner, name):
            raise ScenarioError(f"--set {key}: no such scenario field")
        old = getattr(owner, name)
        if not isinstance(old, bool | int | float | str):
            raise ScenarioError(f"--set {key}: only number, true/false and text fields")
        try:
            if isinstance(old, bool):
                if text.lower() not in ("true", "false"):
                    raise ValueError(text)
                value = text.lower() == "true"
            else:
                value = type(old)(text)
        except ValueError:
            raise ScenarioError(f"--set {key}: {text!r} is not a {type(old).__name__}") from None
        setattr(owner, name, value)
    validate_scenario(scenario)
    return scenario
