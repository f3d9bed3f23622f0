"""Shortest forward-only paths with a minimum turning radius (Dubins, 1957).

The object pushed by robots that only push forwards moves like a car that cannot reverse and
turns no tighter than a radius R (see ``core.selection``: R = depth / mu). The shortest such path
between two poses is one of six words of circular arcs (L, R) and straight segments (S): LSL,
RSR, LSR, RSL, RLR, LRL (Dubins 1957; the closed forms below are Shkel and Lumelsky 2001's).
Its length is the bound the evaluation compares the object's path with.

Poses are (x, y, heading) in metres and radians, heading the direction of motion.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

WORDS = ("LSL", "RSR", "LSR", "RSL", "RLR", "LRL")
_TWO_PI = 2.0 * math.pi


#: Below this a segment (normalised length) counts as absent.
_EPS = 1e-10


def _mod(angle: float) -> float:
    """Angle in [0, 2 pi), with rounding just below 2 pi taken as 0 (no turn)."""
    r = angle % _TWO_PI
    return 0.0 if r > _TWO_PI - _EPS else r


@dataclass(frozen=True)
class DubinsPath:
    """The shortest path: its word, the three segment lengths (arc angles in rad for L/R,
    length / radius for S, all normalised by the radius) and the length in metres."""

    word: str
    segments: tuple[float, float, float]
    radius: float

    @property
    def length(self) -> float:
        return self.radius * sum(self.segments)


def _word_segments(word: str, a: float, b: float, d: float):
    """Normalised (t, p, q) of one word, or None when the word does not exist (Shkel and
    Lumelsky's a = start heading, b = goal heading, both relative to the line start -> goal,
    d = distance / radius)."""
    sa, sb, ca, cb = math.sin(a), math.sin(b), math.cos(a), math.cos(b)
    cab = math.cos(a - b)
    if word == "LSL":
        p2 = 2.0 + d * d - 2.0 * cab + 2.0 * d * (sa - sb)
        if p2 < -_EPS:
            return None
        if p2 < _EPS:  # the two circles coincide: one left arc (the direction is undefined)
            return _mod(b - a), 0.0, 0.0
        theta = math.atan2(cb - ca, d + sa - sb)
        return _mod(-a + theta), math.sqrt(p2), _mod(b - theta)
    if word == "RSR":
        p2 = 2.0 + d * d - 2.0 * cab + 2.0 * d * (sb - sa)
        if p2 < -_EPS:
            return None
        if p2 < _EPS:  # one right arc
            return _mod(a - b), 0.0, 0.0
        theta = math.atan2(ca - cb, d - sa + sb)
        return _mod(a - theta), math.sqrt(p2), _mod(-b + theta)
    if word == "LSR":
        p2 = -2.0 + d * d + 2.0 * cab + 2.0 * d * (sa + sb)
        if p2 < -_EPS:
            return None
        p = math.sqrt(max(p2, 0.0))
        theta = math.atan2(-ca - cb, d + sa + sb) - math.atan2(-2.0, p)
        return _mod(-a + theta), p, _mod(-_mod(b) + theta)
    if word == "RSL":
        p2 = d * d - 2.0 + 2.0 * cab - 2.0 * d * (sa + sb)
        if p2 < -_EPS:
            return None
        p = math.sqrt(max(p2, 0.0))
        theta = math.atan2(ca + cb, d - sa - sb) - math.atan2(2.0, p)
        return _mod(a - theta), p, _mod(b - theta)
    if word == "RLR":
        c = (6.0 - d * d + 2.0 * cab + 2.0 * d * (sa - sb)) / 8.0
        if abs(c) > 1.0:
            return None
        p = _mod(_TWO_PI - math.acos(c))
        t = _mod(a - math.atan2(ca - cb, d - sa + sb) + p / 2.0)
        return t, p, _mod(a - b - t + p)
    if word == "LRL":
        c = (6.0 - d * d + 2.0 * cab + 2.0 * d * (sb - sa)) / 8.0
        if abs(c) > 1.0:
            return None
        p = _mod(_TWO_PI - math.acos(c))
        t = _mod(-a - math.atan2(ca - cb, d + sa - sb) + p / 2.0)
        return t, p, _mod(_mod(b) - a - t + p)
    raise ValueError(f"unknown Dubins word {word!r}")


def shortest_path(start, goal, radius: float) -> DubinsPath:
    """The shortest forward-only path from pose ``start`` to pose ``goal`` with turning radius
    at least ``radius`` (> 0)."""
    if not radius > 0.0:
        raise ValueError(f"radius must be positive, got {radius}")
    x0, y0, h0 = (float(q) for q in start)
    x1, y1, h1 = (float(q) for q in goal)
    dx, dy = x1 - x0, y1 - y0
    d = math.hypot(dx, dy) / radius
    line = math.atan2(dy, dx) if d > 0.0 else 0.0
    a, b = _mod(h0 - line), _mod(h1 - line)
    best = None
    for word in WORDS:
        segments = _word_segments(word, a, b, d)
        if segments is not None and (best is None or sum(segments) < sum(best[1])):
            best = (word, segments)
    return DubinsPath(word=best[0], segments=tuple(float(s) for s in best[1]), radius=radius)


def dubins_length(start, goal, radius: float) -> float:
    """Length (m) of :func:`shortest_path`."""
    return shortest_path(start, goal, radius).length


def sample_path(start, path: DubinsPath, step: float = 0.01) -> np.ndarray:
    """Poses (N, 3) along ``path`` from ``start``, about ``step`` metres apart; the last row is
    where the path ends (for plots and for checking a path reaches its goal)."""
    x, y, h = (float(q) for q in start)
    rows = [(x, y, h)]
    r = path.radius
    for kind, seg in zip(path.word, path.segments, strict=True):
        n = max(1, int(math.ceil(seg * r / step)))
        for _ in range(n):
            ds = seg / n
            if kind == "S":
                x += ds * r * math.cos(h)
                y += ds * r * math.sin(h)
            else:
                turn = ds if kind == "L" else -ds
                # Exact arc of angle |turn| on radius r.
                x += r * (math.sin(h + turn) - math.sin(h)) * (1 if kind == "L" else -1)
                y -= r * (math.cos(h + turn) - math.cos(h)) * (1 if kind == "L" else -1)
                h += turn
            rows.append((x, y, h))
    return np.array(rows)
