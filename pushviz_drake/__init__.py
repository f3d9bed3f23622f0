"""pushviz-drake: parking objects by pushing with uncalibrated visual servoing, in Drake.

Sub-packages:

- ``core``: the paper's mathematics as pure NumPy functions (no pydrake import).
- ``perception``: marker layouts, OpenCV feature extraction, pinhole models for projected mode.
- ``scene``: MultibodyPlant + SceneGraph construction (object, pushers, table, camera).
- ``systems``: thin Drake LeafSystems over ``core`` and ``perception``.
- ``viz``: Meshcat helpers and matplotlib figures.
- ``evaluation``: metrics over simulation results.
"""

__version__ = "0.1.0"
