"""Filtering image features over time, and predicting them over the measured delay.

Pure functions behind :class:`pushviz_drake.systems.feature_filter.FeatureFilter`. Three
constant-velocity alpha-beta tracks (:mod:`pushviz_drake.core.alpha_beta`) follow what the
controller uses of a frame:

- the object: the images (px) of four reference points of its top face, the corners of its
  footprint's bounding box (the object's own geometry); the homography through them (an
  exact four-point fit) gives the estimate's ``object_homography``, ``centre`` and
  ``contour``;
- each pusher: its image position (px) and heading angle (rad).

Each frame carries its ``capture_time``. The filter keeps a clock of its own (the
controller's frame clock) and measures the delay of a frame as clock minus capture time when
the frame arrives; nothing about the delay is configured. The estimate is for the time

- the clock, with ``compensate`` (a Smith-predictor-style compensation: each pusher
  carried forward from its last capture time by the robots' own past commands, integrated
  as a unicycle in the plane chart of the object's homography at that capture time; the
  object, and a pusher without commands, by its tracked image velocity), or
- the clock minus the latest measured delay, without (what the latest frame showed, and
  while frames are missing, predicted on at the frame clock).

A track not refreshed by a frame for more than ``timeout`` seconds of the clock (dropped
frames, a marker out of view) goes invalid, as an unseen feature is without the filter.
The uncalibrated rule holds: the filter sees image quantities, their time stamps and the
object's own footprint, nothing of the camera.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from pushviz_drake.core.alpha_beta import AlphaBetaGains, Track, correct, predict, start_track
from pushviz_drake.core.homography import (
    apply_homography,
    invert_homography,
    map_direction,
    unmap_direction,
)
from pushviz_drake.core.values import SharedValue
from pushviz_drake.perception.features import ImageFeatures, PusherFeatures
from pushviz_drake.perception.homography_fit import keeps_orientation

#: A pusher track's components: image x, y (px) and heading angle (rad).
PUSHER_ANGLES = np.array([False, False, True])


@dataclass(frozen=True)
class FeatureFilterParams:
    """``gains`` of the tracks; ``timeout`` (s): longest time a track is predicted on without
    a frame; ``compensate``: estimate at the clock instead of at the latest capture time;
    ``period`` (s): the frame clock's period. A track that has been invalid for a whole
    period (not refreshed for more than ``timeout + period``) starts again at its next
    measurement, at rest."""

    gains: AlphaBetaGains = AlphaBetaGains()
    timeout: float = 0.5
    compensate: bool = False
    period: float = 0.1


@dataclass(frozen=True)
class TrackedFeature(SharedValue):
    """One track and the clock time (s) of the frame that last refreshed it."""

    track: Track
    arrived: float


@dataclass(frozen=True)
class FilterState(SharedValue):
    """What the filter carries from frame to frame.

    ``clock`` (s): the controller's frame clock; ``delay`` (s): clock minus capture time of
    the latest frame when it arrived; ``latest``: that frame (its diagnostics are passed on);
    ``pushers``: one entry per pusher (None: no track); ``commands``: see
    :func:`record_commands`."""

    clock: float = 0.0
    delay: float = 0.0
    latest: ImageFeatures = ImageFeatures()
    object: TrackedFeature | None = None
    pushers: tuple = (None, None)
    #: The robots' past commands: (start time (s), ((v_0, omega_0), (v_1, omega_1), ...))
    #: in m/s and rad/s, each applied until the next one starts, oldest first.
    commands: tuple = ()


#: How far back (s) the command history reaches: longer than any delay worth compensating.
COMMAND_HISTORY = 2.0


def record_commands(state: FilterState, start: float, commands) -> FilterState:
    """``state`` with the robots' ``commands`` ((v_i, omega_i) per robot, m/s and rad/s)
    applied from ``start`` (s) on; entries that ended more than ``COMMAND_HISTORY`` before
    ``start`` are dropped."""
    history = state.commands + ((float(start), tuple(tuple(map(float, c)) for c in commands)),)
    while len(history) > 1 and history[1][0] < start - COMMAND_HISTORY:
        history = history[1:]
    return replace(state, commands=history)


def integrate_unicycle(position, angle: float, segments, t0: float, t1: float):
    """Position (m) and heading angle (rad) of a unicycle at ``t1``, from ``position`` and
    ``angle`` at ``t0``, driven by ``segments``: (start time, v (m/s), omega (rad/s)), each
    until the next one starts (the last until ``t1``); exact arcs. Before the first
    segment it stands still."""
    p = np.array(position, dtype=float)
    for i, (start, v, omega) in enumerate(segments):
        end = segments[i + 1][0] if i + 1 < len(segments) else math.inf
        a, b = max(start, t0), min(end, t1)
        if b <= a:
            continue
        dt = b - a
        if abs(omega) < 1e-9:
            p += v * dt * np.array([math.cos(angle), math.sin(angle)])
        else:
            turned = angle + omega * dt
            p += (v / omega) * np.array([math.sin(turned) - math.sin(angle),
                                         math.cos(angle) - math.cos(turned)])
            angle = turned
    return p, angle


def reference_points(footprint: np.ndarray) -> np.ndarray:
    """(4, 2) object-frame points (m) the object track follows: the corners of the
    footprint's bounding box, counter-clockwise."""
    footprint = np.asarray(footprint, dtype=float)
    (x0, y0), (x1, y1) = footprint.min(axis=0), footprint.max(axis=0)
    return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])


def homography_from_four(body: np.ndarray, image: np.ndarray) -> np.ndarray | None:
    """The homography (H[2, 2] = 1) taking four body points to four image points exactly;
    None when the points are degenerate."""
    A = np.zeros((8, 8))
    b = np.zeros(8)
    for k, ((x, y), (u, v)) in enumerate(zip(body, image, strict=True)):
        A[2 * k] = [x, y, 1.0, 0.0, 0.0, 0.0, -u * x, -u * y]
        A[2 * k + 1] = [0.0, 0.0, 0.0, x, y, 1.0, -v * x, -v * y]
        b[2 * k], b[2 * k + 1] = u, v
    if not np.all(np.isfinite(A)) or np.linalg.cond(A) > 1e12:
        return None
    return np.append(np.linalg.solve(A, b), 1.0).reshape(3, 3)


def _refresh(tracked: TrackedFeature | None, z: np.ndarray, t: float, clock: float,
             params: FeatureFilterParams, angles=None) -> TrackedFeature:
    """``tracked`` after a measurement ``z`` captured at ``t`` arrived at ``clock``; a new
    track when there was none or it had gone stale."""
    if tracked is None or clock - tracked.arrived > params.timeout + params.period + 1e-9:
        return TrackedFeature(start_track(z, t, angles), clock)
    return TrackedFeature(correct(tracked.track, z, t, params.gains), clock)


def fuse(state: FilterState, features: ImageFeatures, params: FeatureFilterParams,
         reference: np.ndarray) -> FilterState:
    """``state`` after ``features`` arrived at ``state.clock``. Features without a capture
    time (a dropped frame) or not newer than the latest fused frame change nothing, so fusing
    the same frame twice is fusing it once."""
    t = float(features.capture_time)
    if not math.isfinite(t) or (
        math.isfinite(state.latest.capture_time) and t <= state.latest.capture_time
    ):
        return state
    clock = state.clock
    tracked_object = state.object
    if features.valid:
        z = apply_homography(features.object_homography, reference).reshape(-1)
        tracked_object = _refresh(tracked_object, z, t, clock, params)
    pushers = list(state.pushers) + [None] * (len(features.pushers) - len(state.pushers))
    for i, pusher in enumerate(features.pushers):
        if pusher.valid:
            z = np.array([*pusher.position, math.atan2(pusher.heading[1], pusher.heading[0])])
            pushers[i] = _refresh(pushers[i], z, t, clock, params, PUSHER_ANGLES)
    return FilterState(clock=clock, delay=clock - t, latest=features, object=tracked_object,
                       pushers=tuple(pushers), commands=state.commands)


def estimate_time(state: FilterState, params: FeatureFilterParams) -> float:
    """The time (s) the estimate is for (see the module docstring)."""
    return state.clock if params.compensate else state.clock - state.delay


def _fresh(tracked: TrackedFeature | None, state: FilterState,
           params: FeatureFilterParams) -> bool:
    return tracked is not None and state.clock - tracked.arrived <= params.timeout


def estimate(state: FilterState, params: FeatureFilterParams, reference: np.ndarray,
             footprint: np.ndarray) -> ImageFeatures:
    """The features the filter hands on: each fresh track predicted to
    :func:`estimate_time` (stamped as its ``capture_time``), stale ones invalid; the latest
    frame's diagnostics (markers used, reprojection error, corners)."""
    t = estimate_time(state, params)
    pushers = []
    for i, tracked in enumerate(state.pushers):
        if not _fresh(tracked, state, params):
            pushers.append(PusherFeatures())
            continue
        commanded = _commanded_pusher(state, i, tracked.track, t, reference) \
            if params.compensate and state.commands else None
        if commanded is not None:
            pushers.append(commanded)
            continue
        x, y, angle = predict(tracked.track, t)
        pushers.append(PusherFeatures(valid=True, position=np.array([x, y]),
                                      heading=np.array([math.cos(angle), math.sin(angle)])))
    latest = state.latest
    out = ImageFeatures(pushers=tuple(pushers) or ImageFeatures().pushers,
                        num_object_markers=latest.num_object_markers,
                        reprojection_error=latest.reprojection_error,
                        marker_corners=latest.marker_corners, capture_time=t)
    if not _fresh(state.object, state, params):
        return out
    points = predict(state.object.track, t).reshape(4, 2)
    H = homography_from_four(reference, points)
    footprint = np.asarray(footprint, dtype=float)
    if H is None or not keeps_orientation(H[None], footprint[None])[0]:
        return out
    return replace(out, valid=True, object_homography=H, centre=apply_homography(H, np.zeros(2)),
                   contour=apply_homography(H, footprint))


def _commanded_pusher(state: FilterState, robot: int, track, t: float,
                      reference: np.ndarray) -> PusherFeatures | None:
    """Pusher ``robot`` at ``t``: its track at its capture time carried forward by the
    robot's commands over the delay, integrated in the plane chart of the object's
    homography at that capture time (None without an object track to give the chart)."""
    if state.object is None:
        return None
    H = homography_from_four(reference, predict(state.object.track, track.t).reshape(4, 2))
    if H is None:
        return None
    x, y, angle = track.x
    heading = np.array([math.cos(angle), math.sin(angle)])
    p = apply_homography(invert_homography(H), np.array([x, y]))
    d = unmap_direction(H, p, heading)
    segments = [(start, *commands[robot]) for start, commands in state.commands
                if robot < len(commands)]
    p, plane_angle = integrate_unicycle(p, math.atan2(d[1], d[0]), segments, track.t, t)
    direction = map_direction(H, p, np.array([math.cos(plane_angle), math.sin(plane_angle)]))
    return PusherFeatures(valid=True, position=apply_homography(H, p), heading=direction)
