"""Reproduce the paper's Fig. 7: the chosen direction to push against an arbitrary one.

    python examples/paper_fig7.py [--out docs/fig7.png]

The object starts at (-0.5, 0) m and must reach the origin with yaw 0; its initial yaw error
phi is 0 deg (left column) or 90 deg (right column). It moves as the forward-only unicycle (7)
under the image-based law (24)-(25) (forward motion only, no turning limit, as in the paper's
figure), seen by one camera:

- row (a): a camera 5 m straight above the table: the image is a scaled copy of the plane, so
  the approximation T = I of (54) is exact; direction from (53)/(57);
- row (b): a camera at 5 m height, slanted 45 deg: (54) is only an approximation; direction
  from (53)/(57) computed in that camera's images;
- row (c): the camera of (a) and an arbitrary direction, ARBITRARY_ALPHA_DEG off the line to
  the target.

For each run it prints the object's path length, the shortest forward-only path to where it
ended with the same minimum turning radius as the run's own tightest turn (Dubins) and their
ratio, and it saves the figure.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from pushviz_drake.core.camera_model import PinholeCamera, plane_to_image_homography
from pushviz_drake.core.control_law import Gains
from pushviz_drake.core.dubins import sample_path, shortest_path
from pushviz_drake.core.kinematic_loop import simulate_kinematic
from pushviz_drake.evaluation.metrics import path_length

#: The illustrative gains of the paper's Sec. 3.5.
GAINS = Gains(k_rho=0.2, k_alpha=0.7, k_phi=0.4)
START_XY, TARGET = (-0.5, 0.0), (0.0, 0.0, 0.0)
PHI_ERRORS_DEG = (0.0, 90.0)
#: Lateral lever arms (m) of the two pushing points, for the speed cap of (62)-(63).
LEVER_ARM = 0.2
#: Row (c): the pushing direction's angle to the line towards the target at the start.
ARBITRARY_ALPHA_DEG = -40.0
#: Turning radius (m) that stands for "never turns" in the Dubins bound.
STRAIGHT_RADIUS = 100.0
#: Image size and focal length of both cameras (px).
IMAGE, FOCAL = (1280, 960), 1400.0
#: Robot speed cap (m/s), and the integration step and time limit (s).
MAX_SPEED, DT, DURATION = 0.1, 0.05, 200.0


def cameras() -> dict[str, PinholeCamera]:
    """Row (a)/(c): 5 m above the target, looking down; row (b): 5 m high, slanted 45 deg."""
    common = dict(width=IMAGE[0], height=IMAGE[1], fx=FOCAL, fy=FOCAL,
                  cx=IMAGE[0] / 2, cy=IMAGE[1] / 2)
    top = PinholeCamera.from_look_at(position=[-0.25, 0.0, 5.0], look_at=[-0.25, 0.0, 0.0],
                                     roll=0.0, **common)
    slanted = PinholeCamera.from_look_at(position=[-0.25, -5.0, 5.0], look_at=[-0.25, 0.0, 0.0],
                                         roll=0.0, **common)
    return {"top": top, "slanted": slanted}


def run(camera: PinholeCamera, phi_deg: float, *, arbitrary: bool):
    """One kinematic run; returns (result, the start pose)."""
    H = plane_to_image_homography(camera)
    start = np.array([START_XY[0], START_XY[1], math.radians(phi_deg)])
    # m/s per px/s: the top camera's scale at the table (5 m away), for both cameras.
    speed_scale = 5.0 / FOCAL
    r = LEVER_ARM / speed_scale
    y_O = None
    if arbitrary:
        line = math.atan2(TARGET[1] - start[1], TARGET[0] - start[0])
        world = line + math.radians(ARBITRARY_ALPHA_DEG)
        body = world - start[2]
        y_O = np.array([math.cos(body), math.sin(body)])
    result = simulate_kinematic(
        start=start, target=TARGET, H=H, gains=GAINS, max_speed=MAX_SPEED / speed_scale,
        speed_scale=speed_scale, dt=DT, duration=DURATION, r_left=0.0, r_right=0.0,
        r_left_x=-r, r_right_x=r, y_O=y_O, rho_tol_px=1.0, phi_tol=math.radians(0.5),
    )
    return result, start, speed_scale


def tightest_turn(result, speed_scale: float) -> float:
    """The run's smallest turning radius (m): min of v / |omega| over the applied commands
    (at most STRAIGHT_RADIUS, for a run that never turns)."""
    v = speed_scale * result.v[:-1]
    omega = np.abs(result.omega[:-1])
    turning = omega > 1e-9
    radius = float(np.min(v[turning] / omega[turning])) if np.any(turning) else math.inf
    return min(radius, STRAIGHT_RADIUS)


def dubins_path(result, start, radius: float):
    """(start pose, shortest forward-only path) from the start to where the run ended,
    heading along the run's motion direction, turning radius ``radius``."""
    heading = math.atan2(result.y_O[1], result.y_O[0])
    end = result.poses[-1]
    begin = (*start[:2], start[2] + heading)
    return begin, shortest_path(begin, (*end[:2], end[2] + heading), max(radius, 1e-3))


def main(argv: list[str] | None = None) -> dict:
    """Run the six cases, print the table, save the figure; returns {(row, column): result}."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", default="docs/fig7.png", help="figure file")
    args = parser.parse_args(argv)

    import matplotlib  # noqa: PLC0415

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415

    cams = cameras()
    rows = [("(a) top-down camera, chosen direction", cams["top"], False),
            ("(b) slanted camera, chosen direction", cams["slanted"], False),
            ("(c) top-down camera, arbitrary direction", cams["top"], True)]
    fig, axes = plt.subplots(3, 2, figsize=(10, 11), sharex=True, sharey=True)
    print(f"{'row':<44}{'phi0':>6}{'alpha0':>8}{'path (m)':>10}{'Dubins (m)':>12}"
          f"{'ratio':>7}{'R (m)':>7}  end")
    lengths = {}
    for i, (label, camera, arbitrary) in enumerate(rows):
        for j, phi in enumerate(PHI_ERRORS_DEG):
            result, start, speed_scale = run(camera, phi, arbitrary=arbitrary)
            path = path_length(result.poses[:, :2])
            radius = tightest_turn(result, speed_scale)
            begin, dubins = dubins_path(result, start, radius)
            bound = dubins.length
            lengths[(i, j)] = (path, result)
            alpha0 = math.degrees(result.image_states[0, 1])
            end = (f"{result.termination}, {100 * result.position_error:.1f} cm, "
                   f"{abs(math.degrees(result.yaw_error)):.1f} deg")
            print(f"{label:<44}{phi:6.0f}{alpha0:8.1f}{path:10.3f}{bound:12.3f}"
                  f"{path / bound:7.2f}{radius:7.2f}  {end}")
            ax = axes[i, j]
            _draw(ax, result, begin, dubins)
            ax.set_title(f"{label}\nphi0 = {phi:.0f} deg: path {path:.2f} m, "
                         f"{path / bound:.2f} x Dubins", fontsize=9)
    for j, phi in enumerate(PHI_ERRORS_DEG):
        (chosen, ok), (arbitrary, other) = lengths[(0, j)], lengths[(2, j)]
        if other.converged and ok.converged:
            print(f"phi0 = {phi:.0f} deg: the chosen direction's path is "
                  f"{100 * (1 - chosen / arbitrary):.0f} % shorter than the arbitrary one's "
                  f"({chosen:.3f} m against {arbitrary:.3f} m)")
        else:
            print(f"phi0 = {phi:.0f} deg: the chosen direction parks the object "
                  f"({ok.termination}, {chosen:.3f} m of path); the arbitrary one does not "
                  f"({other.termination} {100 * other.position_error:.1f} cm and "
                  f"{abs(math.degrees(other.yaw_error)):.0f} deg from the target)")
    for ax in axes[-1]:
        ax.set_xlabel("x (m)")
    for ax in axes[:, 0]:
        ax.set_ylabel("y (m)")
    fig.tight_layout()
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=100)
    plt.close(fig)
    print(f"wrote {out}")
    return {key: result for key, (_, result) in lengths.items()}


def _draw(ax, result, begin, dubins) -> None:
    """The object's path, its outline every few seconds with the pushing direction (arrow),
    the target, and the Dubins path to where it ended (dashed)."""
    poses = result.poses
    ax.plot(poses[:, 0], poses[:, 1], color="tab:blue", lw=1.5, label="object centre")
    outline = np.array([[-0.1, -0.2], [0.1, -0.2], [0.1, 0.2], [-0.1, 0.2], [-0.1, -0.2]])
    for k in np.linspace(0, len(poses) - 1, 6).astype(int):
        x, y, yaw = poses[k]
        c, s = math.cos(yaw), math.sin(yaw)
        R = np.array([[c, -s], [s, c]])
        box = outline @ R.T + (x, y)
        ax.plot(box[:, 0], box[:, 1], color="0.5", lw=0.8)
        d = R @ result.y_O
        ax.arrow(x, y, 0.12 * d[0], 0.12 * d[1], width=0.006, color="tab:red",
                 length_includes_head=True)
    d = sample_path(begin, dubins)
    ax.plot(d[:, 0], d[:, 1], "k--", lw=0.8, label="Dubins bound")
    ax.plot(TARGET[0], TARGET[1], "kx", ms=8)
    ax.set_aspect("equal")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="lower right")


if __name__ == "__main__":
    main()
