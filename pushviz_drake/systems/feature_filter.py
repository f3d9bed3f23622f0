"""The feature filter between the controller's feature source and the systems that use the
features (:mod:`pushviz_drake.perception.feature_filter` holds the maths)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem

from pushviz_drake.perception.feature_filter import (
    FeatureFilterParams,
    FilterState,
    estimate,
    fuse,
    record_commands,
    reference_points,
)
from pushviz_drake.perception.features import ImageFeatures


class FeatureFilter(LeafSystem):
    """Features -> filtered (and, with ``params.compensate``, delay-compensated) features.

    .. pydrake_system::

        name: FeatureFilter
        input_ports:
        - features
        output_ports:
        - features

    - ``features`` (input): ``ImageFeatures`` with their ``capture_time`` (s), held between
      frames (the feature source's output, after the perception faults if any).
    - ``pusher_commands`` (only with a ``commands_model``): the robots' commands, an object
      with per-robot ``v`` (m/s) and ``omega`` (rad/s) tuples (``PusherCommands``); kept in
      the state for the Smith predictor (read by the update only: the output does not
      depend on it).
    - ``features`` (output): ``ImageFeatures`` estimated by
      :func:`~pushviz_drake.perception.feature_filter.estimate`, stamped with the time they
      are for.

    The abstract state is a ``FilterState``: the tracks and the frame clock. A periodic
    update at the camera ``period`` (the controller's frame clock; also at initialisation)
    fuses the held input into the tracks and sets the clock to the event time. The output
    fuses the input it sees on the fly (fusing is idempotent), so a frame is used in the
    same interval it arrives in, as without the filter; it depends on the state and the
    input only, so it is computed once per frame, not once per plant step.
    """

    def __init__(self, *, period: float, footprint: np.ndarray, params: FeatureFilterParams,
                 commands_model=None):
        super().__init__()
        self._params = params
        self._footprint = np.asarray(footprint, dtype=float)
        self._reference = reference_points(self._footprint)
        self._input = self.DeclareAbstractInputPort(
            name="features", model_value=AbstractValue.Make(ImageFeatures())
        )
        # The robots' commands, read by the update only (the output does not depend on them:
        # no algebraic loop through the adapter, whose commands depend on the features).
        self._commands = None if commands_model is None else self.DeclareAbstractInputPort(
            name="pusher_commands", model_value=AbstractValue.Make(commands_model)
        )
        self._state = self.DeclareAbstractState(AbstractValue.Make(FilterState()))
        self.DeclareInitializationUnrestrictedUpdateEvent(update=self._update)
        self.DeclarePeriodicUnrestrictedUpdateEvent(
            period_sec=float(period), offset_sec=float(period), update=self._update
        )
        self.DeclareAbstractOutputPort(
            name="features",
            alloc=lambda: AbstractValue.Make(ImageFeatures()),
            calc=self._calc,
            prerequisites_of_calc={self._input.ticket(), self.all_state_ticket()},
        )

    def filter_state(self, context) -> FilterState:
        return context.get_abstract_state(int(self._state)).get_value()

    def _fused(self, context) -> FilterState:
        return fuse(self.filter_state(context), self._input.Eval(context), self._params,
                    self._reference)

    def _update(self, context, state):
        fused = self._fused(context)
        if self._commands is not None:
            # The commands computed since the last update, applied until this one.
            commands = self._commands.Eval(context)
            fused = record_commands(fused, fused.clock,
                                    tuple(zip(commands.v, commands.omega, strict=True)))
        fused = replace(fused, clock=context.get_time())
        state.get_mutable_abstract_state(int(self._state)).set_value(fused)

    def _calc(self, context, output):
        output.set_value(
            estimate(self._fused(context), self._params, self._reference, self._footprint)
        )
