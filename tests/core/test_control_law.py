"""Control law (24)-(25), forward-motion limits (43)-(44) and pusher-speed saturation."""

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from pushviz_drake.core.control_law import (
    Gains,
    ObjectCommand,
    control_law,
    forward_motion_limits,
    saturate_speeds,
    servo_command,
    servo_values,
)
from pushviz_drake.core.image_state import ImageState

SPEED_TOL = 1e-12
REL_TOL = 1e-9

KHEPERA = Gains(k_rho=0.2, k_alpha=1.0, k_phi=0.4)


def state(rho, alpha, phi):
    return ImageState(rho_bar=rho, alpha_bar=alpha, phi_bar=phi, psi_bar=phi - alpha)


@pytest.mark.parametrize("bad", [0.0, -1.0, math.nan, math.inf, "1", None, True])
def test_gains_validation(bad):
    with pytest.raises(ValueError):
        Gains(k_rho=bad, k_alpha=1.0, k_phi=0.4)
    with pytest.raises(ValueError):
        Gains(k_rho=0.2, k_alpha=1.0, k_phi=bad)


def test_gains_as_kwargs():
    assert KHEPERA.as_kwargs() == {"k_rho": 0.2, "k_alpha": 1.0, "k_phi": 0.4}


def test_control_law_by_hand():
    v, omega = control_law(state(100.0, math.radians(60.0), 0.5), KHEPERA)
    assert abs(v - 0.2 * 100.0 * 0.5) < 1e-9  # (24): cos 60 deg = 1/2
    assert abs(omega - (0.4 * 0.5 - 1.0 * math.radians(60.0))) < SPEED_TOL  # (25)


def test_goal_behind_gives_negative_raw_v_and_zero_command():
    s = state(50.0, math.pi, 0.0)
    v, omega = control_law(s, KHEPERA)
    assert v < 0.0
    cmd = servo_command(s, KHEPERA, r_left=10, r_right=10, r_left_x=-5, r_right_x=5, max_speed=1e3)
    assert (cmd.v, cmd.omega) == (0.0, 0.0)
    assert cmd.limited and cmd.scale == 1.0


def test_forward_limits_clip_by_side():
    # omega > 0 uses r_left, omega < 0 uses r_right (44); v is kept.
    assert forward_motion_limits(2.0, 1.0, r_left=4.0, r_right=1.0) == (2.0, 0.5)
    assert forward_motion_limits(2.0, -1.0, r_left=1.0, r_right=4.0) == (2.0, -0.5)
    assert forward_motion_limits(2.0, 0.3, r_left=4.0, r_right=1.0) == (2.0, 0.3)
    assert forward_motion_limits(2.0, 0.0, r_left=4.0, r_right=4.0) == (2.0, 0.0)


def test_forward_limits_backward_and_zero_v():
    assert forward_motion_limits(-1.0, 0.7, r_left=1.0, r_right=1.0) == (0.0, 0.0)
    assert forward_motion_limits(0.0, -0.7, r_left=1.0, r_right=1.0) == (0.0, 0.0)


def test_forward_limits_zero_lever_arm_means_no_limit():
    assert forward_motion_limits(1.0, 5.0, r_left=0.0, r_right=0.0) == (1.0, 5.0)
    with pytest.raises(ValueError):
        forward_motion_limits(1.0, 5.0, r_left=-1.0, r_right=1.0)


def test_saturation_by_hand():
    # v_L = 10 - 2 * 1 = 8, v_R = 10 + 2 * 1 = 12 > 6 -> scale 1/2.
    v, omega, scale = saturate_speeds(10.0, 1.0, r_left_x=-2.0, r_right_x=2.0, max_speed=6.0)
    assert abs(scale - 0.5) < SPEED_TOL
    assert abs(v - 5.0) < SPEED_TOL and abs(omega - 0.5) < SPEED_TOL
    assert saturate_speeds(1.0, 0.1, r_left_x=-2.0, r_right_x=2.0, max_speed=6.0) == (1.0, 0.1, 1.0)
    with pytest.raises(ValueError):
        saturate_speeds(1.0, 0.1, r_left_x=-2.0, r_right_x=2.0, max_speed=0.0)


speeds = st.floats(-1e3, 1e3, allow_nan=False)
arms = st.floats(-300.0, 300.0, allow_nan=False)


@given(speeds, speeds, arms, arms, st.floats(1e-3, 1e3))
def test_saturation_properties(v, omega, rlx, rrx, max_speed):
    v2, w2, scale = saturate_speeds(v, omega, r_left_x=rlx, r_right_x=rrx, max_speed=max_speed)
    assert 0.0 < scale <= 1.0
    fastest = max(abs(v2 + rlx * w2), abs(v2 + rrx * w2))
    assert fastest <= max_speed * (1 + REL_TOL)
    if scale < 1.0:
        assert abs(fastest - max_speed) <= max_speed * REL_TOL
    # Same factor on both: the path curvature omega / v is unchanged.
    assert abs(v2 * omega - w2 * v) <= REL_TOL * (abs(v * omega) + 1e-300)


@given(
    st.floats(0.0, 2000.0),
    st.floats(-math.pi, math.pi),
    st.floats(-math.pi, math.pi),
    st.floats(1.0, 400.0),
    st.floats(1.0, 400.0),
)
def test_servo_command_never_asks_backward_motion(rho, alpha, phi, r_left, r_right):
    cmd = servo_command(
        state(rho, alpha, phi),
        KHEPERA,
        r_left=r_left,
        r_right=r_right,
        r_left_x=-0.8 * r_left,
        r_right_x=0.8 * r_right,
        max_speed=100.0,
    )
    assert isinstance(cmd, ObjectCommand)
    assert cmd.v >= 0.0
    r = r_left if cmd.omega > 0 else r_right
    assert abs(cmd.omega) <= cmd.v / r * (1 + REL_TOL)  # (43)
    # Both pushers move forward: v + r_x omega >= 0 because |r_x| <= |r|.
    assert cmd.v - 0.8 * r_left * cmd.omega >= -SPEED_TOL * (1 + cmd.v)
    assert cmd.v + 0.8 * r_right * cmd.omega >= -SPEED_TOL * (1 + cmd.v)
    assert 0.0 < cmd.scale <= 1.0


def test_servo_command_composition_by_hand():
    # rho = 100, alpha = 0, phi = 1 -> v = 20, omega = 0.4, limit 20 / 100 = 0.2.
    cmd = servo_command(
        state(100.0, 0.0, 1.0),
        KHEPERA,
        r_left=100.0,
        r_right=50.0,
        r_left_x=-60.0,
        r_right_x=60.0,
        max_speed=10.0,
    )
    assert (cmd.v_raw, cmd.omega_raw) == (20.0, 0.4)
    assert cmd.limited
    # After (43): (20, 0.2); pushers 20 -/+ 12 -> fastest 32 -> scale 10/32.
    assert abs(cmd.scale - 10.0 / 32.0) < SPEED_TOL
    assert abs(cmd.v - 20.0 * 10.0 / 32.0) < SPEED_TOL
    assert abs(cmd.omega - 0.2 * 10.0 / 32.0) < SPEED_TOL


def test_servo_command_unlimited_flag():
    cmd = servo_command(
        state(100.0, 0.0, 0.1),
        KHEPERA,
        r_left=10.0,
        r_right=10.0,
        r_left_x=-5.0,
        r_right_x=5.0,
        max_speed=1e3,
    )
    assert not cmd.limited and cmd.scale == 1.0
    assert (cmd.v, cmd.omega) == (cmd.v_raw, cmd.omega_raw)


# -- the terminal phase (an addition to the paper, core.control_law.control_law) ---------------


def _terminal_state(rho, alpha, phi):
    return ImageState(rho_bar=rho, alpha_bar=alpha, phi_bar=phi, psi_bar=phi - alpha)


def test_outside_the_terminal_radius_the_law_is_the_papers():
    gains = Gains(k_rho=0.2, k_alpha=1.0, k_phi=0.4)
    state = _terminal_state(40.0, 0.1, -0.05)
    assert control_law(state, gains, terminal_radius=30.0) == control_law(state, gains)


def test_inside_the_terminal_radius_the_heading_is_steered_to_zero():
    gains = Gains(k_rho=0.2, k_alpha=1.0, k_phi=0.4)
    alpha, phi = 0.3, 0.05
    v, omega = control_law(_terminal_state(15.0, alpha, phi), gains, terminal_radius=30.0)
    # phi_bar grows with omega, so -k_phi phi turns the object back towards phi = 0; alpha,
    # ill-defined this close to the goal, is ignored; v is (24).
    assert omega == pytest.approx(-0.4 * phi)
    assert v == pytest.approx(0.2 * 15.0 * math.cos(alpha))


@given(
    rho=st.floats(0.0, 2000.0),
    alpha=st.floats(-math.pi, math.pi),
    phi=st.floats(-math.pi, math.pi),
    terminal=st.sampled_from([0.0, 5.0]),
    r_left=st.sampled_from([0.0, 40.0, 120.0]),
    r_right=st.sampled_from([0.0, 80.0]),
    max_speed=st.sampled_from([10.0, 100.0, 1e4]),
)
def test_servo_values_are_servo_command_on_floats(
    rho, alpha, phi, terminal, r_left, r_right, max_speed
):
    """The loops' float form gives the ObjectCommand's fields bit for bit, saturated or not."""
    arms = dict(r_left=r_left, r_right=r_right, r_left_x=-70.0, r_right_x=60.0,
                max_speed=max_speed)
    cmd = servo_command(state(rho, alpha, phi), KHEPERA, terminal_radius=terminal, **arms)
    values = servo_values(rho, alpha, phi, KHEPERA, terminal_radius=terminal, **arms)
    assert values == (cmd.v, cmd.omega, cmd.v_raw, cmd.omega_raw, cmd.limited, cmd.scale)


def test_servo_values_refuses_what_servo_command_refuses():
    for bad in (dict(r_left=-1.0), dict(max_speed=0.0)):
        arms = dict(r_left=1.0, r_right=1.0, r_left_x=-1.0, r_right_x=1.0, max_speed=1.0)
        arms.update(bad)
        with pytest.raises(ValueError):
            servo_command(state(10.0, 0.1, 0.1), KHEPERA, **arms)
        with pytest.raises(ValueError):
            servo_values(10.0, 0.1, 0.1, KHEPERA, **arms)
