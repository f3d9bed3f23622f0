# 20 scenarios like the paper's Khepera experiments (Figs. 12-14): the object starts left of
# the target, up to 30 deg off its yaw; the target is near the examples' one; the robots start
# at random bearings 0.45-0.65 m from the object; the camera is drawn close to the examples'
# one (about 1.5 m away, fx != fy, principal point off-centre). The base suite of the fault
# table (tools/fault_table.py) and the rendered subset of the evaluation.
name: khepera_paper_like_20
generator:
  base: ../khepera_fig12.yaml
  count: 20
  seed: 7
  object_x: [-0.45, -0.1]
  object_y: [-0.05, 0.3]
  target_x: [0.25, 0.35]
  target_y: [0.05, 0.15]
  target_yaw_deg: [80, 100]
  yaw_error_deg: [-30, 30]
  camera_x: [-0.1, 0.1]
  camera_y: [-1.2, -1.0]
  camera_z: [1.0, 1.2]
  look_at_jitter: 0.05
  fov_y_deg: [53, 58]
  aspect_fx_fy: [0.95, 1.05]
  principal_offset_px: [-20, 20]
