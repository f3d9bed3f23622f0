"""The exported Meshcat replay page renders the scene in a real (headless) browser.

Runs the Fig. 12 scene (examples/khepera_fig12.yaml, projected mode, 2 s) with recording on,
adds the traces, writes the self-contained replay HTML and screenshots it at 1280 x 800 with
headless Chromium. The page embeds the scenario's bodies and traces; the pixels show the table
(its matte colour, by chromaticity, so lighting does not matter) over a large part of the view,
both pushers (red and blue bodies), and light (white top face) pixels on the table.

The page opens on the view of :func:`pushviz_drake.viz.meshcat.frame_table`, which
``run_scenario`` sets; nothing in the test moves the camera. Measured at 1280 x 800: with
Meshcat's default far view the table covered 2.2 % of the screenshot (a strip in the middle of
a grey page); with the table view it covers 31.8 %.
"""

from __future__ import annotations

import base64
import os
import re
from pathlib import Path

import numpy as np
import pytest
from browser import ChromiumNotFound, chromium_screenshot, find_chromium

from pushviz_drake.scene.pusher import PUSHER_RGBA
from pushviz_drake.scene.table import TABLE_RGBA

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
#: Screenshot size (px: a laptop screen) and Chromium's --timeout (ms) for the page to load
#: and draw.
WIDTH, HEIGHT = 1280, 800
BUDGET_MS = 5000
#: Colour-direction tolerance (rad) for "this pixel has the table's colour". The table is matte
#: and unsaturated, so its lit colour keeps its direction in RGB.
CHROMA_TOLERANCE = 0.06
#: A pusher pixel: its body colour's dominant channel exceeds both others by this much (0-255).
#: (Three.js' colour management saturates the red/blue bodies, so no chromaticity match there.)
DOMINANCE = 50
#: "Light" pixel (the object's and pushers' white top faces): every channel above this.
LIGHT_LEVEL = 170
#: The Meshcat paths the replay of the default Khepera scenario must hold: each model
#: instance of the plant under Drake's visualizer, and the traces of ``add_traces``.
SCENE_PATHS = {f"/drake/visualizer/{name}" for name in
               ("table", "object", "pusher_left", "pusher_right")}
TRACE_PATHS = {"/traces/object", "/traces/pusher_0", "/traces/pusher_1"}
#: Pass thresholds, all below what was measured (see the report in each assertion). The table's
#: share: 31.8 % measured with the table view, 2.2 % with Meshcat's default view.
MIN_TABLE_FRACTION = 0.25
MIN_PUSHER_PIXELS = 200
MIN_LIGHT_ON_TABLE_FRACTION = 0.01


def _chroma_match(image: np.ndarray, rgb, tolerance: float) -> np.ndarray:
    """Pixels whose colour direction is within ``tolerance`` rad of ``rgb`` (any brightness)."""
    pixels = image.astype(float) + 1e-9
    reference = np.asarray(rgb, dtype=float)
    cosine = (pixels @ reference) / (np.linalg.norm(pixels, axis=-1) * np.linalg.norm(reference))
    return np.arccos(np.clip(cosine, -1.0, 1.0)) < tolerance


def _dominant(image: np.ndarray, rgb, margin: float) -> np.ndarray:
    """Pixels whose channel that dominates ``rgb`` exceeds both other channels by ``margin``."""
    pixels = image.astype(float)
    k = int(np.argmax(rgb))
    others = [pixels[..., j] for j in range(3) if j != k]
    return (pixels[..., k] > others[0] + margin) & (pixels[..., k] > others[1] + margin)


def _embedded_paths(html: str) -> set[str]:
    """Every Meshcat path (and its prefixes) named in the page's embedded base64 messages."""
    paths = set()
    for blob in re.findall(r"base64,([A-Za-z0-9+/=]+)", html):
        for found in re.findall(rb"/(?:drake|traces)/[A-Za-z0-9_/-]+", base64.b64decode(blob)):
            parts = found.decode().split("/")
            paths |= {"/".join(parts[:k]) for k in range(2, len(parts) + 1)}
    return paths


def _read_png(path) -> np.ndarray:
    import cv2  # noqa: PLC0415

    bgr = cv2.imread(str(path), cv2.IMREAD_COLOR)
    assert bgr is not None, f"cannot read the screenshot {path}"
    return bgr[:, :, ::-1].copy()


@pytest.mark.browser
@pytest.mark.timeout(300)
def test_replay_html_renders_scene_in_headless_chromium(tmp_path):
    if find_chromium() is None:
        if os.environ.get("CI"):
            pytest.fail("headless Chromium is required in CI (Debian: apt-get install chromium)")
        pytest.skip("headless Chromium not installed (Debian: apt-get install chromium)")

    from pydrake.geometry import Meshcat  # noqa: PLC0415

    from pushviz_drake.run import run_scenario  # noqa: PLC0415
    from pushviz_drake.scenario_io import load_scenario  # noqa: PLC0415
    from pushviz_drake.viz.meshcat import add_traces, write_replay_html  # noqa: PLC0415

    meshcat = Meshcat()
    scenario = load_scenario(EXAMPLES / "khepera_fig12.yaml")
    scenario.mode = "projected"  # the same scene, no rendering: the page is the point here
    scenario.duration = 2.0
    result = run_scenario(scenario, meshcat=meshcat, record=True)
    add_traces(meshcat, result)
    html_path = write_replay_html(meshcat, tmp_path / "replay.html")

    html = html_path.read_text(encoding="utf-8")
    # Self-contained: every script and stylesheet is inline, nothing is fetched over the network.
    external = re.findall(
        r"<(?:script|link)\b[^>]*\b(?:src|href)\s*=\s*[\"']?(?:https?:)?//",
        html,
        flags=re.IGNORECASE,
    )
    assert not external, f"replay page loads external resources: {external}"
    paths = _embedded_paths(html)
    assert SCENE_PATHS | TRACE_PATHS <= paths, sorted((SCENE_PATHS | TRACE_PATHS) - paths)

    try:
        png_path = chromium_screenshot(
            html_path, tmp_path / "replay.png", width=WIDTH, height=HEIGHT, budget_ms=BUDGET_MS
        )
    except ChromiumNotFound as error:  # vanished between the check and the call
        pytest.fail(str(error))
    image = _read_png(png_path)
    n_pixels = image.shape[0] * image.shape[1]

    table = _chroma_match(image, TABLE_RGBA[:3], CHROMA_TOLERANCE)
    table_fraction = table.mean()
    pusher_pixels = [int(_dominant(image, rgba[:3], DOMINANCE).sum()) for rgba in PUSHER_RGBA]
    # Light pixels inside the table's bounding box (the sky-like background above the table is
    # light grey too, so count only where the table is).
    rows, cols = np.nonzero(table) if table.any() else (np.zeros(1, int), np.zeros(1, int))
    on_table = image[rows.min() : rows.max() + 1, cols.min() : cols.max() + 1]
    light_on_table_fraction = (on_table.min(axis=-1) > LIGHT_LEVEL).sum() / n_pixels
    report = (
        f"table {table_fraction:.2f}, pushers {pusher_pixels} px, "
        f"light on table {light_on_table_fraction:.3f}"
    )
    # The scene is there: the matte table, both pushers, the object's light top face.
    assert table_fraction >= MIN_TABLE_FRACTION, report
    assert min(pusher_pixels) >= MIN_PUSHER_PIXELS, report
    assert light_on_table_fraction >= MIN_LIGHT_ON_TABLE_FRACTION, report
