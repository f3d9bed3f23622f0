"""`pushviz run` on bad input: one line naming the field, exit status 2, no output file."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from pushviz_drake import cli

#: A valid, short projected-mode scenario the bad cases are appended to.
BASE = "name: bad\nmode: projected\nduration: 1\n"
#: A bow tie: its edges cross, its signed area is zero.
BOW_TIE = "[[0, 0], [0.3, 0.3], [0.3, 0], [0, 0.3]]"
NOT_CONVEX = "[[0, 0], [0.4, 0], [0.1, 0.1], [0.4, 0.3], [0, 0.3]]"

# (case id, scenario text, text the error line must contain)
BAD_SCENARIOS = [
    ("malformed-yaml", BASE + "object: {mass: 1\n", "line"),
    ("bad-indentation", "name: bad\n  mode: projected\n", "line 2"),
    ("unknown-key", BASE + "colour: red\n", "colour: unknown field"),
    ("unknown-nested-key", BASE + "camera: {zoom: 2}\n", "camera.zoom: unknown field"),
    ("wrong-type", BASE + "object: {mass: heavy}\n", "object.mass: expected a number"),
    ("wrong-type-int", BASE + "camera: {width: 12.5}\n", "camera.width: expected an integer"),
    ("section-as-scalar", BASE + "object: box\n", "object: expected a mapping"),
    ("list-item", BASE + "object: {size: [0.8, big]}\n", "object.size[1]: expected a number"),
    ("negative-mass", BASE + "object: {mass: -1}\n", "object.mass: must be positive"),
    ("nan-pose", BASE + "object: {initial_pose: {x: .nan}}\n",
     "object.initial_pose.x: must be a finite number"),
    ("infinite-gain", BASE + "controller: {k_rho: .inf}\n", "controller.k_rho: must be a finite"),
    ("zero-image-size", BASE + "camera: {width: 0}\n", "camera.width/height: must be positive"),
    ("camera-below-table", BASE + "camera: {position: [0, -1, -0.5]}\n",
     "camera.position: the camera must be above the table"),
    ("target-out-of-view",
     BASE + "object: {target_pose: {x: 0.5, y: 0.4, yaw_deg: 0}}\ncamera: {fov_y_deg: 30}\n",
     "object.target_pose: not entirely inside the camera's image"),
    ("non-convex-polygon", BASE + f"object: {{shape: polygon, vertices: {NOT_CONVEX}}}\n",
     "object.vertices: the footprint must be a simple convex polygon"),
    ("self-intersecting-polygon", BASE + f"object: {{shape: polygon, vertices: {BOW_TIE}}}\n",
     "object.vertices:"),
    ("initial-off-table", BASE + "object: {initial_pose: {x: 0.8, y: 0.2, yaw_deg: 0}}\n",
     "object.initial_pose: the object's footprint does not fit on the 2 x 1.5 m table"),
    ("target-off-table", BASE + "object: {target_pose: {x: 0, y: 0.7, yaw_deg: 0}}\n",
     "object.target_pose: the object's footprint does not fit on the 2 x 1.5 m table"),
    ("off-the-dual-arm-table",
     BASE + "robots: dual_arm\nobject: {initial_pose: {x: 0, y: -0.3, yaw_deg: 0}}\n",
     "object.initial_pose: the object's footprint does not fit on the 2 x 0.8 m table"),
    ("missing-target-image", BASE + "object: {target_image: missing.png}\n",
     "object.target_image: no such file"),
    ("unreadable-target-image", BASE + "object: {target_image: junk.png}\n",
     "object.target_image:"),
    ("blank-target-image", BASE + "object: {target_image: blank.png}\n",
     "object.target_image: no object detected"),
    ("wrong-size-target-image", BASE + "object: {target_image: small.png}\n",
     "object.target_image:"),
]


def _images(folder: Path) -> None:
    """A blank table image (no object) of the default camera's size, a small one, junk."""
    import cv2

    table = np.full((960, 1280, 3), (92, 107, 82), dtype=np.uint8)
    assert cv2.imwrite(str(folder / "blank.png"), table)
    assert cv2.imwrite(str(folder / "small.png"), table[:100, :100])
    (folder / "junk.png").write_text("not an image")


def _outputs(folder: Path) -> list[str]:
    return ["--json", str(folder / "out" / "r.json"), "--plot", str(folder / "f.png"),
            "--html", str(folder / "replay.html")]


def _assert_one_line_error(code, capfd, folder, before, needle):
    out, err = capfd.readouterr()
    lines = err.strip().splitlines()
    assert code == 2, err
    assert len(lines) == 1, err
    assert lines[0].startswith("pushviz: error: ") and needle in lines[0], lines[0]
    assert "Traceback" not in err
    assert out == ""
    assert sorted(folder.rglob("*")) == before  # no output, no partial file, no new folder


@pytest.mark.timeout(60)
@pytest.mark.parametrize("text, needle", [c[1:] for c in BAD_SCENARIOS],
                         ids=[c[0] for c in BAD_SCENARIOS])
def test_bad_scenario_is_one_line_exit_2_and_no_output(tmp_path, capfd, text, needle):
    _images(tmp_path)
    scenario = tmp_path / "bad.yaml"
    scenario.write_text(text)
    before = sorted(tmp_path.rglob("*"))
    # Without --quiet: the progress line must not come before the error either.
    code = cli.main(["run", str(scenario), *_outputs(tmp_path)])
    _assert_one_line_error(code, capfd, tmp_path, before, needle)


@pytest.mark.parametrize(
    "extra, needle",
    [
        (["--json", "OUT_DIR"], "--json: "),  # an existing folder
        (["--plot", "A_FILE/f.png"], "--plot: cannot write"),  # below a file
        (["--json", "SAME", "--plot", "SAME"], "the same file"),
    ],
)
def test_bad_output_path_is_an_error_before_the_run(tmp_path, capfd, extra, needle):
    (tmp_path / "OUT_DIR").mkdir()
    (tmp_path / "A_FILE").write_text("")
    scenario = tmp_path / "ok.yaml"
    scenario.write_text(BASE)
    before = sorted(tmp_path.rglob("*"))
    argv = [str(tmp_path / a) if a in ("OUT_DIR", "SAME") else
            str(tmp_path) + "/" + a if a.startswith("A_FILE") else a for a in extra]
    code = cli.main(["run", str(scenario), "--quiet", *argv])
    _assert_one_line_error(code, capfd, tmp_path, before, needle)


@pytest.mark.timeout(120)
def test_a_failing_writer_leaves_no_output_at_all(tmp_path, capfd, monkeypatch):
    """The replay is written before the figure: when the figure fails, neither the replay nor
    a half-written file stays, and the folder made for the JSON is removed."""
    import pushviz_drake.viz.plots as plots

    def broken_plot(result, path, **kwargs):
        Path(path).write_bytes(b"half a png")
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(plots, "plot_run", broken_plot)
    scenario = tmp_path / "short.yaml"
    scenario.write_text(BASE)
    code = cli.main(["run", str(scenario), "--quiet", *_outputs(tmp_path)])
    out, err = capfd.readouterr()
    assert code == 2
    lines = [line for line in err.strip().splitlines() if "warning" not in line]
    assert len(lines) == 1 and "writing the outputs" in lines[0] and "No space" in lines[0]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["short.yaml"]
