"""Dubins shortest paths: every word the closed forms return reaches the goal, and known
configurations have their known lengths."""

import math

import numpy as np
import pytest

from pushviz_drake.core.dubins import (
    WORDS,
    DubinsPath,
    _word_segments,
    dubins_length,
    sample_path,
    shortest_path,
)

#: Where a sampled path ends vs the goal (m, rad): the arcs are integrated exactly.
END_TOLERANCE = 1e-9


def _end_error(start, goal, path):
    end = sample_path(start, path, step=0.05)[-1]
    heading = (end[2] - goal[2] + math.pi) % (2 * math.pi) - math.pi
    return math.hypot(end[0] - goal[0], end[1] - goal[1]), abs(heading)


@pytest.mark.parametrize("seed", range(5))
def test_every_existing_word_reaches_the_goal(seed):
    rng = np.random.default_rng(seed)
    for _ in range(40):
        start = (*rng.uniform(-2, 2, 2), rng.uniform(-math.pi, math.pi))
        goal = (*rng.uniform(-2, 2, 2), rng.uniform(-math.pi, math.pi))
        radius = rng.uniform(0.2, 1.5)
        dx, dy = goal[0] - start[0], goal[1] - start[1]
        line = math.atan2(dy, dx)
        a, b = (start[2] - line) % (2 * math.pi), (goal[2] - line) % (2 * math.pi)
        found = 0
        for word in WORDS:
            seg = _word_segments(word, a, b, math.hypot(dx, dy) / radius)
            if seg is None:
                continue
            found += 1
            err = _end_error(start, goal, DubinsPath(word, seg, radius))
            assert err[0] < END_TOLERANCE * 1e3 and err[1] < END_TOLERANCE * 1e3, (word, err)
        assert found >= 2  # LSL and RSR always exist


@pytest.mark.parametrize(
    "start, goal, radius, length",
    [
        ((0, 0, 0), (3, 0, 0), 1.0, 3.0),  # straight ahead
        ((0, 0, 0), (0, 2, math.pi), 1.0, math.pi),  # half circle to the left
        ((0, 0, 0), (0, -1, -math.pi), 0.5, 0.5 * math.pi),  # half circle to the right
        ((0, 0, 0), (1, 1, math.pi / 2), 1.0, math.pi / 2),  # quarter circle
        # 45 deg left, the diagonal, 45 deg left
        ((0, 0, 0), (2, 2, math.pi / 2), 1.0, math.pi / 2 + math.sqrt(2)),
        ((1, 1, 0.3), (1, 1, 0.3), 0.7, 0.0),  # already there
    ],
)
def test_known_lengths(start, goal, radius, length):
    assert dubins_length(start, goal, radius) == pytest.approx(length, abs=1e-9)


def test_goal_behind_needs_a_turn_around():
    # 1 m straight behind, same heading: no shorter than turning around twice, far longer
    # than the 1 m distance.
    path = shortest_path((0, 0, 0), (-1, 0, 0), 0.5)
    assert path.length > 1.0 + math.pi * 0.5
    assert max(_end_error((0, 0, 0), (-1, 0, 0), path)) < 1e-6


def test_length_scales_with_the_problem():
    start, goal = (0.1, -0.2, 0.4), (1.3, 0.8, -2.0)
    base = dubins_length(start, goal, 0.5)
    scaled = dubins_length(tuple(2 * q for q in start[:2]) + (start[2],),
                           tuple(2 * q for q in goal[:2]) + (goal[2],), 1.0)
    assert scaled == pytest.approx(2 * base, rel=1e-9)


def test_shortest_is_never_shorter_than_the_straight_line():
    rng = np.random.default_rng(7)
    for _ in range(200):
        start = (*rng.uniform(-1, 1, 2), rng.uniform(-math.pi, math.pi))
        goal = (*rng.uniform(-1, 1, 2), rng.uniform(-math.pi, math.pi))
        assert dubins_length(start, goal, 0.3) >= math.dist(start[:2], goal[:2]) - 1e-12


def test_bad_radius_is_refused():
    with pytest.raises(ValueError, match="radius"):
        shortest_path((0, 0, 0), (1, 0, 0), 0.0)


#: Lengths computed by the reference C implementation of Shkel and Lumelsky's formulas
#: (A. Walker's ``dubins`` library, 1.0.1), to 12 decimals.
REFERENCE = [
    ((-1.486, -0.003, 0.638), (-1.885, -1.408, 2.691), 0.292, 2.246351902386),
    ((-1.481, 1.793, 0.766), (-0.524, 0.046, 1.023), 0.558, 4.513838340966),
    ((-1.448, 1.152, 1.07), (0.05, 1.267, 0.308), 1.475, 10.625230674546),
    ((-1.182, 0.215, -0.103), (-0.587, 0.366, -1.663), 1.243, 8.133100696493),
    ((1.469, -1.485, -0.207), (-0.891, -1.668, 2.488), 0.759, 4.818049313676),
    ((-1.409, 0.693, -1.871), (1.606, -1.131, -2.934), 0.461, 4.714284452382),
    ((-0.617, -0.124, 2.552), (0.789, -0.643, -3.036), 0.408, 3.502798912910),
    ((1.986, -0.161, 1.2), (-1.781, -1.864, 2.173), 0.964, 7.346961327934),
]


@pytest.mark.parametrize("start, goal, radius, length", REFERENCE)
def test_lengths_match_the_reference_implementation(start, goal, radius, length):
    assert dubins_length(start, goal, radius) == pytest.approx(length, abs=1e-9)
    path = shortest_path(start, goal, radius)
    assert max(_end_error(start, goal, path)) < 1e-6
