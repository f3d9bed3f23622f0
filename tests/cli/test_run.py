"""`pushviz run`: outputs, exit status, errors; every example scenario loads."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

from pushviz_drake.cli import main
from pushviz_drake.scenario_io import load_scenario

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
#: examples/khepera_fig12.yaml's start: the object's centre and the two robots' (m).
START_OBJECT_XY = (-0.35, 0.2)
START_PUSHERS_XY = ((-0.85, 0.3), (-0.85, 0.0))
JSON_KEYS = {
    "success", "final_position_error_m", "final_yaw_error_deg", "converged_time_s",
    "object_path_length_m", "sim_time_s", "wall_time_s", "frames",
}


@pytest.mark.parametrize("path", sorted(EXAMPLES.glob("*.yaml")), ids=lambda p: p.name)
def test_example_scenarios_load(path):
    scenario = load_scenario(path)
    assert scenario.name == path.stem


@pytest.mark.timeout(300)
@pytest.mark.parametrize("mode", ["projected", "rendered"])
def test_run_writes_json_and_plot(tmp_path, mode, saved_figures):
    """Rendered, the figure also shows the target and first images (``pushviz demo``'s run)."""
    text = (EXAMPLES / "khepera_fig12.yaml").read_text()
    text = text.replace("mode: rendered", f"mode: {mode}")
    text = re.sub(r"(?m)^duration: .*$", "duration: 3", text)
    scenario = tmp_path / "short.yaml"
    scenario.write_text(text)
    out_json, out_png = tmp_path / "r.json", tmp_path / "f.png"
    code = main(["run", str(scenario), "--json", str(out_json), "--plot", str(out_png), "--quiet"])
    assert code == 1  # 3 s is far too short to park the box: not a success
    result = json.loads(out_json.read_text())
    assert JSON_KEYS <= set(result)
    assert result["sim_time_s"] == pytest.approx(3.0)
    assert result["frames"] == 31  # 10 Hz from t = 0 to 3 s
    assert result["success"] is False
    # The figure shows this run: the paths from the scenario's start poses, the final error of
    # the JSON, and (rendered) the target and first images, which differ where the box moved.
    (figure,) = saved_figures
    axes = {ax.get_title(): ax for ax in figure.axes}
    (paths,) = [ax for title, ax in axes.items() if title.startswith("paths:")]
    assert f"final error {100 * result['final_position_error_m']:.1f} cm" in paths.get_title()
    lines = {line.get_label(): line.get_xydata() for line in paths.get_lines()}
    np.testing.assert_allclose(lines["object G"][0], START_OBJECT_XY, atol=0.005)
    np.testing.assert_allclose(lines["pusher 0"][0], START_PUSHERS_XY[0], atol=0.01)
    np.testing.assert_allclose(lines["pusher 1"][0], START_PUSHERS_XY[1], atol=0.01)
    target_shown, first_shown = (axes[t].get_images() for t in ("target image", "initial image"))
    assert bool(target_shown) == (mode == "rendered")  # projected mode renders no target image
    if mode == "rendered":
        target, first = (np.asarray(i[0].get_array(), dtype=float) for i in (target_shown,
                                                                             first_shown))
        assert np.abs(target - first).max(axis=-1).mean() > 1.0


def test_bad_scenario_is_a_one_line_error(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("object: {mass: -1}\n")
    assert main(["run", str(bad)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "object.mass" in err[0]
    unknown = tmp_path / "unknown.yaml"
    unknown.write_text("colour: red\n")
    assert main(["run", str(unknown)]) == 2
    assert "colour" in capsys.readouterr().err


def test_every_demo_has_its_scenario_file():
    from pushviz_drake.cli import DEMOS, examples_dir

    assert set(DEMOS) == {"khepera", "dual_arm"}
    for name, file in DEMOS.items():
        scenario = load_scenario(examples_dir() / file)
        assert scenario.robots == name


@pytest.mark.timeout(300)
def test_an_infeasible_task_is_reported_and_fails(tmp_path, capsys, workspace_pixels):
    # A half turn of the box where it stands in a 1.1 x 0.75 m workspace (clicked in the
    # image): the auto planner finds no way.
    text = (EXAMPLES / "khepera_fig12.yaml").read_text()
    text = text.replace("mode: rendered", "mode: projected")
    text = re.sub(r"initial_pose: \{[^}]*\}", "initial_pose: {x: 0.0, y: 0.0, yaw_deg: 0}", text)
    text = re.sub(r"target_pose: \{[^}]*\}", "target_pose: {x: 0.0, y: 0.0, yaw_deg: 180}", text)
    workspace = workspace_pixels(load_scenario(EXAMPLES / "khepera_fig12.yaml"), 0.55, 0.375)
    text = text.replace("max_speed: 0.1}",
                        f"max_speed: 0.1, planner: auto, workspace_px: {workspace}}}")
    scenario = tmp_path / "half_turn.yaml"
    scenario.write_text(text)
    out_json = tmp_path / "r.json"
    assert main(["run", str(scenario), "--json", str(out_json), "--quiet"]) == 1
    assert "infeasible: no path keeps the object" in capsys.readouterr().err
    result = json.loads(out_json.read_text())
    assert result["termination"] == "infeasible" and result["stop_reason"] == "infeasible"
    assert result["sim_time_s"] < 2.0
