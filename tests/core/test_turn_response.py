"""The fit of the object's turn to the commanded turn, and the radius factor it gives."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pushviz_drake.core.turn_response import (
    MAX_RADIUS_SCALE,
    MIN_COMMANDED_TURN,
    SLOW_RESPONSE,
    TurnResponse,
    pack,
    radius_scale,
    response_step,
    unpack,
)
from pushviz_drake.core.unicycle import pose_matrix

#: A perspective plane-to-image homography (no camera model is needed: the fit works in the
#: object's own frame through H_prev^-1 H).
K = np.array([[700.0, 12.0, 640.0], [-30.0, 650.0, -480.0], [1e-4, 3e-4, 1.0]])
DT = 0.1


def _fit(omegas, response_ratio, *, pushing=None, speed=0.02):
    """Frames of an object driven forwards at ``speed`` m/s that turns by ``response_ratio``
    of the commanded rate ``omegas[k]`` over each period after frame k."""
    pose = np.array([0.1, -0.2, 0.3])
    pushing = [True] * len(omegas) if pushing is None else pushing
    response = TurnResponse()
    for omega, push in zip(omegas, pushing, strict=True):
        response = response_step(response, K @ pose_matrix(pose), omega, pushing=push,
                                 period=DT)
        turn = response_ratio * omega * DT if push else 0.4 * DT
        pose = pose + np.array([speed * DT * math.cos(pose[2]), speed * DT * math.sin(pose[2]),
                                turn])
    return response_step(response, K @ pose_matrix(pose), 0.0, pushing=False, period=DT)


def test_an_object_that_turns_as_commanded_fits_a_ratio_of_one():
    omegas = 0.05 * np.sin(np.linspace(0.0, 6.0, 200)) + 0.03
    assert _fit(omegas, 1.0).ratio() == pytest.approx(1.0, abs=1e-9)


def test_an_object_that_turns_a_fifth_of_the_command_fits_a_fifth():
    omegas = np.full(100, 0.04)
    response = _fit(omegas, 0.2)
    assert response.ratio() == pytest.approx(0.2, abs=1e-9)
    assert response.commanded == pytest.approx(100 * 0.04 * DT)


def test_no_ratio_before_enough_turn_was_commanded():
    below = int(MIN_COMMANDED_TURN / (0.04 * DT)) - 1
    assert _fit(np.full(below, 0.04), 0.2).ratio() is None
    assert _fit(np.full(below + 2, 0.04), 0.2).ratio() is not None


def test_frames_without_pushing_along_a_face_do_not_count():
    # The object turns at 0.4 rad/s between unpushed frames (a turn in place, say): only the
    # push frames' turn, a third of the command, enters the fit.
    omegas = np.full(120, 0.05)
    pushing = [k % 3 != 0 for k in range(120)]
    response = _fit(omegas, 1.0 / 3.0, pushing=pushing)
    assert response.ratio() == pytest.approx(1.0 / 3.0, abs=1e-9)


def test_an_unseen_frame_breaks_the_pair_but_keeps_the_sums():
    response = _fit(np.full(60, 0.05), 0.5)
    unseen = response_step(response, None, 0.05, pushing=True, period=DT)
    assert unseen.previous is None
    assert (unseen.commanded, unseen.product, unseen.square) == (
        response.commanded, response.product, response.square)


def test_pack_and_unpack_are_inverse():
    for response in (TurnResponse(), _fit(np.full(30, 0.05), 0.5),
                     response_step(_fit(np.full(30, 0.05), 0.5), K, 0.02, pushing=True,
                                   period=DT)):
        assert unpack(pack(response)) == response


def test_the_radius_factor_follows_a_slow_response_and_never_shrinks():
    assert radius_scale(None) == 1.0
    assert radius_scale(0.98) == 1.0
    assert radius_scale(SLOW_RESPONSE) == 1.0
    assert radius_scale(0.4) == pytest.approx(2.5)
    assert radius_scale(0.1) == MAX_RADIUS_SCALE
    assert radius_scale(-0.3) == MAX_RADIUS_SCALE  # turned the other way: as slow as can be
    assert radius_scale(0.9, current=2.0) == 2.0
    assert radius_scale(0.45, current=2.5) == 2.5
    assert radius_scale(math.nan, current=1.5) == 1.5
