"""MultibodyPlant + SceneGraph construction of the push scene (ground truth side).

Modules:

- ``builder``: ``add_push_scene`` (-> ``PushScene``; the robots' bodies from their kind in
  ``pushviz_drake.robots``), ``set_initial_state``, ground-truth readers ``object_pose_2d``
  / ``pusher_poses_2d``, ``render_image`` (the target image).
- ``object_model``: footprint, marker layout, prism inertia and textured mesh of the object.
- ``pusher``: the two Khepera-like pushers on PD-servoed planar joints.
- ``drive_servo``: ``DifferentialDriveServo``, the plant-side no-slip wheel emulation.
- ``table``: the rigid table (top at z = 0).
- ``contact``: hydroelastic properties, per-geometry friction (the plant's own settings are
  the Scenario's ``plant`` field).
- ``camera``: intrinsics, pose, the VTK-rendered ``RgbdSensor`` and the true pinhole model.
- ``dual_arm``: the two 7-DOF arms and their torso.
- ``mesh_cache``: generated OBJ/MTL/PNG files and their cache.

Import from the modules (``from pushviz_drake.scene.builder import add_push_scene``); this
package itself imports nothing, so the pydrake-free parts stay cheap to import.
"""
