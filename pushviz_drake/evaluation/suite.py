"""Suites of scenarios for ``pushviz bench``: a list of scenario files, or a seeded generator.

A suite file is YAML, loaded with ``yaml_load_typed`` (unknown keys are errors)::

    name: paper
    scenarios: [../khepera_fig12.yaml, ../khepera_fig13.yaml]

or::

    name: khepera_random_200
    generator:
      base: ../khepera_fig12.yaml     # every field not drawn below comes from here
      count: 200
      seed: 1
      object_x: [-0.6, 0.6]           # initial object centre (m), uniform
      ...

Generated scenarios are drawn in order from one ``numpy`` generator seeded with ``seed``, so the
same suite file always gives the same scenarios. A draw whose start layout the system cannot
run (object or robots outside the image, a robot overlapping the object, the object off the
table: :func:`~pushviz_drake.station.check_layout`) is drawn again, at most
``max_attempts`` times per scenario. With a ``robots: dual_arm`` base the robots are not drawn
(the arms start at their home pose); the object and target ranges must then stay within the
arms' reach (``examples/suites/dual_arm_random_50.yaml``).
"""

# No ``from __future__ import annotations``: yaml_load_typed reads the field types.
import copy
import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from pushviz_drake.robots import robot_kind
from pushviz_drake.scenario import Pose2d, Scenario, ScenarioError
from pushviz_drake.scenario_io import load_scenario, load_typed_file, validate_scenario


@dataclass
class GeneratorConfig:
    """Ranges [min, max] of the drawn quantities, all uniform. Lengths in m, angles in deg."""

    #: The scenario the drawn ones start from (path relative to the suite file).
    base: str = ""
    #: Number of scenarios (0: no generator).
    count: int = 0
    seed: int = 0
    #: Initial object centre.
    object_x: list[float] = field(default_factory=lambda: [-0.6, 0.6])
    object_y: list[float] = field(default_factory=lambda: [-0.4, 0.4])
    #: Target centre and yaw.
    target_x: list[float] = field(default_factory=lambda: [-0.5, 0.5])
    target_y: list[float] = field(default_factory=lambda: [-0.35, 0.35])
    target_yaw_deg: list[float] = field(default_factory=lambda: [-180.0, 180.0])
    #: Initial yaw minus target yaw (the start's phi error); up to 180 deg either way.
    yaw_error_deg: list[float] = field(default_factory=lambda: [-180.0, 180.0])
    #: Distance (m) of each robot's start from the object's centre, at a random bearing
    #: (Khepera robots; dual arms start at their home pose).
    robot_distance: list[float] = field(default_factory=lambda: [0.45, 0.65])
    #: Camera centre, and a jitter of the look-at point about the table centre (m).
    camera_x: list[float] = field(default_factory=lambda: [-0.4, 0.4])
    camera_y: list[float] = field(default_factory=lambda: [-1.3, -0.6])
    camera_z: list[float] = field(default_factory=lambda: [1.5, 2.0])
    look_at_jitter: float = 0.1
    #: Vertical field of view; fx / fy; principal point offset from the image centre (px).
    fov_y_deg: list[float] = field(default_factory=lambda: [60.0, 70.0])
    aspect_fx_fy: list[float] = field(default_factory=lambda: [0.9, 1.1])
    principal_offset_px: list[float] = field(default_factory=lambda: [-40.0, 40.0])
    #: Draws per scenario before giving up on a layout.
    max_attempts: int = 200


@dataclass
class SuiteConfig:
    name: str = "suite"
    #: Scenario files (paths relative to the suite file).
    scenarios: list[str] = field(default_factory=list)
    generator: GeneratorConfig = field(default_factory=GeneratorConfig)


def load_suite(path: str | Path) -> tuple[str, list[Scenario]]:
    """(suite name, scenarios) of a suite file. Raises ScenarioError with a one-line message."""
    path = Path(path)
    config = load_typed_file(path, SuiteConfig, "suite")
    scenarios = [load_scenario(path.parent / entry) for entry in config.scenarios]
    if config.generator.count > 0:
        scenarios += generate(config.generator, root=path.parent, suite_name=config.name)
    if not scenarios:
        raise ScenarioError(f"{path}: the suite has no scenarios (give scenarios or a generator)")
    names = [s.name for s in scenarios]
    if len(set(names)) != len(names):
        raise ScenarioError(f"{path}: scenario names must be unique in a suite")
    return config.name, scenarios


def _uniform(rng: np.random.Generator, bounds, name: str) -> float:
    if len(bounds) != 2 or bounds[0] > bounds[1]:
        raise ScenarioError(f"generator.{name}: needs [min, max] with min <= max")
    return float(rng.uniform(bounds[0], bounds[1]))


def _wrap_deg(angle: float) -> float:
    return (angle + 180.0) % 360.0 - 180.0


def generate(config: GeneratorConfig, *, root: Path, suite_name: str) -> list[Scenario]:
    """``config.count`` scenarios drawn from ``config`` (see the module docstring)."""
    from pushviz_drake.scene.object_model import footprint_vertices  # noqa: PLC0415
    from pushviz_drake.station import check_layout  # noqa: PLC0415

    if not config.base:
        raise ScenarioError("generator.base: names the scenario the drawn ones start from")
    base = load_scenario(root / config.base)
    footprint = footprint_vertices(base.object)
    rng = np.random.default_rng(config.seed)
    out = []
    for index in range(config.count):
        for _attempt in range(config.max_attempts):
            s = _draw(rng, config, base)
            s.name = f"{suite_name}_{index:04d}"
            s.random_seed = config.seed * 100_000 + index
            try:
                validate_scenario(s)
                check_layout(s, footprint)
            except ScenarioError:
                continue
            if not _robots_on_table(s):
                continue
            out.append(s)
            break
        else:
            raise ScenarioError(
                f"generator: no runnable layout in {config.max_attempts} draws for scenario "
                f"{index} (ranges too wide for the camera's view or the table?)"
            )
    return out


def _robots_on_table(s: Scenario) -> bool:
    """The robots' start poses (for kinds that have them) on the table top, and not touching
    each other (2 cm to spare)."""
    kind = robot_kind(s)
    starts = kind.start_poses(s)
    if not starts:
        return True
    r = kind.pusher_radius(s)
    table = kind.table_size
    on_table = all(
        abs(p.x) <= 0.5 * table[0] - r and abs(p.y) <= 0.5 * table[1] - r
        for p in starts
    )
    apart = math.dist((starts[0].x, starts[0].y), (starts[1].x, starts[1].y)) > 2 * r + 0.02
    return on_table and apart


def _draw(rng: np.random.Generator, g: GeneratorConfig, base: Scenario) -> Scenario:
    s = copy.deepcopy(base)
    target_yaw = _uniform(rng, g.target_yaw_deg, "target_yaw_deg")
    s.object.target_pose = Pose2d(
        _uniform(rng, g.target_x, "target_x"), _uniform(rng, g.target_y, "target_y"),
        _wrap_deg(target_yaw),
    )
    x, y = _uniform(rng, g.object_x, "object_x"), _uniform(rng, g.object_y, "object_y")
    yaw = _wrap_deg(target_yaw + _uniform(rng, g.yaw_error_deg, "yaw_error_deg"))
    s.object.initial_pose = Pose2d(x, y, yaw)
    kind = robot_kind(s)
    if not kind.start_poses(s):  # e.g. arms starting at their home pose: no robot draws
        return _draw_camera(rng, g, s)
    starts = []
    for _ in range(2):
        r = _uniform(rng, g.robot_distance, "robot_distance")
        bearing = rng.uniform(-math.pi, math.pi)
        starts.append(Pose2d(x + r * math.cos(bearing), y + r * math.sin(bearing),
                             math.degrees(rng.uniform(-math.pi, math.pi))))
    kind.with_start_poses(s, starts)
    return _draw_camera(rng, g, s)


def _draw_camera(rng: np.random.Generator, g: GeneratorConfig, s: Scenario) -> Scenario:
    j = g.look_at_jitter
    width, height = s.camera.width, s.camera.height
    fov = _uniform(rng, g.fov_y_deg, "fov_y_deg")
    fy = 0.5 * height / math.tan(math.radians(fov) / 2.0)
    s.camera = dataclasses.replace(
        s.camera,
        position=[_uniform(rng, g.camera_x, "camera_x"), _uniform(rng, g.camera_y, "camera_y"),
                  _uniform(rng, g.camera_z, "camera_z")],
        look_at=[float(rng.uniform(-j, j)), float(rng.uniform(-j, j)), 0.0],
        fx=fy * _uniform(rng, g.aspect_fx_fy, "aspect_fx_fy"),
        fy=fy,
        cx=0.5 * width + _uniform(rng, g.principal_offset_px, "principal_offset_px"),
        cy=0.5 * height + _uniform(rng, g.principal_offset_px, "principal_offset_px"),
    )
    return s
