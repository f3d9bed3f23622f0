"""Skipping a Calc whose inputs did not change although Drake says they might have.

Drake marks a system's whole discrete state changed at every one of its periodic updates,
whether or not the update altered a value, and so recomputes every output that depends on
it. The adapters' and the servo controller's updates run every camera frame and mostly leave
the values their outputs read as they were (the adapters only note the time they last saw
everything), so each output was computed twice a frame: once before and once after the
update, from the same values. A memo in a scratch cache entry (no prerequisites, so Drake
never touches it; the pattern Drake documents for scratch space) keeps the last result with
the values it was computed from: the frozen input objects themselves (compared by identity:
they are replaced, never modified) and a few numbers (compared by value).
"""

from __future__ import annotations

from pydrake.common.value import AbstractValue
from pydrake.systems.framework import ValueProducer


class _Memo:
    __slots__ = ("objects", "numbers", "value")

    def __init__(self):
        self.objects, self.numbers, self.value = None, None, None


def declare_memo(system, description: str):
    """A scratch cache entry of ``system`` for :func:`memoized`."""
    return system.DeclareCacheEntry(
        description=description,
        value_producer=ValueProducer(
            allocate=lambda: AbstractValue.Make(_Memo()), calc=lambda context, value: None
        ),
        prerequisites_of_calc={system.nothing_ticket()},
    )


def memoized(entry, context, objects: tuple, numbers: tuple, compute):
    """``compute()``, or its last result when ``objects`` are the same objects and ``numbers``
    equal those it was computed from (``entry`` from :func:`declare_memo`)."""
    memo = entry.get_mutable_cache_entry_value(context).GetMutableValueOrThrow()
    if (
        memo.objects is not None
        and memo.numbers == numbers
        and all(a is b for a, b in zip(memo.objects, objects, strict=True))
    ):
        return memo.value
    value = compute()
    memo.objects, memo.numbers, memo.value = objects, numbers, value
    return value
