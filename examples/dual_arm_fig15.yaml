# The paper's dual-arm experiment (Sec. 6.3.2, Figs. 15-16): a 0.6 x 0.4 m box on an
# 0.8 x 2 m table, pushed by the finger tips of two 7-DOF arms (the KUKA LBR iiwa's layout and
# limits) on a torso at the table's edge, seen by one camera of the robot's head about 1.5 m
# away (1024 x 768, 25 Hz), gains k_rho = 0.03, k_alpha = 0.15, k_phi = 0.05. The start is
# chosen so that the first image gives the paper's initial state, rho_bar = 127 px,
# alpha_bar = -10 deg, phi_bar = 10 deg (the paper does not give the poses).
name: dual_arm_fig15
robots: dual_arm
mode: projected
object:
  size: [0.6, 0.4]
  height: 0.1
  mass: 2.0
  # Six markers (3 x 2): the arms hide the near row from the head camera while they push.
  markers: 6
  initial_pose: {x: 0.067, y: -0.066, yaw_deg: 8.43}
  target_pose: {x: 0.0, y: 0.14, yaw_deg: 0}
camera:
  # On the robot's head, above and in front of the torso, looking down at the table.
  position: [0.0, -0.55, 1.45]
  look_at: [0.0, 0.05, 0.0]
  width: 1024
  height: 768
  fov_y_deg: 45
  rate_hz: 25
controller:
  k_rho: 0.03
  k_alpha: 0.15
  k_phi: 0.05
  # 2 mm/s per px/s: about the camera's own scale on the table (~550 px/m), so k_rho acts
  # on the image distance about as the paper's numbers say.
  speed_scale: 0.002
  max_speed: 0.05
  # Face-normal pushes with G as the servo's point: the tips also push sideways, (5).
  directions: face_normal_centre
  approach_standoff: 0.03
  # The last 90 px steer phi_bar to zero (core.control_law) while the tips push obliquely
  # towards the goal (arms.oblique_end_game): with forward-only pushing the heading can only
  # be turned while the box still travels.
  terminal_radius_px: 90
  rho_tolerance_px: 4
  # The paper's gains are slow: judge progress over 40 s, and stop (rather than re-approach)
  # when it ends.
  stall_window: 40.0
  max_reselections: 0
duration: 260
# The arms were tuned at 5 ms plant steps (stiff PD joints, compliant finger tips).
plant: {time_step: 0.005}
