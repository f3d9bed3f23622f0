"""The dual-arm adapter on a bare Context with hand-made inputs: the approach commands and the
pushing tip velocities (5), (65)-(67) in each tool's own frame."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from pushviz_drake.core.approach import Phase
from pushviz_drake.core.control_law import Gains, ObjectCommand
from pushviz_drake.core.image_state import ImageState
from pushviz_drake.core.push_phases import PhaseState
from pushviz_drake.core.selection import ServoGeometry, select_task
from pushviz_drake.core.unicycle import pose_matrix
from pushviz_drake.perception.features import ImageFeatures, PusherFeatures
from pushviz_drake.scenario_io import apply_overrides, load_scenario
from pushviz_drake.systems.arm import ArmAdapterParams, ArmPusherAdapter
from pushviz_drake.systems.controller import SelectionStatus, ServoOutput
from pushviz_drake.systems.push_phases import PushPhaseParams

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
BOX = np.array([[-0.3, -0.2], [0.3, -0.2], [0.3, 0.2], [-0.3, 0.2]])
SCALE = np.diag([500.0, 500.0, 1.0])  # a top-down camera, 500 px/m (it makes the inputs)
SPEED_SCALE = 0.002
K_E = 1.0
CONTACT_HEIGHT, TRAVEL_HEIGHT = 0.05, 0.14
TIP_RADIUS = 0.02


PARAMS = ArmAdapterParams(
    phases=PushPhaseParams(
        period=0.04,
        standoff=0.03,
        speed_scale=SPEED_SCALE,
        stall_window=4.0,
        stall_decrease=0.05,
        max_reselections=3,
        lost_timeout=5.0,
    ),
    tip_radius=TIP_RADIUS,
    k_e=K_E,
    max_tip_speed=0.05,
    approach_speed=0.06,
    contact_height=CONTACT_HEIGHT,
    travel_height=TRAVEL_HEIGHT,
    oblique_radius=0.0,
    oblique_cone=0.0,
    oblique_wide=False,
    k_rho=0.0,
    k_phi=0.0,
)


def _adapter(**oblique):
    return ArmPusherAdapter(params=dataclasses.replace(PARAMS, **oblique), footprint=BOX)


def _selection(H, target=(0.0, 0.3, 0.0)):
    return select_task(
        H,
        SCALE @ pose_matrix(target),
        BOX,
        gains=Gains(k_rho=0.03, k_alpha=0.15, k_phi=0.05),
        mu=0.5,
        delta_gamma=math.radians(10.0),
        margin=math.radians(5.0),
        directions="face_normal_centre",
        pusher_radius=TIP_RADIUS,
    )


def _context(adapter, tips, *, phase, servo=None, heights=(CONTACT_HEIGHT,) * 2,
             target=(0.0, 0.3, 0.0)):
    """Object at the origin of W (so O = W), the target 0.3 m ahead (or at ``target``);
    ``tips``: (position, heading) of each tool in O (m)."""
    H = SCALE @ pose_matrix((0.0, 0.0, 0.0))
    selection = _selection(H, target)
    tools = tuple(
        PusherFeatures(valid=True, position=SCALE[:2, :2] @ p, heading=np.asarray(h, float))
        for p, h in tips
    )
    context = adapter.CreateDefaultContext()
    adapter.GetInputPort("features").FixValue(
        context, ImageFeatures(valid=True, object_homography=H, pushers=tools)
    )
    adapter.GetInputPort("selection").FixValue(
        context, SelectionStatus(selection=selection, message="selected", count=1)
    )
    adapter.GetInputPort("servo").FixValue(context, servo or ServoOutput())
    for i in (0, 1):
        adapter.GetInputPort(f"arm_status_{i}").FixValue(
            context, np.array([heights[i], 1.0, 0.0, 0.3])
        )
    adapter.set_phase_state(
        context, PhaseState(phase, role=0, count=1, window=None, last_seen=None, stop_reason="")
    )
    return context, selection


def test_travel_goes_above_the_standoff_points():
    adapter = _adapter()
    up = ([0.0, 1.0],) * 2  # both tools' x_F along +y of O
    context, selection = _context(
        adapter, [((-0.2, -0.5), up[0]), ((0.2, -0.5), up[1])], phase=Phase.TRAVEL,
        heights=(0.18, 0.18),
    )
    assert np.allclose(selection.y_O, [0.0, 1.0])
    for i in (0, 1):
        v_Fx, v_Fy, z = adapter.GetOutputPort(f"tip_command_{i}").Eval(context)
        assert z == TRAVEL_HEIGHT
        # The standoffs lie 0.25 m ahead (+y = +x_F) and a few mm sideways: mostly forwards,
        # at the approach speed cap.
        assert v_Fx == pytest.approx(0.06, abs=2e-3)
        assert abs(v_Fy) < 0.005


def test_push_gives_the_tip_velocities_of_5_and_65_to_67():
    adapter = _adapter()
    v_px, omega = 10.0, 0.02
    command = ObjectCommand(v=v_px, omega=omega, v_raw=v_px, omega_raw=omega, limited=False,
                            scale=1.0)
    servo = ServoOutput(active=True, converged=False, command=command, lyapunov=1.0)
    H = SCALE @ pose_matrix((0.0, 0.0, 0.0))
    sel = _selection(H)
    P_L, P_R = sel.push.P_L, sel.push.P_R
    contact_L = P_L - TIP_RADIUS * sel.normal_L
    contact_R = P_R - TIP_RADIUS * sel.normal_R
    # Left tool 1 cm left of its contact position, x_F = +y; right tool on its contact
    # position, turned by -90 deg (x_F = +x, so y_F = +y).
    context, _ = _context(
        adapter,
        [(contact_L - (0.01, 0.0), (0.0, 1.0)), (contact_R, (1.0, 0.0))],
        phase=Phase.PUSH,
        servo=servo,
    )
    v = v_px * SPEED_SCALE  # m/s
    # (5) with the lever arms from G (the origin of O), motion frame x = +x, y = +y:
    v_L = np.array([-P_L[1] * omega, v + P_L[0] * omega])
    v_R = np.array([-P_R[1] * omega, v + P_R[0] * omega])
    # (66): left tool axes x_F = (0, 1), y_F = (-1, 0); (65): e = (0.01, 0) along x,
    # v_T = k_e e in tool components (0, -0.01).
    expected_L = np.array([v_L[1], -v_L[0]]) + K_E * np.array([0.0, -0.01])
    # (67): right tool axes x_F = (1, 0), y_F = (0, 1); no lateral error.
    expected_R = v_R
    left = adapter.GetOutputPort("tip_command_0").Eval(context)
    right = adapter.GetOutputPort("tip_command_1").Eval(context)
    np.testing.assert_allclose(left[:2], expected_L, atol=1e-9)
    np.testing.assert_allclose(right[:2], expected_R, atol=1e-9)
    assert left[2] == right[2] == CONTACT_HEIGHT
    # The lateral terms -r_y omega of (5) are there: the tips turn the box about G.
    assert v_L[0] == pytest.approx(0.2 * omega)


def _pushing_tip_commands(adapter, *, rho_bar, alpha_deg, target=(0.0, 0.3, 0.0)):
    """Both tips' commands [along x_F, along y_F] (m/s) while pushing, the servo at
    ``rho_bar`` px with the goal ``alpha_deg`` off the motion direction (phi_bar = 0),
    commanding v = 1 px/s, the tips on their contact positions, both tools along +y."""
    state = ImageState(rho_bar=rho_bar, alpha_bar=math.radians(alpha_deg), phi_bar=0.0,
                       psi_bar=0.0)
    command = ObjectCommand(v=1.0, omega=0.0, v_raw=1.0, omega_raw=0.0, limited=False,
                            scale=1.0)
    servo = ServoOutput(
        active=True, converged=False, command=command, lyapunov=1.0,
        geometry=ServoGeometry(state=state, centre=np.zeros(2), y_bar=np.array([0.0, 1.0])),
    )
    sel = _selection(SCALE @ pose_matrix((0.0, 0.0, 0.0)), target)
    assert np.allclose(sel.y_O, [0.0, 1.0])  # the near face, pushed along +y
    contacts = [sel.push.P_L - TIP_RADIUS * sel.normal_L, sel.push.P_R - TIP_RADIUS * sel.normal_R]
    up = (0.0, 1.0)  # x_F = +y, y_F = -x for both tools
    context, _ = _context(adapter, [(contacts[0], up), (contacts[1], up)], phase=Phase.PUSH,
                          servo=servo, target=target)
    return [adapter.GetOutputPort(f"tip_command_{i}").Eval(context)[:2] for i in (0, 1)]


def _tool_components(v_W):
    """[along x_F, along y_F] of a velocity in O for a tool whose x_F is +y (y_F = -x)."""
    return np.array([v_W[1], -v_W[0]])


def test_oblique_end_game_pushes_towards_the_goal_inside_the_cone():
    """Inside the oblique radius: the goal 10 deg to the left of y (alpha_bar = -10 deg, the
    cone is 20 deg), rho_bar = 20 px, phi_bar = 0: both tips translate the box straight at
    the goal, at k_rho rho_bar speed_scale (m/s) along (-sin 10 deg, cos 10 deg)."""
    k_rho = 0.12
    adapter = _adapter(oblique_radius=90.0, oblique_cone=math.radians(20.0), k_rho=k_rho,
                       k_phi=0.2)
    tips = _pushing_tip_commands(adapter, rho_bar=20.0, alpha_deg=-10.0)
    speed = k_rho * 20.0 * SPEED_SCALE
    v_W = speed * np.array([-math.sin(math.radians(10.0)), math.cos(math.radians(10.0))])
    for tip in tips:
        np.testing.assert_allclose(tip, _tool_components(v_W), atol=1e-9)


@pytest.mark.parametrize(("wide", "target", "oblique"), [
    (True, (-0.25, 0.3, 0.0), True),   # bearing 40 deg at selection, beyond the 20 deg cone
    (False, (-0.25, 0.3, 0.0), False),  # the same leg without wide legs (planner: paper)
    (True, (-0.05, 0.3, 0.0), False),  # bearing 9.5 deg: inside the cone, the law's leg
])
def test_a_leg_selected_with_its_bearing_beyond_the_cone_is_pushed_obliquely_from_its_start(
        wide, target, oblique):
    """rho_bar = 200 px, far outside the 90 px oblique radius, the goal 40 deg to the left
    (alpha_bar = -40 deg, phi_bar = 0). A wide leg translates the box along the cone's edge
    towards the goal, 20 deg left of y, at k_rho rho_bar speed_scale cos(20 deg); otherwise
    both tips carry the servo's command, v = 1 px/s straight along y."""
    k_rho = 0.12
    adapter = _adapter(oblique_radius=90.0, oblique_cone=math.radians(20.0), k_rho=k_rho,
                       k_phi=0.2, oblique_wide=wide)
    tips = _pushing_tip_commands(adapter, rho_bar=200.0, alpha_deg=-40.0, target=target)
    if oblique:
        speed = k_rho * 200.0 * SPEED_SCALE * math.cos(math.radians(20.0))
        v_W = speed * np.array([-math.sin(math.radians(20.0)), math.cos(math.radians(20.0))])
    else:
        v_W = np.array([0.0, SPEED_SCALE])
    for tip in tips:
        np.testing.assert_allclose(tip, _tool_components(v_W), atol=1e-9)


@pytest.mark.parametrize(("planner", "wide"), [("auto", True), ("paper", False)])
def test_wide_legs_are_the_auto_planners_only(planner, wide):
    """Under ``planner: paper`` the legs stay the paper's: oblique only in the end game."""
    scenario = apply_overrides(load_scenario(EXAMPLES / "dual_arm_fig15.yaml"),
                               [f"controller.planner={planner}"])
    assert ArmAdapterParams.from_scenario(scenario).oblique_wide is wide
