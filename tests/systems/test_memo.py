"""The scratch memo that skips recomputing an output from unchanged inputs."""

from __future__ import annotations

from pydrake.systems.framework import LeafSystem

from pushviz_drake.systems.memo import declare_memo, memoized


class _Counted(LeafSystem):
    def __init__(self):
        super().__init__()
        self.entry = declare_memo(self, "memo under test")


def test_memo_recomputes_only_for_other_objects_or_numbers():
    system = _Counted()
    context = system.CreateDefaultContext()
    calls = []

    def compute(tag):
        calls.append(tag)
        return tag

    a, b = object(), object()
    assert memoized(system.entry, context, (a,), (1.0,), lambda: compute("first")) == "first"
    assert memoized(system.entry, context, (a,), (1.0,), lambda: compute("again")) == "first"
    # An equal but different object, or a changed number, is a new input.
    assert memoized(system.entry, context, (b,), (1.0,), lambda: compute("b")) == "b"
    assert memoized(system.entry, context, (b,), (2.0,), lambda: compute("two")) == "two"
    assert calls == ["first", "b", "two"]
    # Each Context has its own memo.
    other = system.CreateDefaultContext()
    assert memoized(system.entry, other, (b,), (2.0,), lambda: compute("other")) == "other"
    assert memoized(system.entry, context, (b,), (2.0,), lambda: compute("never")) == "two"
