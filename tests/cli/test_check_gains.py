"""``pushviz check-gains``: exit status and messages, in-process and as a subprocess."""

from __future__ import annotations

import math
import subprocess
import sys

import pytest

from pushviz_drake import cli
from pushviz_drake.core import paper_sec35

SUBPROCESS_TIMEOUT = 120  # s
FAST = ["--samples", "2000"]


def _run(capsys, *argv):
    code = cli.main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def _subprocess(*argv):
    return subprocess.run(
        [sys.executable, "-m", "pushviz_drake.cli", *argv],
        capture_output=True, text=True, timeout=SUBPROCESS_TIMEOUT, check=False,
    )


def test_defaults_are_the_sec35_scenario():
    camera = paper_sec35.paper_sec35_camera()
    assert cli._SEC35_GAINS == (
        paper_sec35.PAPER_SEC35_GAINS.k_rho,
        paper_sec35.PAPER_SEC35_GAINS.k_alpha,
        paper_sec35.PAPER_SEC35_GAINS.k_phi,
    )
    assert cli._SEC35_CAMERA_POSITION == paper_sec35.PAPER_SEC35_CAMERA_POSITION
    assert cli._SEC35_LOOK_AT == paper_sec35.PAPER_SEC35_LOOK_AT
    assert cli._SEC35_FOCAL_PX == pytest.approx(camera.fx, rel=1e-12)
    assert cli._SEC35_IMAGE == (camera.width, camera.height)
    ws = paper_sec35.PAPER_SEC35_WORKSPACE
    assert cli._SEC35_X_RANGE == ws.x_range and cli._SEC35_Y_RANGE == ws.y_range
    assert tuple(math.radians(v) for v in cli._SEC35_YAW_RANGE) == pytest.approx(ws.yaw_range)
    start = paper_sec35.PAPER_SEC35_START
    assert cli._SEC35_START == pytest.approx((start.x, start.y, math.degrees(start.yaw)))


def test_default_example_prints_the_table_and_fails_30(capsys):
    code, out, err = _run(capsys, "check-gains", *FAST)
    assert code == 1
    assert err == ""
    for text in ("closed-loop run", "workspace", "paper min", "(26)", "(29)", "(30)", "(45)",
                 "(46)", "lambda_max(P)"):
        assert text in out
    fail_line = [line for line in out.splitlines() if line.startswith("FAIL")]
    assert len(fail_line) == 1 and "(30)" in fail_line[0]


def test_offset_split_run_passes_when_30_and_45_are_not_counted(capsys):
    code, out, _ = _run(capsys, "check-gains", "--mode", "run", "--phi-split", "offset",
                        "--ignore", "30", "45")
    assert code == 0
    assert "OK: all counted conditions hold" in out
    assert "not counted for the exit status: (30), (45)" in out


def test_gains_violating_26_fail_and_are_named(capsys):
    # k_alpha below (T_phi^max k_phi + T_rho^max k_rho) / T_alpha^min ~ 0.51 along the run.
    code, out, _ = _run(capsys, "check-gains", "--mode", "run", "--phi-split", "offset",
                        "--k-alpha", "0.45", "--ignore", "30", "45")
    assert code == 1
    fail = [line for line in out.splitlines() if line.startswith("FAIL")][0]
    assert "(26)" in fail and "(30)" not in fail


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--k-rho", "-0.2"], "k_rho must be a positive"),
        (["--k-phi", "0"], "k_phi must be a positive"),
        (["--camera-position", "-2", "1", "-1"], "above the plane"),
        (["--camera-position", "-2", "1", "0"], "above the plane"),
        (["--camera-position", "-2", "1", "1e-13", "--look-at", "0", "0", "0"], "singular"),
        (["--fx", "-5"], "focal"),
        (["--x-range", "1", "0"], "x_range"),
        (["--samples", "0"], "num_samples"),
        (["--look-at", "-2", "1", "2"], "look_at"),
    ],
)
def test_invalid_input_exits_2_with_one_line(capsys, argv, message):
    code, out, err = _run(capsys, "check-gains", *argv)
    assert code == 2
    assert out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1
    assert lines[0].startswith("pushviz: error: ") and message in lines[0]


def test_workspace_behind_the_camera_is_an_input_error(capsys):
    code, _, err = _run(capsys, "check-gains", "--camera-position", "0", "0", "1",
                        "--look-at", "1", "0", "0", "--x-range", "-3", "-2",
                        "--target", "-2.5", "0.5", "0", "--start", "-2.2", "0.5", "0")
    assert code == 2
    assert err.startswith("pushviz: error: ") and "in front of the camera" in err


def test_argparse_errors_and_help(capsys):
    assert _run(capsys, "check-gains", "--mode", "bogus")[0] == 2
    assert _run(capsys)[0] == 2  # no subcommand
    code, out, _ = _run(capsys, "--help")
    assert code == 0 and "check-gains" in out
    code, out, _ = _run(capsys, "check-gains", "--help")
    assert code == 0
    for option in ("--k-rho", "--k-alpha", "--k-phi", "--camera-position", "--look-at",
                   "--roll", "--fx", "--cy", "--x-range", "--yaw-range", "--ignore",
                   "--phi-split", "Exit status"):
        assert option in out


def test_subprocess_exit_codes_and_messages():
    ok = _subprocess("check-gains", "--mode", "run", "--phi-split", "offset",
                     "--ignore", "30", "45")
    assert ok.returncode == 0, ok.stderr
    assert "OK: all counted conditions hold" in ok.stdout

    failing = _subprocess("check-gains", "--mode", "workspace", *FAST)
    assert failing.returncode == 1
    assert "FAIL: conditions not satisfied" in failing.stdout

    bad = _subprocess("check-gains", "--k-alpha", "-1")
    assert bad.returncode == 2
    assert bad.stdout == ""
    assert bad.stderr.strip().startswith("pushviz: error: ")
    assert "Traceback" not in bad.stderr and len(bad.stderr.strip().splitlines()) == 1

    helped = _subprocess("--help")
    assert helped.returncode == 0 and "check-gains" in helped.stdout


def test_workspace_outside_the_image_warns(capsys):
    code, out, err = _run(capsys, "check-gains", "--mode", "workspace", "--samples", "500",
                          "--fx", "5000")
    assert code in (0, 1)
    assert err.startswith("pushviz: warning: ") and "outside" in err
    assert "Stability check" in out
