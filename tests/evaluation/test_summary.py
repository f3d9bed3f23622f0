"""The bench summary figure: its grid of paths shows each run's data and fills the page.

Checked on the figure itself (the ``saved_figures`` fixture), not on the PNG: which axes the
grid has, what each one plots, and where the grid's axes sit on the page.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from matplotlib.patches import Rectangle

from pushviz_drake.evaluation.summary import GRID_COLUMNS, GRID_PATHS, SUMMARY_DPI, plot_summary
from pushviz_drake.robots import robot_kind

#: Layout thresholds for a full grid (GRID_PATHS Khepera runs of ``_records``). Measured with
#: these records: the grid's axes span 61 % of the figure's height and cover 46 % of its area,
#: each cell 156 x 127 px at the saved SUMMARY_DPI (90). The layout before (10 columns of one
#: window around all paths, under a 4.5-unit band for the histograms) gave 39 %, 22 % and
#: 101 x 93 px cells with the same records (and 39 %, 14 %, 62 x 93 px on the first 40 runs of
#: the random 200 suite, whose paths span a tall, narrow window).
MIN_GRID_HEIGHT_SHARE = 0.55
MIN_GRID_AREA_SHARE = 0.40
MIN_CELL_WIDTH_PX = 140


def _records(n: int) -> list[dict]:
    """``n`` Khepera runs with distinct arcs as object paths, every second one a success."""
    rng = np.random.default_rng(3)
    records = []
    for i in range(n):
        start = rng.uniform([-0.8, -0.6], [0.8, 0.6])
        angle = rng.uniform(-math.pi, math.pi)
        s = np.linspace(0.0, 1.0, 30)[:, None]
        path = start + 0.5 * s * np.array([math.cos(angle), math.sin(angle)]) + 0.1 * s**2
        records.append({
            "name": f"suite_{i:04d}", "mode": "projected", "robots": "khepera",
            "success": i % 2 == 0, "termination": "converged",
            "final_position_error_m": 0.01 + 0.01 * i, "final_yaw_error_deg": 0.5 + i,
            "initial_yaw_error_deg": (7.0 * i) % 180, "path_ratio": 1.0 + 0.01 * i,
            "object_path": path.tolist(), "target": [*path[-1], 90.0],
        })
    return records


def _grid_cells(figure, records):
    titles = {r["name"][len("suite_") :]: r for r in records}
    return [(ax, titles[ax.get_title()]) for ax in figure.axes if ax.get_title() in titles]


def test_summary_grid_has_one_cell_per_run_with_its_path_and_the_table(tmp_path, saved_figures):
    records = _records(GRID_PATHS + 5)  # more than the grid holds: the first GRID_PATHS shown
    plot_summary(records, tmp_path / "summary.png")
    (figure,) = saved_figures
    cells = _grid_cells(figure, records)
    assert sorted(r["name"] for _, r in cells) == [r["name"] for r in records[:GRID_PATHS]]
    lx, ly, _ = robot_kind("khepera").table_size
    for ax, record in cells:
        path = ax.get_lines()[0]
        np.testing.assert_allclose(path.get_xydata(), record["object_path"])
        np.testing.assert_allclose(ax.get_lines()[-1].get_xydata(), [record["target"][:2]])
        (table,) = [p for p in ax.patches if isinstance(p, Rectangle)]
        assert (table.get_width(), table.get_height()) == pytest.approx((lx, ly))
        # Every cell shows the whole table, the same window for all.
        x0, x1 = ax.get_xlim()
        y0, y1 = ax.get_ylim()
        assert x0 < -lx / 2 and x1 > lx / 2 and y0 < -ly / 2 and y1 > ly / 2
    # Rows of GRID_COLUMNS: the first row's cells share one top edge, GRID_COLUMNS of them.
    for ax, _ in cells:
        ax.apply_aspect()
    tops = [round(ax.get_position().y1, 6) for ax, _ in cells]
    assert tops.count(max(tops)) == GRID_COLUMNS
    assert len(set(tops)) == math.ceil(GRID_PATHS / GRID_COLUMNS)


def test_summary_grid_takes_most_of_the_page(tmp_path, saved_figures):
    records = _records(GRID_PATHS)
    plot_summary(records, tmp_path / "summary.png")
    (figure,) = saved_figures
    boxes = []
    for ax, _ in _grid_cells(figure, records):
        ax.apply_aspect()  # the box equal-aspect axes really get
        boxes.append(ax.get_position())
    height_share = max(b.y1 for b in boxes) - min(b.y0 for b in boxes)
    area_share = sum(b.width * b.height for b in boxes)
    cell_width_px = boxes[0].width * figure.get_size_inches()[0] * SUMMARY_DPI
    report = f"height {height_share:.2f}, area {area_share:.2f}, cell {cell_width_px:.0f} px"
    assert height_share >= MIN_GRID_HEIGHT_SHARE, report
    assert area_share >= MIN_GRID_AREA_SHARE, report
    assert cell_width_px >= MIN_CELL_WIDTH_PX, report
    # The grid is the figure's lower part, under the histograms' row.
    top_row = [ax for ax in figure.axes if ax.get_xlabel().startswith("final position error")]
    assert top_row[0].get_position().y0 > max(b.y1 for b in boxes)
