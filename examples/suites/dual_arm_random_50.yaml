# 50 random dual-arm scenarios around the paper's experiment (Sec. 6.3.2): the box starts near
# the table's near edge up to 25 deg off the target's yaw, the target lies about 0.2 m further
# out (within the arms' reach, which covers about 0.3 m of the table's depth), and the head
# camera is drawn about its place in examples/dual_arm_fig15.yaml (position, look-at jitter,
# field of view, fx != fy, principal point off-centre). Same controller settings as the
# example. The arms start at their home pose.
name: dual_arm_random_50
generator:
  base: ../dual_arm_fig15.yaml
  count: 50
  seed: 3
  object_x: [-0.07, 0.07]
  object_y: [-0.08, -0.05]
  target_x: [-0.04, 0.04]
  target_y: [0.12, 0.16]
  target_yaw_deg: [-8, 8]
  yaw_error_deg: [-25, 25]
  camera_x: [-0.05, 0.05]
  camera_y: [-0.6, -0.5]
  camera_z: [1.4, 1.5]
  look_at_jitter: 0.03
  fov_y_deg: [43, 47]
  aspect_fx_fy: [0.9, 1.1]
  principal_offset_px: [-30, 30]
