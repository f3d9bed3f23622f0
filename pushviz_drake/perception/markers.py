"""Marker layouts shared by the scene (which paints them) and the extractor (which finds them).

Every body that the camera must see carries ArUco markers (dictionary ``DICT_4X4_50``) printed on
its top face. A marker is described in its body's own planar frame B (metres, x/y in the top
face plane, origin at the footprint centroid): its centre, side length and id. The marker's
"up" edge (OpenCV corners 0 -> 1) points along +y_B, so its corners in B are, in OpenCV order::

    0: (cx - s/2, cy + s/2)   1: (cx + s/2, cy + s/2)
    3: (cx - s/2, cy - s/2)   2: (cx + s/2, cy - s/2)

A top-face *texture* covers the axis-aligned bounding box [x_min, x_max] x [y_min, y_max] of the
body's footprint: texture column 0 is x_min, row 0 is y_max (the texture looks like a top view
with +x right and +y up). Mesh UVs must map a top-face point (x, y) to
``u = (x - x_min) / (x_max - x_min)``, ``v = (y - y_min) / (y_max - y_min)`` (OBJ convention,
v = 0 at the bottom row of the image).

Known layout in the body's own frame is object geometry, not camera calibration, so the
controller side may use it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pushviz_drake.core.polygon import polygon_contains

ARUCO_DICTIONARY = "DICT_4X4_50"

#: Marker ids of the pushed object. Up to 8 markers.
OBJECT_MARKER_IDS = (0, 1, 2, 3, 4, 5, 6, 7)
#: Marker id of each pusher (left, right).
PUSHER_MARKER_IDS = (10, 11)


@dataclass(frozen=True)
class Marker:
    """One square ArUco marker on a body's top face, in the body frame B (metres)."""

    marker_id: int
    centre: tuple[float, float]
    side: float

    def corners(self) -> np.ndarray:
        """(4, 2) corners in B, in OpenCV's detection order (see the module docstring)."""
        cx, cy = self.centre
        h = 0.5 * self.side
        return np.array([[cx - h, cy + h], [cx + h, cy + h], [cx + h, cy - h], [cx - h, cy - h]])


@dataclass(frozen=True)
class MarkerLayout:
    """All markers of one body plus the footprint bounding box the texture covers."""

    markers: tuple[Marker, ...]
    bbox_min: tuple[float, float]
    bbox_max: tuple[float, float]

    def ids(self) -> tuple[int, ...]:
        return tuple(m.marker_id for m in self.markers)

    def corners_by_id(self) -> dict[int, np.ndarray]:
        return {m.marker_id: m.corners() for m in self.markers}


def object_marker_layout(vertices: np.ndarray, *, max_markers: int = 4) -> MarkerLayout:
    """Markers for a convex footprint (CCW vertices in B, centroid at the origin).

    ``max_markers``: 4 (a 2 x 2 grid) or 6 (3 x 2); markers keep a quiet zone of a fifth of
    their side from the footprint's edges and from each other.

    Places up to ``max_markers`` equal squares inside the footprint, spread towards its
    extremities (a wide baseline makes the fitted homography accurate): the marker side is
    chosen as the largest of a few candidates that still fits at every position with a
    quiet-zone margin of a fifth of the side.
    """
    vertices = np.asarray(vertices, dtype=float)
    lo = vertices.min(axis=0)
    hi = vertices.max(axis=0)
    extent = hi - lo
    # Candidate centres: a 2 x 2 grid at 22% / 78% of the bounding box; with six markers a
    # 3 x 2 grid (more markers stay in view when something hides part of the top).
    fractions = ((0.22, 0.72), (0.78, 0.72), (0.78, 0.28), (0.22, 0.28))
    if max_markers == 6:
        fractions = ((0.17, 0.72), (0.5, 0.72), (0.83, 0.72), (0.83, 0.28), (0.5, 0.28),
                     (0.17, 0.28))
    grid = [(lo[0] + f[0] * extent[0], lo[1] + f[1] * extent[1]) for f in fractions]
    for side in np.linspace(0.45, 0.1, 15) * float(min(extent)):
        placed = []
        for centre in grid:
            m = Marker(
                OBJECT_MARKER_IDS[len(placed)], (float(centre[0]), float(centre[1])), float(side)
            )
            margin = 0.2 * side
            c = m.corners()
            d = np.array(
                [[-margin, margin], [margin, margin], [margin, -margin], [-margin, -margin]]
            )
            apart = max_markers != 6 or all(
                max(abs(m.centre[0] - o.centre[0]), abs(m.centre[1] - o.centre[1]))
                >= side + 2.0 * margin
                for o in placed
            )
            if polygon_contains(vertices, c + d).all() and apart:
                placed.append(m)
            if len(placed) == max_markers:
                break
        if len(placed) >= (2 if max_markers != 6 else 6):
            return MarkerLayout(
                tuple(placed), (float(lo[0]), float(lo[1])), (float(hi[0]), float(hi[1]))
            )
    raise ValueError("footprint too thin to carry two markers; give a larger object")


def pusher_marker_layout(index: int, radius: float) -> MarkerLayout:
    """One centred marker on a round pusher's top face (index 0 = left, 1 = right).

    The body's forward direction is +x_B, i.e. the marker's right edge (corners 1 -> 2).
    """
    side = 1.25 * radius  # inscribed square is 1.41 r; leave a white quiet zone
    marker = Marker(PUSHER_MARKER_IDS[index], (0.0, 0.0), side)
    return MarkerLayout((marker,), (-radius, -radius), (radius, radius))


def render_texture(layout: MarkerLayout, *, pixels_per_metre: float = 1500.0) -> np.ndarray:
    """RGB uint8 texture of the layout on white, following the module's texture convention."""
    import cv2  # noqa: PLC0415  (keep cv2 out of import time for core users)

    lo = np.array(layout.bbox_min)
    hi = np.array(layout.bbox_max)
    width = int(round((hi[0] - lo[0]) * pixels_per_metre))
    height = int(round((hi[1] - lo[1]) * pixels_per_metre))
    image = np.full((height, width), 255, dtype=np.uint8)
    dictionary = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, ARUCO_DICTIONARY))
    for m in layout.markers:
        side_px = int(round(m.side * pixels_per_metre))
        tile = cv2.aruco.generateImageMarker(dictionary, m.marker_id, side_px)
        col0 = int(round((m.centre[0] - 0.5 * m.side - lo[0]) * pixels_per_metre))
        row0 = int(round((hi[1] - (m.centre[1] + 0.5 * m.side)) * pixels_per_metre))
        image[row0 : row0 + side_px, col0 : col0 + side_px] = tile
    return np.dstack([image] * 3)
