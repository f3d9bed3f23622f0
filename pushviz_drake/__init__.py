"""pushviz-drake: parking objects by pushing with uncalibrated visual servoing, in Drake.

Sub-packages:

- ``core``: the paper's mathematics as pure NumPy functions (no pydrake import).
- ``perception``: marker layouts, OpenCV feature extraction, pinhole models for projected mode.
- ``scene``: MultibodyPlant + SceneGraph construction (object, table, camera; the robots'
  bodies come from their kind).
- ``robots``: one module per robot kind behind one interface, chosen in one registry.
- ``systems``: thin Drake LeafSystems over ``core`` and ``perception``.
- ``viz``: Meshcat helpers and matplotlib figures.
- ``evaluation``: metrics, suites, the batch runner, summary figures.

Modules: ``scenario`` (the Scenario tree) and ``scenario_io`` (reading and checking it);
``station`` and ``controller``, the two halves as Diagrams (ground truth on one side, images
only on the other); ``diagram`` wires them; ``run`` simulates a scenario into a
``result.RunResult``; ``kinematic_run`` is the kinematic mode; ``cli`` the subcommands.
"""

__version__ = "0.1.0"
