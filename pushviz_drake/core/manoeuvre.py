"""The ``auto`` planner's decisions, one camera frame at a time: plan from the current and the
target image, follow the legs, switch faces, replan (a stall, a drift off the plan).

The state is a :class:`Manoeuvre`; :func:`manoeuvre_step` gives the next one. Each leg is
driven by the paper's law towards the goal this module hands the servo (an object
homography: the image the object would make at the goal pose); its motion direction and
pushing points are the selector's (Secs. 4-5) restricted to the leg's face. A plan that is
one forward leg along the face the paper's own selection picks is executed as the paper's
single leg (the goal is the target image itself from the start), so tasks the paper's system
parks are parked the same way.

No camera model and no ground truth: the plan frame, the goals and the workspace come from
the object's measured homographies (:mod:`pushviz_drake.core.planning`).
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from pushviz_drake.core.angles import wrap_angle
from pushviz_drake.core.end_game import end_game_legs
from pushviz_drake.core.homography import apply_homography, map_direction
from pushviz_drake.core.plan_follow import FollowSettings, Progress, follow_step
from pushviz_drake.core.planning import (
    TURN_ARC,
    Leg,
    NoPlanError,
    Plan,
    PlanSettings,
    PushAxis,
    goal_homography,
    make_checker,
    plane_polygon,
    push_axes,
    rigid_pose,
)
from pushviz_drake.core.turn_planning import MIN_TURN, plan_with_turns, turn_fits
from pushviz_drake.core.turning import turn_selection
from pushviz_drake.core.unicycle import pose_matrix


@dataclass(frozen=True)
class LegRecord:
    """One leg as started, for the run's results: the pushed face's motion direction (object
    frame), the goal's image point and direction (image-frame pixels, at G; for the last leg
    the target's), the planned length (m of G's path), and the time it started (s). A turn
    in place (``turn`` +1 CCW, -1 CW) has no motion direction (0, 0), the image direction
    of the body's x axis at the goal, and ``TURN_ARC`` m per radian turned as its length."""

    direction: tuple
    goal_point: tuple
    goal_direction: tuple
    length: float
    start_time: float
    turn: int = 0


@dataclass(frozen=True)
class Manoeuvre:
    """Where the plan stands: the plan and the homography of its frame, the progress, and the
    run's record (legs started, replans, planning time)."""

    plan: Plan | None = None
    H_plan: np.ndarray | None = None
    progress: Progress = Progress()
    #: The single paper leg (goal: the target image from the start).
    paper_leg: bool = False
    legs: tuple[LegRecord, ...] = ()
    replans: int = 0
    planning_time: float = 0.0
    #: Why no plan exists ("" while one does or none was asked for).
    infeasible: str = ""

    @property
    def leg(self):
        return None if self.plan is None else self.plan.legs[self.progress.leg]

    @property
    def final(self) -> bool:
        """The current leg is the last: the goal is (or becomes) the target itself."""
        return self.plan is None or self.progress.leg == len(self.plan.legs) - 1


@dataclass(frozen=True)
class PlannerContext:
    """What plans are made with: the object's footprint (object frame), the workspace polygon
    (image-frame pixels), the turning radius of G pushing along a direction, the settings."""

    footprint: np.ndarray
    workspace_px: np.ndarray
    radius_of: Callable[[np.ndarray], float]
    plan_settings: PlanSettings
    follow_settings: FollowSettings
    #: True for pushers that also push sideways (the arms' tips): the unicycle prediction
    #: below does not model them, and the paper's leg is taken whenever it meets (42).
    sideways: bool = False
    #: ``paper_path(H_now, H_target, selection)``: the object's poses (N, 3) in the plan frame
    #: along the paper's single leg as the law would drive it (the unicycle (7) seen through
    #: ``H_now``: a prediction from the images alone), None when it would not converge.
    paper_path: Callable | None = None
    #: Radius (m) of the pushers' round contact part (for the turn's pushing points).
    pusher_radius: float = 0.0
    #: ``pushers_of(y)``: where the pushers stand pushing the face with inward normal ``y``
    #: (:attr:`~pushviz_drake.core.planning.PushAxis.pushers`); None: anywhere along it.
    pushers_of: Callable | None = None

    def axes(self) -> tuple[PushAxis, ...]:
        return push_axes(self.footprint, self.radius_of, self.pushers_of)


def make_plan(context: PlannerContext, H_now: np.ndarray, H_target: np.ndarray,
              paper=None, *, end_game: bool = False) -> tuple[Plan, bool]:
    """A plan from the image now to the target image, and whether it is the paper's single leg.
    With ``end_game`` (a stall), close to the target the end game's legs are the plan
    (:func:`~pushviz_drake.core.end_game.end_game_legs`). Else, when the law would take the
    object to the target on the paper selection ``paper`` alone (``context.paper_path``) and
    the object stays inside the workspace all the way, that is the plan. Raises NoPlanError."""
    goal = rigid_pose(H_now, H_target)
    workspace = plane_polygon(H_now, context.workspace_px)
    axes = context.axes()
    if end_game:
        legs = end_game_legs(goal, context.footprint, workspace, axes, context.plan_settings)
        if legs is not None:
            return Plan(legs=legs, axes=tuple(axes), goal=goal, direct=False,
                        planning_time=0.0), False
    if paper is not None and context.paper_path is not None:
        single = paper_leg(context, H_now, H_target, paper, goal, workspace, axes)
        if single is not None:
            return single, True
    return plan_with_turns(goal, context.footprint, workspace, axes,
                           context.plan_settings), False


def paper_leg(context, H_now, H_target, paper, goal, workspace, axes) -> Plan | None:
    """The paper's single leg as a one-leg plan, when its predicted path fits (the object
    alone: the pushers stay behind it)."""
    try:
        poses = context.paper_path(H_now, H_target, paper)
    except ValueError:  # the law cannot be predicted (gains that break (29), say)
        return None
    if poses is None:
        return None
    checker = make_checker(context.footprint, workspace, 0.0, np.zeros(3), goal)
    if np.max(checker.violations(poses)) > 1e-9:
        return None
    index = int(np.argmax([abs(float(a.y @ paper.y_O)) for a in axes]))
    leg = Leg.along(index, float(axes[index].y @ paper.y_O) > 0, poses)
    return Plan(legs=(leg,), axes=tuple(axes), goal=goal, direct=True, planning_time=0.0)


def leg_record(state: Manoeuvre, H_target: np.ndarray, time_s: float) -> LegRecord:
    """The record of the current leg of ``state`` as it starts."""
    leg = state.leg
    y = leg.direction(state.plan.axes)
    H_goal = H_target if state.final else goal_homography(state.H_plan, leg.goal)
    origin = np.zeros(2)
    shown = np.array([1.0, 0.0]) if leg.turn else y
    return LegRecord(
        direction=tuple(float(c) for c in y),
        goal_point=tuple(float(c) for c in apply_homography(H_goal, origin)),
        goal_direction=tuple(float(c) for c in map_direction(H_goal, origin, shown)),
        length=leg.length,
        start_time=float(time_s),
        turn=int(leg.turn),
    )


def replan(context: PlannerContext, state: Manoeuvre, H_now, H_target, time_s: float,
           *, paper=None, counted: bool = True, end_game: bool = False) -> Manoeuvre:
    """``state`` with a new plan from the image now (its first leg recorded), or with
    ``infeasible`` set when there is none (``paper``, ``end_game``: as :func:`make_plan`)."""
    t0 = time.perf_counter()
    replans = state.replans + (1 if counted else 0)
    try:
        plan, single = make_plan(context, H_now, H_target, paper, end_game=end_game)
    except NoPlanError as e:
        return dataclasses.replace(
            state, plan=None, H_plan=None, paper_leg=False, replans=replans, infeasible=str(e),
            planning_time=state.planning_time + time.perf_counter() - t0,
        )
    new = dataclasses.replace(
        state, plan=plan, H_plan=np.asarray(H_now, dtype=float).copy(), progress=Progress(),
        paper_leg=single, replans=replans, infeasible="",
        planning_time=state.planning_time + time.perf_counter() - t0,
    )
    return dataclasses.replace(new, legs=state.legs + (leg_record(new, H_target, time_s),))


def goal_for(state: Manoeuvre, H_now: np.ndarray, H_target: np.ndarray,
             settings: FollowSettings, time_s: float) -> tuple[Manoeuvre, np.ndarray, str]:
    """This frame's servo goal (an object homography) and the event ("follow", "leg done",
    "drift") with the state after it. The paper leg always aims at the target."""
    if state.paper_leg:
        return state, H_target, "follow"
    pose = rigid_pose(state.H_plan, H_now)
    last_turn = bool(state.leg.turn) and state.final
    if last_turn:
        # A last turn turns onto the target image itself: its goal pose seen through H_plan
        # can be a tenth of a degree off it (in the plant, a half turn's), and the servo
        # would stop on the one while the turn ends on the other.
        pose = rigid_pose(np.eye(3), pose_matrix(state.leg.goal)
                          @ pose_matrix(rigid_pose(H_target, H_now)))
    step = follow_step(state.plan, state.progress, pose, settings)
    state = dataclasses.replace(state, progress=step.progress)
    if step.event == "leg done" or step.goal is None:
        return state, H_target, step.event
    if last_turn:  # the target image as a fixed goal (a copy: not homing on it with M)
        return state, np.array(H_target, dtype=float), step.event
    if state.leg.turn:
        return state, goal_homography(state.H_plan, step.goal), step.event
    carrot = pursuit_pose(pose, step.goal, state.leg.direction(state.plan.axes))
    return state, goal_homography(state.H_plan, carrot), step.event


def pursuit_pose(pose: np.ndarray, carrot: np.ndarray, y_O: np.ndarray) -> np.ndarray:
    """The carrot's position with the object turned so that its motion direction ``y_O``
    points from G now to the carrot. With that goal phi_bar equals alpha_bar and (25) becomes
    omega = (k_phi - k_alpha) alpha_bar: it turns the object towards the carrot (pure pursuit
    by the paper's own law), instead of the approach manoeuvre (25) makes for a goal whose
    heading differs, which cancels the turn a moving goal needs."""
    bearing = math.atan2(carrot[1] - pose[1], carrot[0] - pose[0])
    if math.hypot(carrot[0] - pose[0], carrot[1] - pose[1]) < 1e-6:
        return np.asarray(carrot, dtype=float).copy()
    return np.array([carrot[0], carrot[1], bearing - math.atan2(y_O[1], y_O[0])])


@dataclass(frozen=True)
class AutoStep:
    """One frame's decision of the ``auto`` planner (:func:`auto_step`).

    ``action``: "wait" (nothing changes), "infeasible" (no plan at the start: halt), "leg"
    (a leg starts: ``selection`` is the servo's now, on another face when ``new_face``),
    "follow" (the same selection, this frame's ``goal``) or "home" (the last leg homes on
    the target: ``selection`` is the one with the face's point M). ``goal``: the servo's
    goal homography, None for the target image itself. ``home``: the M selection kept for
    homing. ``message``: the selector's status line."""

    manoeuvre: Manoeuvre
    action: str
    selection: object | None = None
    home: object | None = None
    goal: np.ndarray | None = None
    new_face: bool = False
    message: str = ""


def auto_step(context: PlannerContext, select, m: Manoeuvre | None, H, H_t, t: float, *,
              stall: bool, current_y, homing_ready: bool, max_replans: int) -> AutoStep:
    """The ``auto`` planner's decision for one frame with valid features (``H``: the object's
    homography now, ``H_t``: the target's). ``select(H, H_goal, only)`` is the selector's
    choice of points (Secs. 4-5) for a motion direction ``only`` (None: the paper's own
    choice). ``m`` None: the first frame (plan, or the paper's leg when one forward leg along
    its face is the plan). ``stall``: the pushers gave up on this leg (replan). ``current_y``:
    the motion direction pushed now (None during a turn in place). ``homing_ready``: the M
    selection is held for homing.

    Legs end where the object passes their end: the plan's next leg follows when it starts
    about there (:func:`on_next_leg`), else the rest is planned again from there (the plan
    may keep the face). A drift off the plan replans too, at most ``max_replans`` times
    in all with the stalls. A stall close to the target is finished by the end game
    (:mod:`~pushviz_drake.core.end_game`); elsewhere the paper's leg from there is offered
    first. A replan that finds nothing on the way falls back to the paper's single leg from
    where the object is."""
    if m is None:
        try:
            paper = select(H, H_t, None)
        except ValueError:  # G on its target: no direction to push in, a turn may do
            if (context.plan_settings.turn_room <= 0.0
                    or abs(float(rigid_pose(H, H_t)[2])) < MIN_TURN):
                raise  # nothing to do: the selector reports it, the robots stay put
            paper = None
        if context.sideways and paper.feasible:
            m = dataclasses.replace(Manoeuvre(), paper_leg=True)
            return AutoStep(m, "leg", selection=paper, new_face=True,
                            message="selected (one leg)")
        m = replan(context, Manoeuvre(), H, H_t, t, paper=paper, counted=False)
        if m.paper_leg:
            return AutoStep(m, "leg", selection=paper, new_face=True,
                            message="selected (one leg)")
        if m.infeasible and paper is not None and paper.feasible:
            # No plan, but the paper's own leg meets its condition (42): that is left to
            # try (the prediction is the unicycle's, which pushers that also push sideways,
            # the arms' tips, outdo).
            m = dataclasses.replace(m, paper_leg=True, infeasible="")
            return AutoStep(m, "leg", selection=paper, new_face=True,
                            message="no plan; one leg, as (42) allows")
        return _leg_step(context, select, m, H, H_t, t, new_face=True, start=True)
    if stall:
        # Close to the target the end game finishes (a turn in place, a straight leg onto
        # it); else the paper's own leg from here, when the law would park the object on
        # it (unless that leg is the one that stalled); else a new plan.
        paper = None if m.paper_leg else _paper_choice(select, H, H_t)
        m = replan(context, m, H, H_t, t, paper=paper, end_game=True)
        if m.paper_leg:
            return AutoStep(m, "leg", selection=paper, new_face=True,
                            message=f"one leg (replan {m.replans})")
        return _leg_step(context, select, m, H, H_t, t, new_face=True)
    if m.paper_leg:
        return AutoStep(m, "wait")
    m, goal, event = goal_for(m, H, H_t, context.follow_settings, t)
    if event == "leg done" or (event == "drift" and m.replans < max_replans):
        if event == "leg done" and on_next_leg(m, H, context):
            # The plan goes on: its next leg starts about where the object is.
            m = dataclasses.replace(m, legs=m.legs + (leg_record(m, H_t, t),))
        else:
            m = replan(context, m, H, H_t, t, counted=event == "drift")
        same = (m.leg is not None and not m.leg.turn and current_y is not None
                and float(m.leg.direction(m.plan.axes) @ current_y) > 0.999)
        return _leg_step(context, select, m, H, H_t, t, new_face=not same)
    if goal is H_t and homing_ready:
        return AutoStep(m, "home")
    return AutoStep(m, "follow", goal=None if goal is H_t else goal)


def _paper_choice(select, H, H_t):
    """The selector's own choice (the paper's leg) from ``H`` to ``H_t``; None when it has none
    (G on its target)."""
    try:
        return select(H, H_t, None)
    except ValueError:
        return None


def on_next_leg(m: Manoeuvre, H: np.ndarray, context: PlannerContext) -> bool:
    """The object (homography ``H``) is within half the drift limits of the start of the
    current leg of ``m`` (the one after a leg just done), so that leg can be driven as
    planned (a turn in place: and its sweep fits where the object is; the pushers' room all
    round, which the plan asked for, is not asked for again: they are beside the object and
    go round it in view, as in the end game). Replanning from a pose
    a little off instead makes a new shortest path, which may begin with a switch back the
    way it came (Reeds-Shepp paths jump between shapes): one leg after another of a few
    centimetres, each a face switch, and no progress."""
    settings = context.follow_settings
    pose = rigid_pose(m.H_plan, H)
    start = m.leg.poses[0]
    near = (math.hypot(*(pose[:2] - start[:2])) < 0.5 * settings.drift_distance
            and abs(float(wrap_angle(pose[2] - start[2]))) < 0.5 * settings.drift_angle)
    if near and m.leg.turn:
        return turn_fits(pose, float(m.leg.goal[2]), context.footprint,
                         plane_polygon(m.H_plan, context.workspace_px),
                         context.plan_settings, room_all_round=False)
    return bool(near)


def _leg_step(context, select, m: Manoeuvre, H, H_t, t, *, new_face: bool,
              start: bool = False) -> AutoStep:
    """The decision that starts the current leg of ``m`` (``start``: on the run's first
    frame)."""
    if m.infeasible and start:  # the robots never move
        return AutoStep(m, "infeasible", message=f"infeasible: {m.infeasible}")
    if m.infeasible:  # on the way: the paper's single leg from here is left to try
        m = dataclasses.replace(m, paper_leg=True, infeasible="")
        return AutoStep(m, "leg", selection=select(H, H_t, None), new_face=True,
                        message=f"no plan from here, one leg (replan {m.replans})")
    m, goal, _ = goal_for(m, H, H_t, context.follow_settings, t)
    message = f"planned: {len(m.plan.legs)} legs" + (f" (replan {m.replans})"
                                                     if m.replans else "")
    if m.leg.turn:
        turn = turn_selection(H, goal, context.footprint, m.leg.turn,
                              pusher_radius=context.pusher_radius)
        return AutoStep(m, "leg", selection=turn, goal=goal, new_face=True, message=message)
    leg_goal = H_t if m.final else goal_homography(m.H_plan, m.leg.goal)
    direction = m.leg.direction(m.plan.axes)
    home = select(H, leg_goal, direction)
    # Along a leg the servo steers G (the plan's point) after the carrot; the face's point M
    # takes over when the last leg homes on the target.
    track = dataclasses.replace(home, reference=np.zeros(2),
                                sliding_radius=context.radius_of(direction))
    homing = goal is H_t
    return AutoStep(m, "leg", selection=home if homing else track,
                    home=None if homing else home, goal=None if homing else goal,
                    new_face=new_face, message=message)


#: The adapters' stall test sees exp(path left / STALL_LENGTH) while a carrot leads: a fall
#: by the fraction ``stall_decrease`` is then STALL_LENGTH * -ln(1 - stall_decrease) of path
#: (2 cm for 0.05) whatever is left.
STALL_LENGTH = 0.4
#: Yaw (rad) added to a turn's stall value: a turn that has settled to a twentieth of it
#: stalls (one made exactly, as in the kinematic mode, settles exponentially and would
#: never), so that a last turn, which is never done, ends where the servo has not stopped
#: on the target: G farther off than its tolerance, which the end game takes out.
TURN_STALL_FLOOR = math.radians(0.2)


def stall_value(m: Manoeuvre, homing: bool) -> float | None:
    """The stall test's value of the path left on the leg; None while homing on the target
    or on the paper's single leg (the servo's Lyapunov value then serves). A turn in place
    gives the arc left itself (``TURN_ARC`` times the yaw left) and ``TURN_STALL_FLOOR``: its
    turn rate is proportional to the yaw left (:data:`~pushviz_drake.core.turning.K_TURN`),
    so the yaw falls by the same fraction in each window until the turn settles, where the
    exponential of a push leg would flatten to a stall in the last degrees."""
    if homing or m.paper_leg or m.plan is None:
        return None
    left = max(m.leg.length - m.progress.arc, 0.0)
    if m.leg.turn:
        return left + TURN_ARC * TURN_STALL_FLOOR
    return math.exp(left / STALL_LENGTH)
