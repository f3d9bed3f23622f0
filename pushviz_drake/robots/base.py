"""The robot-kind interface: what a kind of pusher adds to the station and the controller.

A kind (two Khepera-like bases, a dual-arm manipulator, ...) is one :class:`RobotKind`
subclass, registered by name in :data:`pushviz_drake.robots.ROBOT_KINDS`; the scenario's
``robots`` field picks one. Nothing outside ``pushviz_drake/robots`` asks which kind a scenario
uses: it asks the kind.

Station side (ground truth allowed): its table, its bodies in the plant, its drivers (the
robot's own servos or IK, and the physical faults acting on them), its initial state, the
checks of its start poses, and what it logs for evaluation. Controller side (images only): its
marker layouts, its pusher adapter (approach and push phases, (62)-(67)) and the adapter's
telemetry columns. The controller's commands reach the station through ports named
:attr:`RobotKind.command_ports`; robot-internal measurements (an arm's own joint state, never
the object's) come back through :attr:`RobotKind.feedback_ports`.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field

import numpy as np

from pushviz_drake.scenario import Pose2d, Scenario


@dataclass
class RobotParts:
    """What a kind added to the plant (before ``Finalize``).

    ``bodies``: the bodies carrying the pushers' markers (the Khepera bases, the arms' tools),
    in pusher order; ``instances``: their model instances (the arms' whole instances);
    ``extra``: kind-specific handles (for ``finalize`` and the drivers)."""

    bodies: tuple = ()
    instances: tuple = ()
    extra: dict = field(default_factory=dict)


@dataclass
class Drivers:
    """The drivers a kind added to the station: the command inputs the controller drives,
    the feedback outputs it reads, and the ground-truth outputs logged for evaluation, each by
    its exported port name; ``systems``: the driver systems themselves (name -> system)."""

    inputs: dict = field(default_factory=dict)
    feedback: dict = field(default_factory=dict)
    evaluation: dict = field(default_factory=dict)
    systems: dict = field(default_factory=dict)


class RobotKind(ABC):
    """One kind of pusher pair. Subclasses set the class attributes and implement the
    methods; see the module docstring for which half uses what."""

    #: The scenario's ``robots`` value that selects this kind.
    name: str = ""
    #: Table top (x, y, thickness) in m.
    table_size: tuple[float, float, float] = (0.0, 0.0, 0.0)
    #: Presentation only: the Meshcat table view (:func:`pushviz_drake.viz.meshcat.table_view`)
    #: looks from the scenario camera's azimuth turned by this much (degrees).
    view_azimuth_offset_deg: float = 0.0
    #: Adapter outputs -> station inputs, one per robot, connected by these names.
    command_ports: tuple[str, ...] = ()
    #: Station outputs -> adapter inputs (robot-internal measurements), by these names.
    feedback_ports: tuple[str, ...] = ()
    #: The adapter's telemetry columns (one row per camera frame).
    telemetry_columns: tuple[str, ...] = ()
    #: Whether the ``faults.contact_loss_*`` fault (a robot driven off the object) applies.
    supports_contact_loss: bool = False

    # -- both halves ------------------------------------------------------------------------
    @abstractmethod
    def pusher_radius(self, scenario: Scenario) -> float:
        """Radius (m) of the round part that touches the object."""

    @abstractmethod
    def pusher_layouts(self, scenario: Scenario) -> tuple:
        """The pushers' marker layouts (each in its own body frame), in pusher order."""

    @abstractmethod
    def pusher_marker_height(self, scenario: Scenario) -> float:
        """Height (m) of the pushers' markers above their body frames."""

    def start_poses(self, scenario: Scenario) -> tuple[Pose2d, ...]:
        """The pushers' planar start poses, when the scenario gives them (else empty)."""
        return ()

    def with_start_poses(self, scenario: Scenario, poses) -> None:
        """Set the pushers' start poses in ``scenario`` (suite generators draw them)."""
        raise ValueError(f"robots: {self.name}: the robots have no start poses to set")

    # -- station ----------------------------------------------------------------------------
    @abstractmethod
    def add_to_plant(self, plant, scenario: Scenario, *, friction: float) -> RobotParts:
        """Add the robots' bodies to ``plant`` (not finalized); ``friction``: the pushers'
        per-geometry Coulomb coefficient."""

    @abstractmethod
    def finalize(self, plant, scene_graph, parts: RobotParts, *, table) -> None:
        """After ``plant.Finalize()``: collision filters and the like."""

    @abstractmethod
    def add_drivers(self, builder, scene, scenario: Scenario) -> Drivers:
        """The robots' drivers in the station, wired to the plant."""

    @abstractmethod
    def set_initial_state(self, plant, plant_context, scenario: Scenario) -> None:
        """The robots at their start, at rest (the plant must contain them)."""

    @abstractmethod
    def check_start(self, scenario: Scenario, footprint: np.ndarray, camera) -> None:
        """Raise ScenarioError (naming the field) for a start the robots cannot run from;
        ``camera``: the scenario's true pinhole (station side)."""

    # -- controller -------------------------------------------------------------------------
    @abstractmethod
    def make_adapter(self, scenario: Scenario, *, footprint: np.ndarray):
        """The pusher adapter LeafSystem (unconnected)."""

    # -- evaluation -------------------------------------------------------------------------
    @abstractmethod
    def plot_commands(self, fig, grid, result) -> None:
        """Draw the robots' commands into the run figure's last row."""
