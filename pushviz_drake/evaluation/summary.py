"""The batch summary figure: success by start yaw error, error histograms, path ratios, paths."""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np

#: Bins of the start's |yaw error| (deg) for the success table.
YAW_BINS = (0.0, 30.0, 60.0, 90.0, 135.0, 180.0)
#: At most this many scenarios in the grid of paths (the first ones of the suite).
GRID_PATHS = 40
GRID_COLUMNS = 10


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


def plot_summary(records: list[dict], path: str | Path, *, position_tolerance: float = 0.02,
                 yaw_tolerance_deg: float = 2.0) -> Path:
    """Write the summary figure of a batch to ``path`` (PNG)."""
    import matplotlib  # noqa: PLC0415

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415

    path = Path(path)
    grid = records[:GRID_PATHS]
    grid_rows = max(1, math.ceil(len(grid) / GRID_COLUMNS))
    fig = plt.figure(figsize=(16, 7 + 1.5 * grid_rows))
    outer = fig.add_gridspec(2, 1, height_ratios=[4.5, 1.5 * grid_rows], hspace=0.25)
    top = outer[0].subgridspec(1, 4, wspace=0.35)
    ran = [r for r in records if r.get("final_position_error_m") is not None]
    mode = ", ".join(sorted({r.get("mode", "?") for r in records}))
    fig.suptitle(f"{len(records)} scenarios ({mode}): "
                 f"{sum(bool(r.get('success')) for r in records)} parked within "
                 f"{100 * position_tolerance:g} cm and {yaw_tolerance_deg:g} deg")

    ax = fig.add_subplot(top[0])
    ax.axis("off")
    rows = success_table(records)
    table = ax.table(
        cellText=[[label, n, f"{100 * rate:.0f} %", f"{pos:.2f}", f"{yaw:.2f}"]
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
    ratios = [r["path_ratio"] for r in records if r.get("success") and r.get("path_ratio")]
    if ratios:
        ax.hist(ratios, bins=20, color="tab:green")
        ax.axvline(float(np.median(ratios)), color="k", ls="--",
                   label=f"median {np.median(ratios):.2f}")
        ax.legend()
    ax.set_xlabel("path / Dubins bound (successful runs)")

    # Label each path by its name without the suite's common prefix ("0019" for
    # "khepera_random_200_0019").
    names = [r["name"] for r in grid]
    prefix = os.path.commonprefix(names) if len(names) > 1 else ""
    prefix = prefix[: prefix.rfind("_") + 1]
    cells = outer[1].subgridspec(grid_rows, GRID_COLUMNS, wspace=0.05, hspace=0.3)
    # One window for every cell: all paths and targets, with a margin (m).
    points = [np.asarray(r["object_path"], dtype=float) for r in grid if r.get("object_path")]
    points += [np.asarray([r["target"][:2]], dtype=float) for r in grid if r.get("target")]
    if points:
        everything = np.vstack(points)
        low, high = everything.min(axis=0) - 0.1, everything.max(axis=0) + 0.1
    else:
        low, high = np.array([-1.0, -0.75]), np.array([1.0, 0.75])
    arrow = 0.12 * float(np.max(high - low))
    for i, r in enumerate(grid):
        ax = fig.add_subplot(cells[i // GRID_COLUMNS, i % GRID_COLUMNS])
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_xlim(low[0], high[0])
        ax.set_ylim(low[1], high[1])
        ax.set_aspect("equal")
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
        ax.set_title(r["name"][len(prefix) :] or r["name"], fontsize=6, color=colour)
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path
