"""The batch summary figure: success by start yaw error, error histograms, path ratios, paths."""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np

#: Bins of the start's |yaw error| (deg) for the success table.
YAW_BINS = (0.0, 30.0, 60.0, 90.0, 135.0, 180.0)
#: At most this many scenarios in the grid of paths (the first ones of the suite), in rows of
#: at most GRID_COLUMNS (at least MIN_GRID_COLUMNS wide, so that a few runs do not make
#: page-sized cells).
GRID_PATHS = 40
GRID_COLUMNS = 8
MIN_GRID_COLUMNS = 4
#: Page layout (inches): figure width; the title band; the top row (table and histograms) with
#: the band under it for its axis labels; side and bottom margins; each cell's title band. The
#: grid's cells are as wide as the columns allow and as tall as the paths' window's aspect says;
#: the figure's height follows, so the grid takes most of it when it has several rows.
FIG_WIDTH_IN = 16.0
TITLE_IN = 0.6
TOP_ROW_IN = 3.4
TOP_LABELS_IN = 0.8
SIDE_IN = 0.6
BOTTOM_IN = 0.2
CELL_TITLE_IN = 0.25
#: Gap between grid columns, as a share of a cell's width.
CELL_WSPACE = 0.08
#: Margin (m) around the table (or the paths) in each cell.
WINDOW_MARGIN = 0.08
#: Resolution of the saved PNG (dots per inch).
SUMMARY_DPI = 90


def success_table(records: list[dict]) -> list[tuple[str, int, float, float, float]]:
    """Rows (|start yaw error| bin, scenarios, success rate, median position error (cm),
    median yaw error (deg)) plus an "all" row. Runs that could not start count as failures."""
    rows = []
    bins = list(zip(YAW_BINS[:-1], YAW_BINS[1:], strict=True)) + [(None, None)]
    for low, high in bins:
        if low is None:
            chosen, label = records, "all"
        else:
            chosen = [r for r in records
                      if low <= r.get("initial_yaw_error_deg", 0.0) < high
                      or (high == YAW_BINS[-1] and r.get("initial_yaw_error_deg") == high)]
            label = f"{low:.0f}-{high:.0f} deg"
        if not chosen:
            continue
        ran = [r for r in chosen if r.get("final_position_error_m") is not None]
        rate = sum(bool(r.get("success")) for r in chosen) / len(chosen)
        pos = yaw = math.nan
        if ran:
            pos = 100 * float(np.median([r["final_position_error_m"] for r in ran]))
            yaw = float(np.median([r["final_yaw_error_deg"] for r in ran]))
        rows.append((label, len(chosen), rate, pos, yaw))
    return rows


def _log_axis(ax) -> None:
    """A log x axis labelled in plain numbers at the powers of ten, and at 2 and 5 times them
    when the axis spans less than two decades (Matplotlib's default labels every minor tick
    of a short span, and the labels overlap)."""
    from matplotlib import ticker  # noqa: PLC0415

    ax.set_xscale("log")
    low, high = ax.get_xlim()
    subs = (1.0, 2.0, 5.0) if np.log10(high / low) < 2.0 else (1.0,)
    ax.xaxis.set_major_locator(ticker.LogLocator(base=10.0, subs=subs))
    ax.xaxis.set_major_formatter(ticker.FuncFormatter(lambda value, _: f"{value:g}"))
    ax.xaxis.set_minor_formatter(ticker.NullFormatter())


def _window(grid: list[dict]):
    """``(low, high, table)``: one window (m) for every cell of the grid. When all runs name the
    same robot kind, the window is its table top (``table``: its ``(low, high)`` corners) and
    every target, with WINDOW_MARGIN; a path that leaves it (an object pushed off the table)
    runs out of the cell. Otherwise (``table`` None) it holds every path and target."""
    from pushviz_drake.robots import ROBOT_KINDS  # noqa: PLC0415

    points = [np.asarray([r["target"][:2]], dtype=float) for r in grid if r.get("target")]
    table = None
    kinds = {r.get("robots") for r in grid}
    if len(kinds) == 1 and (kind := ROBOT_KINDS.get(kinds.pop())) is not None:
        half = np.array(kind.table_size[:2]) / 2
        table = (-half, half)
        points.append(np.vstack(table))
    else:
        points += [np.asarray(r["object_path"], dtype=float)
                   for r in grid if r.get("object_path")]
    if not points:
        return np.array([-1.0, -0.75]), np.array([1.0, 0.75]), None
    everything = np.vstack(points)
    return everything.min(axis=0) - WINDOW_MARGIN, everything.max(axis=0) + WINDOW_MARGIN, table


def plot_summary(records: list[dict], path: str | Path, *, position_tolerance: float = 0.02,
                 yaw_tolerance_deg: float = 2.0) -> Path:
    """Write the summary figure of a batch to ``path`` (PNG)."""
    import matplotlib  # noqa: PLC0415

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415
    from matplotlib.patches import Rectangle  # noqa: PLC0415

    path = Path(path)
    grid = records[:GRID_PATHS]
    low, high, table_top = _window(grid)
    columns = min(GRID_COLUMNS, max(MIN_GRID_COLUMNS, len(grid)))
    grid_rows = max(1, math.ceil(len(grid) / columns))
    width_in = FIG_WIDTH_IN - 2 * SIDE_IN
    cell_w = width_in / (columns + (columns - 1) * CELL_WSPACE)
    cell_h = cell_w * float((high[1] - low[1]) / (high[0] - low[0]))
    grid_in = grid_rows * cell_h + grid_rows * CELL_TITLE_IN
    height_in = TITLE_IN + TOP_ROW_IN + TOP_LABELS_IN + grid_in + BOTTOM_IN
    fig = plt.figure(figsize=(FIG_WIDTH_IN, height_in))
    side = SIDE_IN / FIG_WIDTH_IN
    top = fig.add_gridspec(
        1, 4, left=side, right=1 - side, top=1 - TITLE_IN / height_in,
        bottom=1 - (TITLE_IN + TOP_ROW_IN) / height_in, wspace=0.35,
    )
    ran = [r for r in records if r.get("final_position_error_m") is not None]
    mode = ", ".join(sorted({r.get("mode", "?") for r in records}))
    planned = [r for r in ran if r.get("planner") == "auto" and r.get("legs")]
    plan_text = (
        f"; auto planner: median {np.median([r['face_switches'] for r in planned]):g} face "
        f"switches, {np.median([r['replans'] for r in planned]):g} replans"
        if planned else ""
    )
    fig.suptitle(f"{len(records)} scenarios ({mode}): "
                 f"{sum(bool(r.get('success')) for r in records)} parked within "
                 f"{100 * position_tolerance:g} cm and {yaw_tolerance_deg:g} deg{plan_text}",
                 y=1 - 0.3 * TITLE_IN / height_in, va="center")

    ax = fig.add_subplot(top[0])
    ax.axis("off")
    rows = success_table(records)
    table = ax.table(
        cellText=[[label, n, f"{100 * rate:.1f} %", f"{pos:.2f}", f"{yaw:.2f}"]
                  for label, n, rate, pos, yaw in rows],
        colLabels=["start |yaw err|", "n", "success", "pos. (cm)", "yaw (deg)"],
        colWidths=[0.34, 0.12, 0.18, 0.18, 0.18],
        loc="center", cellLoc="center",
    )
    table.auto_set_font_size(False)
    table.set_fontsize(8)
    table.scale(1.25, 1.6)
    ax.text(0.5, 0.08, "errors: medians", transform=ax.transAxes, ha="center", fontsize=8)
    ax.set_title("success by start yaw error")

    ax = fig.add_subplot(top[1])
    errors = np.array([100 * r["final_position_error_m"] for r in ran])
    if len(errors):
        bins = np.logspace(np.log10(max(errors.min(), 1e-2)), np.log10(max(errors.max(), 1.0)), 25)
        ax.hist(errors, bins=bins, color="tab:blue")
        _log_axis(ax)
    ax.axvline(100 * position_tolerance, color="k", ls="--", label="tolerance")
    ax.set_xlabel("final position error (cm)")
    ax.set_ylabel("scenarios")
    ax.legend()

    ax = fig.add_subplot(top[2])
    yaw = np.array([r["final_yaw_error_deg"] for r in ran])
    if len(yaw):
        bins = np.logspace(np.log10(max(yaw.min(), 1e-3)), np.log10(max(yaw.max(), 10.0)), 25)
        ax.hist(yaw, bins=bins, color="tab:orange")
        _log_axis(ax)
    ax.axvline(yaw_tolerance_deg, color="k", ls="--", label="tolerance")
    ax.set_xlabel("final yaw error (deg)")
    ax.legend()

    ax = fig.add_subplot(top[3])
    # Multi-face runs have no Dubins bound: their path over the multi-face one instead.
    key, bound = ("multiface_path_ratio", "multi-face") if planned else ("path_ratio", "Dubins")
    ratios = [r[key] for r in records if r.get("success") and r.get(key)]
    if ratios:
        ax.hist(ratios, bins=20, color="tab:green")
        ax.axvline(float(np.median(ratios)), color="k", ls="--",
                   label=f"median {np.median(ratios):.2f}")
        ax.legend()
    ax.set_xlabel(f"path / {bound} bound (successful runs)")

    # Label each path by its name without the suite's common prefix ("0019" for
    # "khepera_random_200_0019").
    names = [r["name"] for r in grid]
    prefix = os.path.commonprefix(names) if len(names) > 1 else ""
    prefix = prefix[: prefix.rfind("_") + 1]
    # Each cell: the cell's title band above the axes (hspace is a share of a cell's height).
    cells = fig.add_gridspec(
        grid_rows, columns, left=side, right=1 - side,
        top=(BOTTOM_IN + grid_in - CELL_TITLE_IN) / height_in, bottom=BOTTOM_IN / height_in,
        wspace=CELL_WSPACE, hspace=CELL_TITLE_IN / cell_h,
    )
    arrow = 0.12 * float(np.max(high - low))
    for i, r in enumerate(grid):
        ax = fig.add_subplot(cells[i // columns, i % columns])
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_xlim(low[0], high[0])
        ax.set_ylim(low[1], high[1])
        ax.set_aspect("equal")
        if table_top is not None:
            (tx0, ty0), (tx1, ty1) = table_top
            ax.add_patch(Rectangle((tx0, ty0), tx1 - tx0, ty1 - ty0, facecolor="0.94",
                                   edgecolor="0.75", lw=0.8, zorder=0))
        colour = "tab:green" if r.get("success") else "tab:red"
        if r.get("object_path"):
            xy = np.asarray(r["object_path"])
            ax.plot(xy[:, 0], xy[:, 1], color=colour, lw=1.2)
            ax.plot(*xy[0], "o", color="0.4", ms=3)
        if r.get("target"):
            tx, ty, tyaw = r["target"]
            ax.plot(tx, ty, "x", color="k", ms=5)
            ax.arrow(tx, ty, arrow * math.cos(math.radians(tyaw)),
                     arrow * math.sin(math.radians(tyaw)), width=0.05 * arrow, color="k",
                     length_includes_head=True)
        ax.set_title(r["name"][len(prefix) :] or r["name"], fontsize=8, color=colour, pad=2)
    fig.savefig(path, dpi=SUMMARY_DPI)
    plt.close(fig)
    return path
