"""A constant-velocity alpha-beta tracker on a vector of image quantities, with time stamps.

A track holds an estimate ``x`` of the quantities at time ``t`` and their rate ``v``. A
measurement z taken at time t_z (its capture time) is fused by

    dt = t_z - t,   x- = x + v dt,   r = z - x-
    x+ = x- + alpha r,   v+ = v + (beta / dt) r,   t+ = t_z

(the steady-state Kalman filter of a constant-velocity model; alpha = beta = 1 takes the
measurement as it is and the rate as the last finite difference). Between measurements the
track is predicted with x + v (t' - t): through dropped frames, and forward over a delay.

Components flagged as angles (rad) take their residual wrapped to (-pi, pi]. A residual
beyond the gate (any component) restarts the track at the measurement with zero rate: a
marker found again far from where the track had it is a new sighting, not a fast motion.

For a target moving at constant velocity the tracker has no steady-state lag; a white
measurement noise of standard deviation s leaves (standard result) a position noise of
s sqrt((2 alpha^2 + beta (2 - 3 alpha)) / (alpha (4 - 2 alpha - beta))).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from pushviz_drake.core.angles import wrap_angle
from pushviz_drake.core.values import SharedValue


@dataclass(frozen=True)
class AlphaBetaGains:
    """Gains of :func:`correct`: 0 < alpha <= 1, 0 < beta <= 1 (dimensionless), the gates
    (restart beyond them) in the quantities' units, for lengths (px) and angles (rad)."""

    alpha: float = 0.5
    beta: float = 0.15
    gate: float = math.inf
    angle_gate: float = math.inf

    def __post_init__(self):
        if not (0.0 < self.alpha <= 1.0 and 0.0 < self.beta <= 1.0):
            raise ValueError(f"alpha-beta gains must be in (0, 1], got {self.alpha}, {self.beta}")


@dataclass(frozen=True)
class Track(SharedValue):
    """Estimate ``x`` of some quantities at time ``t`` (s), their rate ``v`` (per s), and which
    components are angles (rad)."""

    x: np.ndarray
    v: np.ndarray
    t: float
    angles: np.ndarray = field(default=None)

    def __post_init__(self):
        if self.angles is None:
            object.__setattr__(self, "angles", np.zeros(len(self.x), dtype=bool))


def start_track(z, t: float, angles=None) -> Track:
    """A track at measurement ``z`` taken at time ``t``, at rest."""
    z = np.array(z, dtype=float)
    flags = np.zeros(len(z), dtype=bool) if angles is None else np.asarray(angles, dtype=bool)
    return Track(x=z, v=np.zeros_like(z), t=float(t), angles=flags)


def predict(track: Track, t: float) -> np.ndarray:
    """The track's estimate at time ``t`` (constant velocity; angles wrapped)."""
    x = track.x + track.v * (float(t) - track.t)
    return np.where(track.angles, wrap_angle(x), x)


def residual(track: Track, z, t: float) -> np.ndarray:
    """Measurement ``z`` at ``t`` minus the track's prediction there (angles wrapped)."""
    r = np.asarray(z, dtype=float) - predict(track, t)
    return np.where(track.angles, wrap_angle(r), r)


def correct(track: Track, z, t: float, gains: AlphaBetaGains) -> Track:
    """The track after fusing measurement ``z`` captured at time ``t``. A measurement no later
    than the track's time is already in it (or out of order): the track is returned as is.
    A residual beyond the gates restarts the track at ``z``."""
    dt = float(t) - track.t
    if not dt > 0.0:
        return track
    r = residual(track, z, t)
    lengths = np.abs(r[~track.angles])
    angles = np.abs(r[track.angles])
    if (lengths.size and lengths.max() > gains.gate) or (
        angles.size and angles.max() > gains.angle_gate
    ):
        return start_track(z, t, track.angles)
    x = predict(track, t) + gains.alpha * r
    v = track.v + (gains.beta / dt) * r
    return Track(x=np.where(track.angles, wrap_angle(x), x), v=v, t=float(t), angles=track.angles)


def noise_ratio(gains: AlphaBetaGains) -> float:
    """Steady-state estimate noise over measurement noise (standard deviations) for white
    measurement noise at a fixed sampling interval (the module's formula)."""
    a, b = gains.alpha, gains.beta
    return math.sqrt((2 * a * a + b * (2 - 3 * a)) / (a * (4 - 2 * a - b)))
