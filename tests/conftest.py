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


@pytest.fixture
def workspace_pixels():
    """``workspace_pixels(scenario, half_x, half_y)``: the image pixels (u, v) of the table
    rectangle |x| <= half_x, |y| <= half_y at the object's top-face height, as a user would
    click them for ``controller.workspace_px``."""
    import numpy as np  # noqa: PLC0415

    from pushviz_drake.scene.camera import pinhole_camera  # noqa: PLC0415

    def pixels(scenario, half_x: float, half_y: float) -> list[list[float]]:
        camera = pinhole_camera(scenario)
        h = scenario.object.height
        return [[float(c) for c in camera.project(np.array([sx * half_x, sy * half_y, h]))]
                for sx, sy in ((-1, -1), (1, -1), (1, 1), (-1, 1))]

    return pixels
