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
def test_run_writes_json_and_plot(tmp_path, mode):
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
    import matplotlib.image as mpimg

    image = mpimg.imread(out_png)
    assert image.shape[0] > 500 and image.shape[1] > 800
    assert len(np.unique(image.reshape(-1, image.shape[-1])[:, :3], axis=0)) > 100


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
