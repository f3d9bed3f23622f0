"""The run figure's bottom row, one drawer per robot kind (chosen by the kind: see
:meth:`pushviz_drake.robots.base.RobotKind.plot_commands`)."""

from __future__ import annotations

#: Line colours of pusher 0 and 1 in every figure.
PUSHER_COLOURS = ("tab:red", "tab:blue")


def plot_tip_velocities(fig, grid, result) -> None:
    """The dual arm's bottom row, as the first row of the paper's Fig. 16: each finger tip's
    final velocity (66)/(67), x component red and y component blue, in its tool frame."""
    t = result.times
    for i, (side, eq) in enumerate((("left", "(66)"), ("right", "(67)"))):
        ax = fig.add_subplot(grid[2, i])
        ax.plot(t, 100 * result.column(f"vx_{i}"), color="tab:red", label=r"$v_x$")
        ax.plot(t, 100 * result.column(f"vy_{i}"), color="tab:blue", label=r"$v_y$")
        ax.set_xlabel("t (s)")
        ax.set_ylabel("tip velocity (cm/s)")
        ax.legend(fontsize=8)
        ax.set_title(f"{side} tool tip {eq}, tool frame")


def plot_wheel_commands(fig, grid, result) -> None:
    """The Khepera bottom row: each robot's linear (62)-(63) and angular (64) speed."""
    t, s = result.times, result.scenario
    ax = fig.add_subplot(grid[2, 0])
    for i in range(result.pusher_poses.shape[1]):
        ax.plot(t, 100 * result.column(f"v_{i}"), color=PUSHER_COLOURS[i], label=f"v pusher {i}")
    ax.axhline(100 * s.controller.max_speed, color="gray", ls="--", lw=0.8, label="cap")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("v (cm/s)")
    ax.legend(fontsize=8)
    ax.set_title("pusher linear speeds (62)-(63)")

    ax = fig.add_subplot(grid[2, 1])
    for i in range(result.pusher_poses.shape[1]):
        ax.plot(t, result.column(f"omega_{i}"), color=PUSHER_COLOURS[i], label=f"omega pusher {i}")
    ax.set_xlabel("t (s)")
    ax.set_ylabel(r"$\omega$ (rad/s)")
    ax.legend(fontsize=8)
    ax.set_title("pusher angular speeds (64)")
