"""Shared fixtures."""

import pytest


@pytest.fixture
def saved_figures(monkeypatch):
    """The matplotlib figures saved during the test, in order, with their plotted data (for
    checks of what a figure shows rather than of the file it was written to)."""
    import matplotlib  # noqa: PLC0415

    matplotlib.use("Agg")
    from matplotlib.figure import Figure  # noqa: PLC0415

    saved = []
    original = Figure.savefig

    def savefig(self, *args, **kwargs):
        saved.append(self)
        return original(self, *args, **kwargs)

    monkeypatch.setattr(Figure, "savefig", savefig)
    return saved
