"""Image features from ArUco marker corners: the one code path of every feature source.

Two steps, kept apart so that rendered and projected mode share the second one:

1. :func:`detect_markers` (rendered mode) finds the ArUco markers of an RGB image and returns
   their corners in *pixels* (u right, v down; the centre of pixel (row i, column j) is at
   (u, v) = (j, i), OpenCV's and Drake's ``CameraInfo`` convention), in OpenCV's corner order.
   In projected mode :func:`pushviz_drake.perception.projected.project_corners` produces the
   same dictionary by exact pinhole projection.
2. :func:`features_from_corners` turns such a dictionary into :class:`ImageFeatures` in the
   right-handed image frame (x = u right, y = -v up, pixels), using only the markers' known
   layout in their bodies' own frames (object geometry, not camera calibration).

The object's features come from one homography ``H`` (object top-face metres -> image-frame
pixels) fitted by least squares to all corners of the detected object markers. At least
``ExtractionConfig.min_object_markers`` (default 2) markers are required: with a single marker
the four corners determine ``H`` exactly, leaving no redundancy to check it against, and the
extrapolation from one small square to the whole footprint amplifies corner noise; set the
minimum to 1 to accept it anyway. While more than the minimum remain, the marker that fits
worst is dropped and ``H`` refitted as long as its own RMS corner error exceeds
``ExtractionConfig.marker_outlier_px`` (1 px) or the total one exceeds
``ExtractionConfig.max_reprojection_error_px`` (2 px): a partly occluded or mis-refined
marker. (Clean fits on rendered 1280 x 960 and 640 x 480 frames: total RMS <= 0.4 px, worst
marker <= 0.7 px.) The fit is rejected (``valid`` False) when the total RMS still exceeds
``max_reprojection_error_px``, or when ``H`` does not keep the orientation of the footprint or
sends part of it through the horizon: with a camera above the table the plane-to-image map
always keeps orientation in the y-up image frame.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import lru_cache

import cv2
import numpy as np

from pushviz_drake.core.homography import apply_homography
from pushviz_drake.core.polygon import signed_area
from pushviz_drake.perception.features import ImageFeatures, PusherFeatures
from pushviz_drake.perception.homography_fit import (
    fit_homographies,
    fit_homography,
    keeps_orientation,
    squared_distances,
)
from pushviz_drake.perception.markers import ARUCO_DICTIONARY, MarkerLayout

#: cv2.aruco corner refinement methods by name ("edges" adds :func:`refine_marker_edges` to
#: "contour").
REFINEMENT_METHODS = {
    "none": cv2.aruco.CORNER_REFINE_NONE,
    "subpix": cv2.aruco.CORNER_REFINE_SUBPIX,
    "contour": cv2.aruco.CORNER_REFINE_CONTOUR,
    "apriltag": cv2.aruco.CORNER_REFINE_APRILTAG,
    "edges": cv2.aruco.CORNER_REFINE_CONTOUR,
}


@dataclass(frozen=True)
class ExtractionConfig:
    """Acceptance thresholds of :func:`features_from_corners`."""

    #: Fewest object markers whose corners fit the object homography (1 allows a single one).
    min_object_markers: int = 2
    #: Largest accepted RMS reprojection error of the object's marker corners (px).
    max_reprojection_error_px: float = 2.0
    #: While more than ``min_object_markers`` remain, a marker whose own corners miss the fit
    #: by more than this RMS (px) is dropped and the fit repeated.
    marker_outlier_px: float = 1.0
    #: Smallest accepted image area of one marker (px^2); smaller quads are ignored as noise.
    min_marker_area_px2: float = 16.0


DEFAULT_CONFIG = ExtractionConfig()


class MarkerDetector:
    """An ``cv2.aruco.ArucoDetector`` for the project's dictionary, built once and reused.

    ``refinement`` picks the sub-pixel corner refinement (see :data:`REFINEMENT_METHODS`).
    The default ``"edges"`` runs ArUco's ``CORNER_REFINE_CONTOUR`` (robust starting corners)
    and then :func:`refine_marker_edges`, which fits a straight line to each of the marker's
    four outer edges and intersects them. ``refinement_window`` is ``cornerSubPix``'s half
    window (px) for ``"subpix"`` (OpenCV caps it further at 0.3 module).

    Measured corner errors, RMS / max (px), 1280 x 960:

    - supersampled synthetic warps (``tests/perception/test_extract.py``): none 0.77 / 1.95,
      subpix (w 5) 0.47 / 3.1, subpix (w 3) 0.24 / 0.62, contour 0.78 / 1.54, apriltag
      0.63 / 1.17 (+0.5 px biased: AprilTag's pixel-corner convention), edges 0.04 / 0.19;
    - Drake VTK renders, fx != fy camera | 20-degree oblique camera: none 0.84 / 1.99 |
      1.13 / 3.45, subpix (w 3) 0.49 / 0.87 | 1.09 / 4.53, contour 0.74 / 1.28 | 0.98 / 2.02,
      edges 0.18 / 0.48 | 0.31 / 0.98 (mostly the pusher textures' rounding, see
      ``render_texture``; object markers alone: 0.02 px RMS on the first camera).

    ``cornerSubPix`` locates an "L" (not an "X") junction with a bias along its diagonal and
    is pulled by neighbouring edges at oblique views; the line fits average over whole edges.
    """

    def __init__(
        self,
        *,
        dictionary: str = ARUCO_DICTIONARY,
        refinement: str = "edges",
        refinement_window: int = 3,
        refinement_max_iterations: int = 50,
        refinement_min_accuracy: float = 0.01,
    ) -> None:
        if refinement not in REFINEMENT_METHODS:
            raise ValueError(f"refinement must be one of {sorted(REFINEMENT_METHODS)}")
        params = cv2.aruco.DetectorParameters()
        params.cornerRefinementMethod = REFINEMENT_METHODS[refinement]
        params.cornerRefinementWinSize = int(refinement_window)
        params.cornerRefinementMaxIterations = int(refinement_max_iterations)
        params.cornerRefinementMinAccuracy = float(refinement_min_accuracy)
        self._dictionary = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, dictionary))
        self._detector = cv2.aruco.ArucoDetector(self._dictionary, params)
        self._edges = refinement == "edges"

    def detect(self, rgb: np.ndarray) -> dict[int, np.ndarray]:
        """Marker id -> (4, 2) pixel corners (u, v), OpenCV order, of one image.

        ``rgb`` is an (H, W, 3) RGB or (H, W, 4) RGBA (Drake's ``ImageRgba8U.data``) or (H, W)
        grey image, uint8 (other dtypes are clipped to [0, 255]). When an id is found more
        than once, the largest quad is kept. Never raises on image content: an image without
        markers gives an empty dict.
        """
        grey = _to_grey(rgb)
        corners, ids, _ = self._detector.detectMarkers(grey)
        found: dict[int, np.ndarray] = {}
        if ids is None:
            return found
        for quad, marker_id in zip(corners, ids.reshape(-1), strict=True):
            quad = np.asarray(quad, dtype=float).reshape(4, 2)
            key = int(marker_id)
            if key not in found or abs(signed_area(quad)) > abs(signed_area(found[key])):
                found[key] = quad
        if self._edges and found:
            keys = list(found)
            refined = refine_marker_edges(grey.astype(np.float32), np.stack(list(found.values())))
            found = dict(zip(keys, refined, strict=True))
        return found


#: :func:`refine_marker_edges` tuning: profile half-length (marker modules), sample spacing
#: along the normal (px), fraction of each edge skipped at either end, most profiles per edge,
#: and how far (px) a corner may move before the refinement is distrusted.
EDGE_PROFILE_MODULES = 0.8
EDGE_PROFILE_STEP_PX = 0.5
EDGE_END_FRACTION = 0.12
EDGE_MAX_PROFILES = 60
EDGE_MAX_SHIFT_PX = 6.0


def refine_marker_edges(
    grey: np.ndarray, quads: np.ndarray, *, iterations: int = 2, min_contrast: float = 10.0
) -> np.ndarray:
    """Sub-pixel corners of markers by fitting straight lines to their four outer edges.

    ``grey``: (H, W) image (float32 preferred), pixel centres at integer coordinates.
    ``quads``: (M, 4, 2) or (4, 2) pixel corners in OpenCV order (from ArUco). Returns the
    refined corners in the same shape.

    For each edge, intensity profiles are sampled (bilinear) along the outward normal at up
    to one point per pixel of edge length (at most ``EDGE_MAX_PROFILES``), skipping
    ``EDGE_END_FRACTION`` at both ends. A
    profile spans +-``EDGE_PROFILE_MODULES`` marker modules (a module is a sixth of the
    marker's extent across that edge), so it stays in the black border inside and in the
    white quiet zone outside even when the quiet zone is less than a module wide, as between
    neighbouring object markers. The edge point is where the profile first rises through the
    mean of its darkest inside and brightest outside values (linear interpolation), which is
    unbiased for any symmetric blur. Profiles with too little contrast (below
    ``min_contrast`` grey levels or half the edge's median contrast: occlusion, glare) are
    dropped, a total-least-squares line is fitted, points beyond 3 robust sigmas are
    rejected and the line refitted; adjacent lines are intersected. Edges are straight under
    a pinhole camera, so the fit averages over the whole edge instead of a corner window.
    A marker keeps its input corners when an edge has fewer than 4 usable profiles or a
    corner would move by more than ``EDGE_MAX_SHIFT_PX``.
    """
    grey = np.asarray(grey, dtype=np.float32)
    quads = np.asarray(quads, dtype=float)
    single = quads.ndim == 2
    original = quads.reshape(-1, 4, 2)
    quad = original
    ok = np.ones(len(quad), dtype=bool)
    for _ in range(iterations):
        start = quad
        end = np.roll(quad, -1, axis=1)
        length = np.linalg.norm(end - start, axis=2)  # (M, 4)
        ok &= np.all(length >= 4.0, axis=1)
        tangent = (end - start) / np.maximum(length, 1e-9)[..., None]
        normal = np.stack([tangent[..., 1], -tangent[..., 0]], axis=-1)  # outward, OpenCV order
        opposite = 0.5 * (np.roll(quad, -2, axis=1) + np.roll(quad, -3, axis=1))
        module = np.abs(np.sum((opposite - start) * normal, axis=2)) / 6.0
        half = np.clip(EDGE_PROFILE_MODULES * module, 1.5, 8.0)  # (M, 4) px
        unit = np.linspace(-1.0, 1.0, 2 * int(np.ceil(half.max() / EDGE_PROFILE_STEP_PX)) + 1)
        inside_half = unit <= 0.0
        count = int(np.clip(length.max(), 8, EDGE_MAX_PROFILES))
        along = np.linspace(EDGE_END_FRACTION, 1.0 - EDGE_END_FRACTION, count)
        base = start[:, :, None, :] + along[None, None, :, None] * (end - start)[:, :, None, :]
        offsets = half[..., None] * unit  # (M, 4, k)
        x = base[..., None, 0] + offsets[:, :, None, :] * normal[:, :, None, None, 0]
        y = base[..., None, 1] + offsets[:, :, None, :] * normal[:, :, None, None, 1]
        profile = cv2.remap(
            grey,
            x.reshape(-1, len(unit)).astype(np.float32),
            y.reshape(-1, len(unit)).astype(np.float32),
            cv2.INTER_LINEAR,
            borderMode=cv2.BORDER_REPLICATE,
        ).reshape(x.shape)  # (M, 4, m, k)
        inside = profile[..., inside_half].min(axis=-1)
        outside = profile[..., ~inside_half].max(axis=-1)
        contrast = outside - inside
        level = 0.5 * (inside + outside)
        first = np.argmax(profile >= level[..., None], axis=-1)
        i = np.clip(first, 1, len(unit) - 1)[..., None]
        v0 = np.take_along_axis(profile, i - 1, axis=-1)[..., 0]
        v1 = np.take_along_axis(profile, i, axis=-1)[..., 0]
        rising = v1 > v0
        fraction = (level - v0) / np.where(rising, v1 - v0, 1.0)
        step = (offsets[..., 1] - offsets[..., 0])[..., None]
        shift = unit[i[..., 0] - 1] * half[..., None] + fraction * step  # (M, 4, m) px
        usable = (
            (first > 0)
            & rising
            & (contrast > min_contrast)
            & (contrast > 0.5 * np.median(contrast, axis=-1, keepdims=True))
        )
        points = base + shift[..., None] * normal[:, :, None, :]  # (M, 4, m, 2)
        line = _fit_lines(points, usable)
        residual = np.abs(np.sum(points * line[..., None, :2], axis=-1) + line[..., None, 2])
        with warnings.catch_warnings():  # an edge without usable profiles: NaN, handled below
            warnings.simplefilter("ignore", RuntimeWarning)
            robust = 1.4826 * np.nanmedian(np.where(usable, residual, np.nan), axis=-1)
        usable &= residual <= np.maximum(3.0 * np.nan_to_num(robust), 0.05)[..., None]
        ok &= np.all(usable.sum(axis=-1) >= 4, axis=1)
        line = _fit_lines(points, usable)
        corner = np.cross(np.roll(line, 1, axis=1), line)  # edge (k - 1, k) meets (k, k + 1)
        with np.errstate(divide="ignore", invalid="ignore"):
            refined = corner[..., :2] / corner[..., 2:]
        ok &= np.all(np.abs(corner[..., 2]) > 1e-12, axis=1)
        ok &= np.all(np.isfinite(refined), axis=(1, 2))
        ok &= np.all(np.linalg.norm(refined - original, axis=2) <= EDGE_MAX_SHIFT_PX, axis=1)
        quad = np.where(ok[:, None, None], np.nan_to_num(refined), original)
    return quad[0] if single else quad


def _fit_lines(points: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """Homogeneous lines (a, b, c), a^2 + b^2 = 1: weighted total least squares.

    ``points``: (..., m, 2); ``weights``: (..., m) (0/1 masks). Returns (..., 3).
    """
    w = weights.astype(float)
    total = np.maximum(w.sum(axis=-1), 1e-12)
    centre = np.sum(w[..., None] * points, axis=-2) / total[..., None]
    d = (points - centre[..., None, :]) * np.sqrt(w)[..., None]
    scatter = np.einsum("...mi,...mj->...ij", d, d)
    _, vectors = np.linalg.eigh(scatter)  # ascending: the normal has the smaller eigenvalue
    normal = vectors[..., :, 0]
    return np.concatenate([normal, -np.sum(normal * centre, axis=-1, keepdims=True)], axis=-1)


def _to_grey(image: np.ndarray) -> np.ndarray:
    """uint8 (H, W) grey image from an RGB, RGBA or grey array (or a Drake Image)."""
    if not isinstance(image, np.ndarray) and hasattr(image, "data"):
        image = image.data
    image = np.asarray(image)
    if image.dtype != np.uint8:
        image = np.clip(image, 0, 255).astype(np.uint8)
    if image.ndim == 3 and image.shape[2] == 1:
        image = image[:, :, 0]
    if image.ndim == 2:
        return np.ascontiguousarray(image)
    if image.ndim == 3 and image.shape[2] == 3:
        return cv2.cvtColor(np.ascontiguousarray(image), cv2.COLOR_RGB2GRAY)
    if image.ndim == 3 and image.shape[2] == 4:
        return cv2.cvtColor(np.ascontiguousarray(image), cv2.COLOR_RGBA2GRAY)
    raise ValueError(f"expected an (H, W), (H, W, 3) or (H, W, 4) image, got {image.shape}")


def _marker_areas(quads_img: np.ndarray) -> np.ndarray:
    """Image areas (px^2) of the (M, 4, 2) markers' image-frame corners; negative when
    mirrored (the shoelace formula of ``core.polygon.signed_area`` for all quads at once).

    OpenCV's corner order runs clockwise in the marker's own y-up frame, so a marker seen
    from above is clockwise in the y-up image frame too.
    """
    x, y = quads_img[..., 0], quads_img[..., 1]
    following = [1, 2, 3, 0]
    return -0.5 * (
        np.add.reduce(x * y[:, following], axis=1) - np.add.reduce(x[:, following] * y, axis=1)
    )


_DEFAULT_DETECTOR: MarkerDetector | None = None


def detect_markers(
    rgb: np.ndarray, *, detector: MarkerDetector | None = None
) -> dict[int, np.ndarray]:
    """Marker id -> (4, 2) pixel corners (u, v) of ``rgb`` (see :meth:`MarkerDetector.detect`).

    Uses ``detector`` or a module-wide default one built on first use.
    """
    global _DEFAULT_DETECTOR
    if detector is None:
        if _DEFAULT_DETECTOR is None:
            _DEFAULT_DETECTOR = MarkerDetector()
        detector = _DEFAULT_DETECTOR
    return detector.detect(rgb)


def _rms(squared: np.ndarray) -> float:
    """RMS of distances from their squares (:func:`squared_distances`)."""
    return float(np.sqrt(np.add.reduce(squared) / len(squared)))  # np.mean's arithmetic


@lru_cache(maxsize=64)
def _layout_corners(layout: MarkerLayout) -> dict[int, np.ndarray]:
    """``layout.corners_by_id()``, computed once per layout (the arrays are read-only)."""
    corners = layout.corners_by_id()
    for quad in corners.values():
        quad.setflags(write=False)
    return corners


def _pusher_features(
    quads: list[np.ndarray | None], layouts: Sequence[MarkerLayout]
) -> tuple[PusherFeatures, ...]:
    """Features of each pusher from its marker's image-frame corners (None: not seen, or
    too small), the homographies of all pushers fitted together."""
    seen = [k for k, quad in enumerate(quads) if quad is not None]
    features = [PusherFeatures() for _ in quads]
    if not seen:
        return tuple(features)
    body = np.array([_layout_corners(layouts[k])[layouts[k].markers[0].marker_id] for k in seen])
    fits = fit_homographies(body, np.array([quads[k] for k in seen]))
    fitted = [j for j, H in enumerate(fits) if H is not None]
    if not fitted:
        return tuple(features)
    H = np.array([fits[j] for j in fitted])
    keeps = keeps_orientation(H, body[fitted])
    # The marker centre (the body origin) and the forward axis (body +x) mapped through H:
    # apply_homography and map_direction at the origin, for all pushers at once.
    den = H[:, 2, 2:3]
    position = H[:, :2, 2] / den
    forward = (H[:, :2, 0] * den - H[:, :2, 2] * H[:, 2, 0:1]) / den**2
    heading = forward / np.sqrt(np.add.reduce(forward**2, axis=1))[:, None]
    for j, k in enumerate(seen[i] for i in fitted):
        if keeps[j]:
            features[k] = PusherFeatures(valid=True, position=position[j], heading=heading[j])
    return tuple(features)


def features_from_corners(
    corners_px: Mapping[int, np.ndarray],
    *,
    object_layout: MarkerLayout,
    footprint: np.ndarray,
    pusher_layouts: Sequence[MarkerLayout],
    config: ExtractionConfig = DEFAULT_CONFIG,
) -> ImageFeatures:
    """ImageFeatures (image frame, px) from marker corners in pixels.

    Args:
        corners_px: marker id -> (4, 2) (or (1, 4, 2)) pixel corners (u, v), OpenCV order, as
            returned by :func:`detect_markers` or ``project_corners``. Unknown ids are ignored.
        object_layout: the object's markers in its body frame O (m).
        footprint: (N, 2) footprint polygon in O (m), CCW; its image is the contour.
        pusher_layouts: (left, right) pusher layouts, one marker each, in each pusher's frame.
        config: acceptance thresholds.

    Returns:
        ImageFeatures. When the object fit is rejected, ``valid`` is False and the object
        fields keep their defaults except ``num_object_markers`` (markers used in the last
        fit attempt: detected ones minus dropped outliers) and ``reprojection_error`` (px, NaN
        when no fit was possible). Pusher features are independent of the object's validity.
        Never raises on the content of ``corners_px``.
    """
    kept_px = {}
    for marker_id, quad in corners_px.items():
        quad = np.asarray(quad, dtype=float).reshape(-1, 2)
        if quad.shape == (4, 2):
            kept_px[int(marker_id)] = quad
    if kept_px:
        stacked = np.array(list(kept_px.values()))
        finite = np.isfinite(stacked).all(axis=(1, 2))
        if not finite.all():
            kept_px = {i: q for (i, q), ok in zip(kept_px.items(), finite, strict=True) if ok}
            stacked = stacked[finite]
        # pixel_to_image for all quads at once: (x, y) = (u, -v).
        stacked_img = stacked * np.array([1.0, -1.0])
        corners_img = dict(zip(kept_px, stacked_img, strict=True))
        # Large enough to use; the area check also rejects mirrored quads.
        large = {
            i for i, area in zip(kept_px, _marker_areas(stacked_img), strict=True)
            if area >= config.min_marker_area_px2
        }
    else:
        corners_img, large = {}, set()

    # One entry per layout; without layouts, ImageFeatures' default (two invalid pushers).
    pushers = _pusher_features(
        [
            corners_img[i] if (i := layout.markers[0].marker_id) in large else None
            for layout in pusher_layouts
        ],
        pusher_layouts,
    ) or ImageFeatures().pushers

    body_by_id = _layout_corners(object_layout)
    used = [i for i in body_by_id if i in large]
    footprint = np.asarray(footprint, dtype=float)
    error = float("nan")
    while len(used) >= max(1, config.min_object_markers):
        body = np.vstack([body_by_id[i] for i in used])
        image = np.vstack([corners_img[i] for i in used])
        H = fit_homography(body, image)
        if H is None:
            break
        squared = squared_distances(H, body, image)
        error = _rms(squared)
        # Per marker: its four rows (each row of the mapping is computed on its own).
        per_marker = [_rms(squared[4 * k : 4 * k + 4]) for k in range(len(used))]
        worst = int(np.argmax(per_marker))
        if len(used) > config.min_object_markers and (
            per_marker[worst] > config.marker_outlier_px or error > config.max_reprojection_error_px
        ):
            used.pop(worst)  # a partly occluded or mis-refined marker: drop it and refit
            continue
        if error > config.max_reprojection_error_px:
            break
        if not keeps_orientation(H[None], np.vstack([footprint, body])[None])[0]:
            break
        return ImageFeatures(
            valid=True,
            object_homography=H,
            centre=apply_homography(H, np.zeros(2)),
            contour=apply_homography(H, footprint),
            pushers=pushers,
            num_object_markers=len(used),
            reprojection_error=error,
            marker_corners=kept_px,
        )
    return ImageFeatures(
        valid=False, pushers=pushers, num_object_markers=len(used), reprojection_error=error,
        marker_corners=kept_px,
    )


def extract_features(
    rgb: np.ndarray,
    *,
    detector: MarkerDetector | None = None,
    object_layout: MarkerLayout,
    footprint: np.ndarray,
    pusher_layouts: Sequence[MarkerLayout],
    config: ExtractionConfig = DEFAULT_CONFIG,
) -> ImageFeatures:
    """:func:`detect_markers` then :func:`features_from_corners` on one RGB(A) image."""
    corners = detect_markers(rgb, detector=detector)
    return features_from_corners(
        corners,
        object_layout=object_layout,
        footprint=footprint,
        pusher_layouts=pusher_layouts,
        config=config,
    )
