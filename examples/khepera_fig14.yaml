# The paper's third Khepera experiment (Fig. 14): a 0.8 x 0.4 m box on a 2 x 1.5 m table,
# two Khepera-like robots, one fixed camera about 1.5 m away (1280 x 960, 10 Hz), gains
# k_rho = 0.2, k_alpha = 1, k_phi = 0.4, k_omega = 2, speed cap 0.1 m/s. The three experiments
# share the target (long side facing the start, so the robots push the 0.8 m face); the
# paper does not give its start poses, these are ours.
name: khepera_fig14
robots: khepera
mode: rendered
object:
  size: [0.8, 0.4]
  initial_pose: {x: -0.24, y: 0.10, yaw_deg: 119}
  target_pose: {x: 0.3, y: 0.1, yaw_deg: 90}
pushers:
  left_start: {x: -0.8, y: 0.45, yaw_deg: 0}
  right_start: {x: -0.75, y: -0.15, yaw_deg: 0}
camera:
  position: [0.0, -1.1, 1.1]
  look_at: [0.0, 0.0, 0.0]
  width: 1280
  height: 960
  fov_y_deg: 55
  rate_hz: 10
controller: {k_rho: 0.2, k_alpha: 1.0, k_phi: 0.4, k_omega: 2.0, max_speed: 0.1}
duration: 90
