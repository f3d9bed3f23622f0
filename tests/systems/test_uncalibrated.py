"""The controller side never reads the camera model, a pose, or the plant.

Three checks: what the controller-side modules import (statically), where the inputs of the
controller half come from in the built diagram (the camera port and the robots' own feedback;
inside, features and each other), and that the controller half is built from a blinded
scenario.
"""

from __future__ import annotations

import ast
import inspect
import math
from pathlib import Path

import pytest

import pushviz_drake
from pushviz_drake.diagram import build_diagram
from pushviz_drake.robots import robot_kind
from pushviz_drake.scenario import without_ground_truth
from pushviz_drake.scenario_io import load_scenario

PACKAGE = Path(pushviz_drake.__file__).resolve().parent
EXAMPLES = PACKAGE.parent / "examples"
CONTROLLER_SIDE = [
    "systems/controller.py",
    "systems/khepera.py",
    "systems/arm.py",
    "systems/push_phases.py",
    "core/push_phases.py",
    "core/selection.py",
    "core/approach.py",
    "core/stall.py",
    "core/control_law.py",
    "core/direction.py",
    "core/push_points.py",
    "core/pusher_kinematics.py",
    "core/image_state.py",
    "core/homography.py",
    "perception/extract.py",
    "perception/features.py",
]
#: Modules that know the camera, the plant or true poses. (``pushviz_drake.scenario`` itself is
#: allowed: the parameter classes read their settings from it, and the controller half is
#: built from a blinded copy, see the last test.)
FORBIDDEN = (
    "pushviz_drake.core.camera_model",
    "pushviz_drake.scene",
    "pushviz_drake.diagram",
    "pushviz_drake.station",
    "pushviz_drake.scenario_io",
    "pushviz_drake.perception.projected",
    "pushviz_drake.systems.probe",
    "pydrake.multibody",
    "pydrake.geometry",
    "pydrake.systems.sensors",
)


def _imports(path: Path) -> set[str]:
    """Every module ``path`` imports, lazily or not, except in a ``from_scenario``: the
    translation of a Scenario's settings into a system's parameters, before any simulation
    (the system itself is given only the parameters)."""
    tree = ast.parse(path.read_text())
    translation = {
        id(inner)
        for node in ast.walk(tree)
        if isinstance(node, ast.FunctionDef) and node.name == "from_scenario"
        for inner in ast.walk(node)
    }
    names = set()
    for node in ast.walk(tree):
        if id(node) in translation:
            continue
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module:
            names.add(node.module)
    return names


def test_the_import_check_sees_lazy_imports_except_a_from_scenario(tmp_path):
    source = tmp_path / "module.py"
    source.write_text(
        "class P:\n"
        "    @classmethod\n"
        "    def from_scenario(cls, s):\n"
        "        from pushviz_drake.scenario import pushing_mu\n"
        "def run():\n"
        "    from pushviz_drake.scene.builder import add_push_scene\n"
    )
    assert _imports(source) == {"pushviz_drake.scene.builder"}


@pytest.mark.parametrize("relative", CONTROLLER_SIDE)
def test_controller_side_modules_do_not_import_the_camera_or_the_plant(relative):
    imported = _imports(PACKAGE / relative)
    bad = sorted(n for n in imported if n.startswith(FORBIDDEN))
    assert not bad, f"{relative} imports {bad}"


def test_controller_side_constructors_take_no_camera_or_pose():
    from pushviz_drake.systems.arm import ArmPusherAdapter
    from pushviz_drake.systems.controller import DirectionAndPointSelector, VisualServoController
    from pushviz_drake.systems.khepera import KheperaPusherAdapter

    for cls in (
        DirectionAndPointSelector, VisualServoController, KheperaPusherAdapter, ArmPusherAdapter
    ):
        names = set(inspect.signature(cls).parameters)
        suspicious = {n for n in names if any(w in n for w in ("camera", "intrinsic", "pose"))}
        assert not suspicious, f"{cls.__name__} takes {suspicious}"


@pytest.mark.parametrize(
    ("example", "mode"),
    [("khepera_fig12.yaml", "projected"), ("khepera_fig12.yaml", "rendered"),
     ("dual_arm_fig15.yaml", "projected")],
)
def test_the_controller_half_sees_only_the_camera_port_and_the_robots_own_feedback(example, mode):
    """The controller Diagram's only inputs are the camera port and the robot kind's feedback
    (an arm's own IK status); in the wired diagram they come from the station's camera and
    driver outputs, never from its ground-truth ports; inside, the selector, servo and
    adapter are fed by the feature source and by each other only."""
    scenario = load_scenario(EXAMPLES / example)
    scenario.mode = mode
    built = build_diagram(scenario)
    kind = robot_kind(scenario)
    controller = built.controller.diagram
    camera = "camera.rgb_image" if mode == "rendered" else "camera.marker_corners"
    inputs = [controller.get_input_port(i).get_name()
              for i in range(controller.num_input_ports())]
    assert sorted(inputs) == sorted([camera, *kind.feedback_ports])
    station = built.station.diagram
    for (source, source_port), (sink, port) in _connections(built.diagram):
        if sink is controller:
            assert source is station and source_port == port, f"{port} fed by {source_port}"
            assert not source_port.startswith(("ground_truth", "evaluation")), source_port
    c = built.controller
    inside = {c.selector, c.servo, c.adapter}
    # The feature filter (on by default) sits between the features and their users; it is
    # fed by the feature source and by the adapter's commands only.
    assert c.feature_filter is not None
    fed = 0
    for (source, _), (sink, port) in _connections(controller):
        if sink in inside:
            fed += 1
            assert source in inside | {c.feature_filter}, f"{sink.get_name()}.{port}"
        if sink is c.feature_filter:
            assert source in (c.feature_source, c.adapter), f"feature_filter.{port}"
    # features x3, selection x2, servo, reselect.
    assert fed == 7
    if mode == "rendered":
        # The features themselves come from pixels only: the extractor's one input is the image.
        source = c.feature_source
        assert [source.get_input_port(i).get_name()
                for i in range(source.num_input_ports())] == ["color_image"]


def test_the_controller_is_built_from_a_scenario_without_ground_truth():
    """MakePushController blinds its scenario first: the poses and every camera field but the
    image size and frame rate are NaN in what it sees."""
    scenario = load_scenario(EXAMPLES / "khepera_fig12.yaml")
    blind = without_ground_truth(scenario)
    for pose in (blind.object.initial_pose, blind.object.target_pose):
        assert all(math.isnan(v) for v in (pose.x, pose.y, pose.yaw_deg))
    c = blind.camera
    assert all(math.isnan(v) for v in (*c.position, *c.look_at, c.roll_deg, c.fx, c.fy,
                                       c.cx, c.cy, c.fov_y_deg))
    assert (c.width, c.height, c.rate_hz) == (1280, 960, 10.0)
    assert scenario.camera.position == [0.0, -1.1, 1.1]  # the original is untouched


def _connections(diagram):
    """((source system, port name), (sink system, port name)) for every diagram connection."""
    for (sink, input_index), (source, output_index) in diagram.connection_map().items():
        yield (
            (source, source.get_output_port(int(output_index)).get_name()),
            (sink, sink.get_input_port(int(input_index)).get_name()),
        )
