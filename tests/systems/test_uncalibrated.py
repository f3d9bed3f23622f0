"""The controller side never reads the camera model, a pose, or the plant.

Two checks: what the controller-side modules import (statically), and where the inputs of
the controller-side systems come from in the built diagram (only image features and each
other's outputs).
"""

from __future__ import annotations

import ast
import inspect
from pathlib import Path

import pytest

import pushviz_drake
from pushviz_drake.diagram import build_diagram
from pushviz_drake.scenario import load_scenario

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
#: Modules that know the camera, the plant or true poses.
FORBIDDEN = (
    "pushviz_drake.core.camera_model",
    "pushviz_drake.scene",
    "pushviz_drake.diagram",
    "pushviz_drake.scenario",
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


@pytest.mark.parametrize("mode", ["projected", "rendered"])
def test_controller_side_inputs_come_only_from_features_and_each_other(mode):
    scenario = load_scenario(EXAMPLES / "khepera_fig12.yaml")
    scenario.mode = mode
    built = build_diagram(scenario)
    controller_side = {built.selector, built.controller, built.adapter}
    allowed = controller_side | {built.feature_source}
    fed = 0
    for (source, _), (sink, port) in _connections(built.diagram):
        if sink in controller_side:
            fed += 1
            assert source in allowed, f"{sink.get_name()}.{port} fed by {source.get_name()}"
    # features x3, selection x2, servo, reselect.
    assert fed == 7
    if mode == "rendered":
        # The features themselves come from pixels only: the extractor's one input is the image.
        inputs = [
            built.feature_source.get_input_port(i).get_name()
            for i in range(built.feature_source.num_input_ports())
        ]
        assert inputs == ["color_image"]


def _connections(diagram):
    """((source system, port name), (sink system, port name)) for every diagram connection."""
    for (sink, input_index), (source, output_index) in diagram.connection_map().items():
        yield (
            (source, source.get_output_port(int(output_index)).get_name()),
            (sink, sink.get_input_port(int(input_index)).get_name()),
        )


def test_dual_arm_controller_side_sees_features_and_its_own_joints_only():
    """The arm adapter is fed by the features, the selector, the servo and the arms' IK
    statuses; each arm's IK by the adapter and its own arm's joint state (proprioception)."""
    scenario = load_scenario(EXAMPLES / "dual_arm_fig15.yaml")
    scenario.mode = "projected"
    built = build_diagram(scenario)
    controller_side = {built.selector, built.controller, built.adapter, *built.arm_iks}
    allowed = controller_side | {built.feature_source}
    plant = built.scene.plant
    arm_state_ports = {
        plant.get_state_output_port(instance).get_name() for instance in built.scene.arm_instances
    }
    fed = 0
    for (source, source_port), (sink, port) in _connections(built.diagram):
        if sink not in controller_side:
            continue
        fed += 1
        if sink in built.arm_iks and port == "arm_state":
            assert source is plant and source_port in arm_state_ports
            continue
        assert source in allowed, f"{sink.get_name()}.{port} fed by {source.get_name()}"
    # As the Khepera's 7, plus 2 arm statuses, plus 2 x (tip command, arm state).
    assert fed == 13
