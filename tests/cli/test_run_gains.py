"""`pushviz run` checks the gains against (26), (29), (45), (46) before simulating."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from pushviz_drake.cli import main

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
#: Simulated seconds of the runs below (the check comes first; the run only has to start).
SHORT = "0.5"


def _short_example(tmp_path, *, controller: str | None = None) -> Path:
    text = (EXAMPLES / "khepera_fig12.yaml").read_text()
    text = text.replace("mode: rendered", "mode: projected")
    text = re.sub(r"(?m)^duration: .*$", f"duration: {SHORT}", text)
    if controller is not None:
        text = re.sub(r"(?m)^controller: .*$", f"controller: {controller}", text)
    path = tmp_path / "short.yaml"
    path.write_text(text)
    return path


BAD_GAINS = "{k_rho: 0.2, k_alpha: 0.3, k_phi: 0.4}"


@pytest.mark.timeout(120)
def test_bad_gains_warn_with_condition_and_margin(tmp_path, capfd):
    code = main(["run", str(_short_example(tmp_path, controller=BAD_GAINS)), "--quiet"])
    assert code in (0, 1)
    err = capfd.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("pushviz: warning: ")
    assert re.search(r"\(26\) \(margin -\d+\.\d+\)", err[0]), err[0]
    assert "(29)" in err[0]


@pytest.mark.parametrize("how", ["flag", "field"])
def test_strict_gains_make_it_an_error_before_anything_is_written(tmp_path, capfd, how):
    controller = BAD_GAINS[:-1] + ", strict_gains: true}" if how == "field" else BAD_GAINS
    argv = ["run", str(_short_example(tmp_path, controller=controller)), "--json",
            str(tmp_path / "r.json"), "--plot", str(tmp_path / "f.png")]
    code = main(argv + (["--strict-gains"] if how == "flag" else []))
    out, err = capfd.readouterr()
    assert code == 2 and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("pushviz: error: controller.k_rho")
    assert "(26) (margin -" in lines[0]
    assert ("--strict-gains" if how == "flag" else "controller.strict_gains") in lines[0]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["short.yaml"]


@pytest.mark.timeout(120)
def test_paper_example_warns_about_45_only(tmp_path, capfd):
    """The paper's gains meet (26), (29), (46) for the Fig. 12 example and fail (45) (see
    tests/evaluation/test_gain_check.py for why)."""
    code = main(["run", str(_short_example(tmp_path)), "--quiet"])
    assert code in (0, 1)
    err = capfd.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "fail (45) (margin" in err[0]
    for label in ("(26)", "(29)", "(46)", "(9)-(11)"):
        assert label not in err[0]
