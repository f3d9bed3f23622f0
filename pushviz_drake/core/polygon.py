"""Planar polygon geometry: validation, hull, area moments, distances, containment, growth.

Polygons are (N, 2) arrays of vertices; most helpers want a convex counter-clockwise one
(:func:`convex_polygon` makes one from any orientation and rejects the rest). Units are the
caller's (object-frame metres or image pixels); nothing here depends on them. Pure NumPy.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from pushviz_drake.core.angles import signed_angle

CONTOUR_TOL = 1e-9
"""Relative tolerance: a vertex whose turn has |sin| <= this is collinear with its neighbours."""


class ContourError(ValueError):
    """The contour is not a usable convex polygon (or the centre is not inside it)."""


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def convex_polygon(points, *, tol: float = CONTOUR_TOL) -> np.ndarray:
    """Validate a convex contour and return it as an (N, 2) counter-clockwise array.

    Accepts either orientation, an optional repeated closing point, repeated points, and
    collinear intermediate points (they are removed: a straight edge sampled densely is still
    one edge). The result is strictly convex: every vertex turns left by more than ``tol``
    (relative sine). Raises ContourError for fewer than 3 distinct points, zero area (all
    collinear), a reflex vertex (non-convex), a spike that doubles back on itself, or a
    self-intersecting outline whose turns are all left (e.g. a pentagram, total turn 4 pi).
    A fresh array on every call; the validation itself is done once per contour and
    tolerance (the selection checks the same footprint for every candidate direction).
    """
    pts = np.asarray(points, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise ContourError(f"contour must be an (N, 2) array, got shape {pts.shape}")
    return _convex_polygon(np.ascontiguousarray(pts).tobytes(), pts.shape, float(tol)).copy()


@functools.lru_cache(maxsize=256)
def _convex_polygon(data: bytes, shape: tuple, tol: float) -> np.ndarray:
    """convex_polygon of the (N, 2) contour with these bytes, validated once (errors are
    raised again on every call: they are not cached). Read-only, as it is shared."""
    pts = np.frombuffer(data, dtype=float).reshape(shape)
    if not np.all(np.isfinite(pts)):
        raise ContourError("contour has non-finite coordinates")
    if len(pts) < 3:
        raise ContourError(f"contour needs at least 3 points, got {len(pts)}")
    scale = float(np.max(np.ptp(pts, axis=0)))
    if not scale > 0.0:
        raise ContourError("contour points all coincide")
    # Drop repeated consecutive points (including a closing copy of the first point).
    step = np.linalg.norm(pts - np.roll(pts, 1, axis=0), axis=1)
    pts = pts[step > tol * scale]
    if len(pts) < 3:
        raise ContourError("contour has fewer than 3 distinct points")
    area = 0.5 * float(np.sum(_cross(pts, np.roll(pts, -1, axis=0))))
    if abs(area) <= tol * scale**2:
        raise ContourError("contour is degenerate: zero area (all points collinear)")
    if area < 0.0:
        pts = pts[::-1].copy()
    # Remove collinear intermediate vertices until every remaining vertex turns.
    while True:
        e_in = pts - np.roll(pts, 1, axis=0)
        e_out = np.roll(pts, -1, axis=0) - pts
        norms = np.linalg.norm(e_in, axis=1) * np.linalg.norm(e_out, axis=1)
        sin_turn = _cross(e_in, e_out) / norms
        dot = np.sum(e_in * e_out, axis=1)
        straight = np.abs(sin_turn) <= tol
        if np.any(straight & (dot < 0.0)):
            i = int(np.flatnonzero(straight & (dot < 0.0))[0])
            raise ContourError(f"contour doubles back on itself at point {i}: not a simple polygon")
        if not np.any(straight):
            break
        pts = pts[~straight]
        if len(pts) < 3:
            raise ContourError("contour is degenerate: fewer than 3 non-collinear vertices")
    if np.any(sin_turn < 0.0):
        i = int(np.flatnonzero(sin_turn < 0.0)[0])
        raise ContourError(f"contour is not convex: reflex vertex at {pts[i].tolist()}")
    total_turn = float(np.sum(signed_angle(e_in, e_out)))
    if abs(total_turn - 2.0 * math.pi) > 1e-6:
        raise ContourError(
            f"contour is self-intersecting: it turns by {total_turn / (2 * math.pi):.3g} x 2 pi"
        )
    pts.flags.writeable = False
    return pts


def convex_hull_ccw(points: np.ndarray) -> np.ndarray:
    """Monotone-chain convex hull, CCW, no repeated or collinear points."""
    pts = sorted({(float(x), float(y)) for x, y in points})
    if len(pts) < 3:
        return np.array(pts)

    def half(seq):
        out: list[tuple[float, float]] = []
        for p in seq:
            while len(out) >= 2:
                (ax, ay), (bx, by) = out[-2], out[-1]
                if (bx - ax) * (p[1] - ay) - (by - ay) * (p[0] - ax) > 1e-12:
                    break
                out.pop()
            out.append(p)
        return out

    lower = half(pts)
    upper = half(reversed(pts))
    return np.array(lower[:-1] + upper[:-1])


def signed_area(polygon: np.ndarray) -> float:
    """Shoelace area of an (N, 2) polygon, positive for CCW vertices in a y-up frame."""
    x, y = polygon[:, 0], polygon[:, 1]
    following = (np.arange(len(polygon)) + 1) % len(polygon)  # np.roll(arange, -1)
    return 0.5 * float(np.dot(x, y[following]) - np.dot(x[following], y))


def polygon_area_centroid(vertices: np.ndarray) -> tuple[float, np.ndarray]:
    """Signed area (positive for CCW) and area centroid (2,) of a simple polygon (N, 2)."""
    v = np.asarray(vertices, dtype=float)
    w = np.roll(v, -1, axis=0)
    cross = v[:, 0] * w[:, 1] - w[:, 0] * v[:, 1]
    area = 0.5 * float(cross.sum())
    if abs(area) < 1e-12:
        raise ValueError("polygon has zero area")
    centroid = ((v + w) * cross[:, None]).sum(axis=0) / (6.0 * area)
    return area, centroid


def polygon_second_moments(vertices: np.ndarray) -> tuple[float, float, float]:
    """Area moments (∫x² dA, ∫y² dA, ∫xy dA) of a CCW polygon about the frame origin."""
    v = np.asarray(vertices, dtype=float)
    w = np.roll(v, -1, axis=0)
    x0, y0, x1, y1 = v[:, 0], v[:, 1], w[:, 0], w[:, 1]
    cross = x0 * y1 - x1 * y0
    ixx = float((cross * (x0**2 + x0 * x1 + x1**2)).sum()) / 12.0
    iyy = float((cross * (y0**2 + y0 * y1 + y1**2)).sum()) / 12.0
    ixy = float((cross * (x0 * y1 + 2 * x0 * y0 + 2 * x1 * y1 + x1 * y0)).sum()) / 24.0
    return ixx, iyy, ixy


def face_normals(polygon: np.ndarray) -> np.ndarray:
    """(n, 2) inward unit normals of the edges of a CCW convex polygon (edge i: i -> i+1)."""
    edges = np.roll(polygon, -1, axis=0) - polygon
    normals = np.column_stack([-edges[:, 1], edges[:, 0]])
    return normals / np.linalg.norm(normals, axis=1, keepdims=True)


def depths_inside(polygon: np.ndarray, points) -> np.ndarray:
    """(K,) how deep each of ``points`` (K, 2) lies inside the CCW convex ``polygon``: the
    distance to the nearest edge's line, negative outside."""
    region = np.asarray(polygon, dtype=float)
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    return np.min(np.einsum("kij,ij->ki", points[:, None, :] - region[None, :, :],
                            face_normals(region)), axis=1)


def edge_distances(polygon: np.ndarray, point: np.ndarray) -> np.ndarray:
    """Distances from ``point`` (2,) or points (..., 2) to the polygon's n edges (edge i:
    vertex i -> i+1): shape (n,) or (..., n)."""
    a = np.asarray(polygon, dtype=float)
    rel = np.asarray(point, dtype=float)[..., None, :] - a  # (..., n, 2)
    edges = np.concatenate([a[1:], a[:1]]) - a
    t = np.einsum("...ij,ij->...i", rel, edges) / np.einsum("ij,ij->i", edges, edges)
    return np.linalg.norm(rel - np.clip(t, 0.0, 1.0)[..., None] * edges, axis=-1)


def inward_normal(polygon: np.ndarray, point: np.ndarray) -> np.ndarray:
    """Inward unit normal of the CCW convex polygon's edge nearest to ``point``."""
    return face_normals(polygon)[int(np.argmin(edge_distances(polygon, point)))]


def point_in_polygon(point: np.ndarray, polygon: np.ndarray) -> bool:
    """True when ``point`` is strictly inside the convex CCW polygon."""
    n = len(polygon)
    for i in range(n):
        edge = polygon[(i + 1) % n] - polygon[i]
        rel = np.asarray(point) - polygon[i]
        if edge[0] * rel[1] - edge[1] * rel[0] <= 0:
            return False
    return True


def polygon_contains(vertices: np.ndarray, points: np.ndarray) -> np.ndarray:
    """True for each point inside (or on) the CCW convex polygon ``vertices``."""
    inside = np.ones(len(points), dtype=bool)
    n = len(vertices)
    for i in range(n):
        a, b = vertices[i], vertices[(i + 1) % n]
        edge = b - a
        rel = points - a
        inside &= edge[0] * rel[:, 1] - edge[1] * rel[:, 0] >= -1e-12
    return inside


def segment_hits_polygon(a: np.ndarray, b: np.ndarray, polygon: np.ndarray) -> bool:
    """True when the open segment a-b passes through the interior of the convex CCW polygon.

    Cyrus-Beck clipping: touching the boundary (grazing an edge or a vertex) is not a hit.
    """
    a = np.asarray(a, dtype=float)
    d = np.asarray(b, dtype=float) - a
    t_in, t_out = 0.0, 1.0
    n = len(polygon)
    for i in range(n):
        p0, p1 = polygon[i], polygon[(i + 1) % n]
        edge = p1 - p0
        normal = np.array([edge[1], -edge[0]])  # outward for CCW
        num = float(normal @ (a - p0))
        den = float(normal @ d)
        if abs(den) < 1e-15:
            if num >= -1e-12:
                return False  # parallel and outside (or on) this edge
            continue
        t = -num / den
        if den < 0:
            t_in = max(t_in, t)
        else:
            t_out = min(t_out, t)
        if t_in >= t_out - 1e-9:
            return False
    return True


def inflate_polygon(polygon: np.ndarray, distance: float) -> np.ndarray:
    """A convex CCW polygon grown outwards by ``distance``.

    Each vertex moves out along the bisector far enough that every edge moves by at least
    ``distance`` (corners are cut no closer than ``distance``), so the result contains the
    Minkowski sum of the polygon and a disc of that radius.
    """
    polygon = np.ascontiguousarray(polygon, dtype=float)
    return _inflated(polygon.tobytes(), polygon.shape, float(distance))


@functools.lru_cache(maxsize=256)
def _inflated(data: bytes, shape: tuple, distance: float) -> np.ndarray:
    """inflate_polygon of the polygon with these bytes, computed once: the adapters grow
    the same footprint by the same margins every frame. Read-only, as it is shared."""
    polygon = np.frombuffer(data, dtype=float).reshape(shape)
    n = len(polygon)
    out = np.empty_like(polygon)
    for i in range(n):
        prev_edge = polygon[i] - polygon[i - 1]
        next_edge = polygon[(i + 1) % n] - polygon[i]
        n1 = np.array([prev_edge[1], -prev_edge[0]]) / np.linalg.norm(prev_edge)
        n2 = np.array([next_edge[1], -next_edge[0]]) / np.linalg.norm(next_edge)
        bisector = n1 + n2
        bisector /= np.linalg.norm(bisector)
        out[i] = polygon[i] + bisector * distance / max(float(bisector @ n1), 0.2)
    out.flags.writeable = False
    return out


def clip_convex(subject: np.ndarray, clip: np.ndarray) -> np.ndarray:
    """The intersection of two convex CCW polygons (Sutherland-Hodgman): (M, 2), CCW, empty
    (0, 2) when they do not overlap."""
    out = np.asarray(subject, dtype=float)
    clip = np.asarray(clip, dtype=float)
    for i in range(len(clip)):
        a, b = clip[i], clip[(i + 1) % len(clip)]
        if len(out) == 0:
            break
        side = _cross(b - a, out - a)  # >= 0: inside (left of a -> b)
        kept = []
        for j in range(len(out)):
            p, q = out[j], out[(j + 1) % len(out)]
            sp, sq = side[j], side[(j + 1) % len(out)]
            if sp >= 0:
                kept.append(p)
            if (sp >= 0) != (sq >= 0):
                kept.append(p + (q - p) * (sp / (sp - sq)))
        out = np.array(kept).reshape(-1, 2)
    return out


def image_workspace(image_size, margin_px: float, given_px=()) -> np.ndarray:
    """The region of the image the object and the pushers' markers stay in, CCW in the image
    frame (x = u, y = -v): the image frame less ``margin_px``, clipped to ``given_px`` (a
    convex pixel polygon, e.g. the table top's corners) when one is given. Raises ValueError
    when the polygon does not overlap the image."""
    w, h = image_size
    m = float(margin_px)
    frame = np.array([[m, -(h - m)], [w - m, -(h - m)], [w - m, -m], [m, -m]], dtype=float)
    region = convex_polygon(frame)
    if len(given_px):
        given = np.asarray(given_px, dtype=float)
        region = clip_convex(convex_polygon(np.column_stack([given[:, 0], -given[:, 1]])),
                             region)
        if len(region) < 3:
            raise ValueError("controller.workspace_px: the polygon does not overlap the image")
    return region
