"""Figures like the paper's Figs. 12-14 (Kheperas) and 16 (dual arm): images, paths, image
state and pusher commands."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import Polygon  # noqa: E402

from pushviz_drake.robots import robot_kind  # noqa: E402
from pushviz_drake.viz.command_plots import PUSHER_COLOURS  # noqa: E402


def _footprint_at(footprint: np.ndarray, pose) -> np.ndarray:
    x, y, yaw = pose
    c, s = math.cos(yaw), math.sin(yaw)
    return footprint @ np.array([[c, s], [-s, c]]) + np.array([x, y])


def plot_run(result, path: str | Path, *, footprint: np.ndarray, initial_image=None) -> Path:
    """Write a figure of one run: target and first images (if given), the object's and the
    pushers' paths with the target footprint, rho_bar and phi_bar versus time, and each
    pusher's v and omega versus time."""
    path = Path(path)
    s = result.scenario
    t = result.times
    fig = plt.figure(figsize=(13, 10), constrained_layout=True)
    grid = fig.add_gridspec(3, 2, height_ratios=(1.0, 1.1, 0.9))

    for col, (image, title) in enumerate(
        ((result.target_image, "target image"), (initial_image, "initial image"))
    ):
        ax = fig.add_subplot(grid[0, col])
        if image is not None:
            ax.imshow(image)
        else:
            ax.text(0.5, 0.5, f"(no image: {result.scenario.mode} mode)", ha="center", va="center")
        ax.set_title(title)
        ax.set_axis_off()

    ax = fig.add_subplot(grid[1, 0])
    target = s.object.target_pose
    target_pose = (target.x, target.y, math.radians(target.yaw_deg))
    ax.add_patch(
        Polygon(
            _footprint_at(footprint, target_pose),
            closed=True,
            fill=True,
            alpha=0.25,
            color="tab:green",
            label="target",
        )
    )
    for k, style in ((0, ":"), (-1, "-")):
        ax.add_patch(
            Polygon(
                _footprint_at(footprint, result.object_poses[k]),
                closed=True,
                fill=False,
                ls=style,
                color="k",
                label="initial" if k == 0 else "final",
            )
        )
    ax.plot(result.object_poses[:, 0], result.object_poses[:, 1], "k-", lw=1.5, label="object G")
    for i in range(result.pusher_poses.shape[1]):
        ax.plot(
            result.pusher_poses[:, i, 0],
            result.pusher_poses[:, i, 1],
            "-",
            color=PUSHER_COLOURS[i],
            lw=1.0,
            label=f"pusher {i}",
        )
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    m = result.metrics
    ax.set_title(
        f"paths: final error {100 * m['final_position_error_m']:.1f} cm, "
        f"{m['final_yaw_error_deg']:.2f} deg ({'success' if m['success'] else 'failure'})"
    )
    ax.legend(loc="best", fontsize=8)

    ax = fig.add_subplot(grid[1, 1])
    ax.plot(t, result.column("rho_bar"), color="tab:purple", label=r"$\bar\rho$ (px)")
    ax.set_xlabel("t (s)")
    ax.set_ylabel(r"$\bar\rho$ (px)")
    ax2 = ax.twinx()
    ax2.plot(t, np.degrees(result.column("phi_bar")), color="tab:orange", label=r"$\bar\phi$ (deg)")
    ax2.set_ylabel(r"$\bar\phi$ (deg)")
    ax.set_title("image state")
    lines = ax.get_lines() + ax2.get_lines()
    ax.legend(lines, [ln.get_label() for ln in lines], loc="upper right", fontsize=8)

    robot_kind(s).plot_commands(fig, grid, result)
    return _save(fig, s, path)


def _save(fig, s, path: Path) -> Path:
    fig.suptitle(f"{s.name}: {s.robots}, {s.mode} mode")
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path
