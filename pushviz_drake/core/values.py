"""Immutable values that travel through Drake abstract ports and states."""

from __future__ import annotations


class SharedValue:
    """Mixin for frozen dataclasses carried in Drake ``AbstractValue`` s.

    Drake copies an abstract value (``copy.deepcopy`` for Python objects) whenever it stores or
    hands one on: every discrete update and many port evaluations. These values are frozen and
    never modified in place (their arrays included), so a copy can be the value itself; the
    generic deep copy of features with their marker-corner dicts took about a tenth of a
    projected-mode run.
    """

    __slots__ = ()

    def __copy__(self):
        return self

    def __deepcopy__(self, memo):
        return self
