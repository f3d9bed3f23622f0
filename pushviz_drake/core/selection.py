"""From two sets of image features to the task: motion direction, pushing points, image state.

Body-fixed quantities (the motion direction ``y_O`` and the pushing points) live in the object's
own frame O, which the image reaches through the object's measured homography ``H`` (object
top-face metres -> image-frame pixels). Choosing them uses only the current and the target
image plus the object's known footprint; the per-frame image state uses only the current image
and the target image.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from pushviz_drake.core.angles import motion_frame_axes
from pushviz_drake.core.control_law import Gains
from pushviz_drake.core.direction import select_motion_direction
from pushviz_drake.core.homography import apply_homography, map_direction
from pushviz_drake.core.image_state import ImageState, image_state, lyapunov_value
from pushviz_drake.core.polygon import face_normals, inward_normal
from pushviz_drake.core.push_points import NoPushingRegionError, PushPoints, pushing_points

_ORIGIN = np.zeros(2)
#: Resolution of the search over pushable directions when the optimum of (53) is not pushable.
DIRECTION_GRID = 1440
#: The ways of choosing the motion direction, see :func:`select_task`.
DIRECTION_MODES = ("optimal", "face_normal", "face_normal_centre")


@dataclass(frozen=True)
class LeverArms:
    """Lever arms of the pushing points about the reference point (object frame, metres).

    left, right: |r_L|, |r_R| for (44); left_x, right_x: their components along the motion
    frame's x axis (y_O turned by -90 deg; the left point's is negative) for (62)-(63). They
    are the object's own geometry, not a calibration: the servo turns them into its units by
    the same documented ``speed_scale`` that turns its image speeds into robot speeds.
    """

    left: float
    right: float
    left_x: float
    right_x: float


@dataclass(frozen=True)
class Selection:
    """The task chosen once at the start (and again on re-selection)."""

    #: Unit motion direction in the object frame O.
    y_O: np.ndarray
    #: Pushing points and lever arms in O (metres).
    push: PushPoints
    #: Inward unit normals of the contour at P_L and P_R, in O.
    normal_L: np.ndarray
    normal_R: np.ndarray
    #: The image state at selection time, for the chosen direction.
    state: ImageState
    #: alpha_bar of the exact solution of (53) (T = I), and whether (42) could be met.
    alpha_optimal: float
    feasible: bool
    #: True when the direction came from a search over candidates: the face normals, or the
    #: direction grid when the optimum of (53) had no pushing region.
    searched: bool
    #: The body point (in O, metres) whose image plays G in the image state (6): the centre
    #: G itself (the origin of O), or, for face-normal pushes, the midpoint of the pushing
    #: points (see :func:`select_task`).
    reference: np.ndarray = field(default_factory=lambda: np.zeros(2))
    #: Smallest turning radius (m) the pushes can give the reference point without the
    #: robots sliding along the face: D / mu, D the depth of G ahead of the reference along y
    #: (0 when the reference is G). See :func:`select_task`.
    sliding_radius: float = 0.0
    #: A turn in place (:mod:`pushviz_drake.core.turning`): +1 counter-clockwise, -1
    #: clockwise, with P_L and P_R on opposite faces; 0 for a push along ``y_O``.
    turn: int = 0

    @property
    def push_directions(self) -> tuple[np.ndarray, np.ndarray]:
        """The directions in which the robots at P_L and P_R push (object frame): ``y_O``
        both, or for a turn each point's inward normal."""
        if self.turn:
            return self.normal_L, self.normal_R
        return self.y_O, self.y_O

    @property
    def lever_arms(self) -> LeverArms:
        """Lever arms about ``reference`` (metres, object frame); for (44) each length is at
        least ``sliding_radius``."""
        x_axis, _ = motion_frame_axes(self.y_O)
        r_L = self.push.P_L - self.reference
        r_R = self.push.P_R - self.reference
        return LeverArms(
            left=max(float(np.linalg.norm(r_L)), self.sliding_radius),
            right=max(float(np.linalg.norm(r_R)), self.sliding_radius),
            left_x=float(r_L @ x_axis),
            right_x=float(r_R @ x_axis),
        )


def image_state_for(
    H: np.ndarray, H_target: np.ndarray, y_O: np.ndarray, reference: np.ndarray = _ORIGIN
) -> tuple[ImageState, np.ndarray, np.ndarray]:
    """x_bar of eq. (6) in the image for body direction ``y_O`` and body point ``reference``
    (G by default); also y_bar and y_bar* (the image directions at that point)."""
    G = apply_homography(H, reference)
    G_star = apply_homography(H_target, reference)
    y_bar = map_direction(H, reference, y_O)
    y_bar_star = map_direction(H_target, reference, y_O)
    return image_state(G, G_star, y_bar, y_bar_star), y_bar, y_bar_star


def select_task(
    H: np.ndarray,
    H_target: np.ndarray,
    footprint: np.ndarray,
    *,
    gains: Gains,
    mu: float,
    delta_gamma: float,
    margin: float,
    directions: str = "optimal",
    pusher_radius: float = 0.0,
    only: np.ndarray | None = None,
) -> Selection:
    """Motion direction (Sec. 4) and pushing points (Sec. 5) from the first and target images.

    ``directions="optimal"``: first the exact solution of (53) with T = I, iterated four
    times so that phi_bar is evaluated for the chosen direction (phi_bar depends slightly on
    the direction under perspective): the fixed-point search of
    :func:`~pushviz_drake.core.direction.select_motion_direction`. A box only admits motion
    directions within atan(mu) of a face normal (elsewhere (59) has no region); when the
    optimum is not pushable, the pushable direction with the smallest Lyapunov value (54)
    (without its rho_bar term, which (53) does not vary) among those meeting (42) is taken (a
    search over ``DIRECTION_GRID`` directions), or, when none meets (42), the one violating it
    least.

    ``directions="face_normal"``: the same choice, made among the inward normals of the
    footprint's edges only. This is Sec. 6.1's condition for pushers that can only push
    forwards: both pushing points at the same depth along y, which on one flat face means y is
    that face's normal. The two pushes are then parallel to the normal and lie symmetrically
    about G (for a face G projects onto), so a speed difference between the robots turns the
    object with the full lever arm. Pushing along a tilted direction instead moves the line of
    motion towards one point and leaves the object almost no turning authority to that side.
    The point that plays G in the image state is then M, the midpoint of the two pushers'
    centres at contact (the pushing points' midpoint moved ``pusher_radius`` back along the
    normal). Two round robots that push along y and turn with the object (to keep pushing
    along y) carry the object, without sliding, about a point of the line through their
    centres, so M moves exactly along y as the unicycle (7) assumes. G, a depth d ahead of
    that line, drifts sideways at omega d instead, and even the face midpoint drifts at
    omega times the robots' radius: a bias of a degree or two in the direction of motion,
    which is enough to freeze alpha_bar and phi_bar at a few degrees (where (25) gives
    omega = 0) while rho_bar goes to zero. With M the lever arms of (5) are nearly lateral and
    the lateral robot actions of Sec. 6.1 vanish. Reaching M* with phi_bar = 0 is reaching the
    target pose.

    Turning about a point of that line at curvature kappa moves G sideways at kappa D times
    its forward speed (D the depth of G ahead of M); the floor's friction on the object then
    has that ratio of lateral to forward force, which the robots can only supply by friction
    at the face: kappa D <= mu. Faster turns make one robot fall behind and the object turn at
    what friction allows (a fraction of the command, measured: a fifth on the 0.4 m deep
    face). So the limit (43)-(44) uses a turning radius of at least D / mu
    (``Selection.sliding_radius``), which keeps the commanded motion one the pushes can make.

    ``directions="face_normal_centre"``: face-normal directions as above, but G itself plays
    G in the image state, as in the paper's (5): for pushers that can also push sideways (the
    arms' finger tips), which give the pushing points the lateral velocities -r_y omega of (5)
    and so turn the object about G. No sliding radius then limits the turn.

    ``only``: the motion direction (object frame) imposed, for example by a planned leg's
    face; its pushing points and reference point are chosen as above.

    Raises ValueError when the object already sits on its target (no direction to the goal),
    NoPushingRegionError when no direction at all is pushable.
    """
    if directions not in DIRECTION_MODES:
        raise ValueError(f"directions must be one of {DIRECTION_MODES}, got {directions!r}")
    footprint = np.asarray(footprint, dtype=float)
    k = dict(k_rho=gains.k_rho, k_alpha=gains.k_alpha, k_phi=gains.k_phi)
    if only is not None:
        y_O, push = _best_pushable(
            H, H_target, footprint, np.asarray(only, dtype=float)[None, :], k, mu,
            delta_gamma, margin, directions, pusher_radius,
        )
        return _selection(H, H_target, footprint, y_O, push, math.nan, True, directions,
                          pusher_radius, margin, mu)
    found = select_motion_direction(H, H_target, gains, margin=margin, iterations=4)
    y_O, choice = found.y_O, found.choice
    searched = directions in ("face_normal", "face_normal_centre")
    if not searched:
        try:
            push = pushing_points(footprint, _ORIGIN, y_O, mu=mu, delta_gamma=delta_gamma)
        except NoPushingRegionError:
            searched = True
    if searched:
        candidates = (
            face_normals(footprint)
            if directions in ("face_normal", "face_normal_centre")
            else _unit_grid(DIRECTION_GRID)
        )
        y_O, push = _best_pushable(
            H, H_target, footprint, candidates, k, mu, delta_gamma, margin, directions,
            pusher_radius,
        )
    return _selection(H, H_target, footprint, y_O, push, choice.alpha_bar, searched, directions,
                      pusher_radius, margin, mu)


def _selection(H, H_target, footprint, y_O, push, alpha_optimal, searched, directions,
               pusher_radius, margin, mu) -> Selection:
    reference = _reference(push, y_O, directions, pusher_radius)
    state, _, _ = image_state_for(H, H_target, y_O, reference)
    a = math.pi / 2 - margin
    return Selection(
        y_O=y_O,
        push=push,
        normal_L=inward_normal(footprint, push.P_L),
        normal_R=inward_normal(footprint, push.P_R),
        state=state,
        alpha_optimal=alpha_optimal,
        feasible=bool(abs(state.alpha_bar) <= a + 1e-9 and abs(state.psi_bar) <= a + 1e-9),
        searched=searched,
        reference=reference,
        sliding_radius=sliding_radius(reference, y_O, mu),
    )


def sliding_radius(reference: np.ndarray, y_O: np.ndarray, mu: float) -> float:
    """D / mu: the smallest turning radius (m) pushes at ``reference`` along ``y_O`` give the
    object without the robots sliding along the face, D the depth of G ahead of the reference
    (see :func:`select_task`)."""
    depth = float((_ORIGIN - reference) @ y_O)
    return max(depth, 0.0) / mu


def turning_radius_of(footprint: np.ndarray, y_O: np.ndarray, *, mu: float, delta_gamma: float,
                      directions: str, pusher_radius: float) -> float:
    """The sliding radius (m) of a push along ``y_O`` with the pushing points and reference
    point :func:`select_task` would choose (0 for G as the reference)."""
    push = pushing_points(np.asarray(footprint, float), _ORIGIN, y_O, mu=mu,
                          delta_gamma=delta_gamma)
    return sliding_radius(_reference(push, y_O, directions, pusher_radius), y_O, mu)


def _reference(
    push: PushPoints, y_O: np.ndarray, directions: str, pusher_radius: float
) -> np.ndarray:
    """The body point that plays G: for face-normal pushes the midpoint of the robots' centres
    at contact, (P_L + P_R) / 2 - radius * y (y is the face's inward normal), else G."""
    if directions == "face_normal":
        return 0.5 * (push.P_L + push.P_R) - pusher_radius * np.asarray(y_O, dtype=float)
    return _ORIGIN


def _unit_grid(n: int) -> np.ndarray:
    theta = np.linspace(-math.pi, math.pi, n, endpoint=False)
    return np.column_stack([np.cos(theta), np.sin(theta)])


def _best_pushable(
    H, H_target, footprint, candidates, k, mu, delta_gamma, margin, directions, pusher_radius
):
    """The pushable candidate direction with the smallest (violation of (42), V of (54) without
    its rho_bar term)."""
    a = math.pi / 2 - margin
    best = None
    for y_O in candidates:
        try:
            push = pushing_points(footprint, _ORIGIN, y_O, mu=mu, delta_gamma=delta_gamma)
        except NoPushingRegionError:
            continue
        reference = _reference(push, y_O, directions, pusher_radius)
        state, _, _ = image_state_for(H, H_target, y_O, reference)
        violation = max(abs(state.alpha_bar), abs(state.psi_bar)) - a
        # (53) compares directions by V of (54) at one rho_bar; with a reference point per
        # face rho_bar differs by the offsets between them, which must not decide.
        key = (max(violation, 0.0), lyapunov_value(replace(state, rho_bar=0.0), **k))
        if best is None or key < best[0]:
            best = (key, y_O, push)
    if best is None:
        raise NoPushingRegionError(f"no motion direction of this object is pushable with mu={mu}")
    return best[1], best[2]


@dataclass(frozen=True)
class ServoGeometry:
    """What the servo measures in one image, in image-frame pixels."""

    state: ImageState
    #: Image of the reference point (G, or M for face-normal pushes) and of the motion
    #: direction y there.
    centre: np.ndarray
    y_bar: np.ndarray


def servo_geometry(H: np.ndarray, H_target: np.ndarray, selection: Selection) -> ServoGeometry:
    """Image state (6) for the selected direction and reference point."""
    state, y_bar, _ = image_state_for(H, H_target, selection.y_O, selection.reference)
    return ServoGeometry(
        state=state, centre=apply_homography(H, selection.reference), y_bar=y_bar
    )
