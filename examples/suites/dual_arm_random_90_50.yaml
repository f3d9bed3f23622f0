# 50 random dual-arm scenarios as dual_arm_random_50.yaml, but with the box up to 90 deg off
# the target's yaw (another seed): tasks the paper's single leg mostly cannot park, for the
# auto planner. The arms' reach (about 0.3 m of the table's depth) bounds what any plan can do.
name: dual_arm_random_90_50
generator:
  base: ../dual_arm_fig15.yaml
  count: 50
  seed: 4
  object_x: [-0.07, 0.07]
  object_y: [-0.08, -0.05]
  target_x: [-0.04, 0.04]
  target_y: [0.12, 0.16]
  target_yaw_deg: [-8, 8]
  yaw_error_deg: [-90, 90]
  camera_x: [-0.05, 0.05]
  camera_y: [-0.6, -0.5]
  camera_z: [1.4, 1.5]
  look_at_jitter: 0.03
  fov_y_deg: [43, 47]
  aspect_fx_fy: [0.9, 1.1]
  principal_offset_px: [-30, 30]
