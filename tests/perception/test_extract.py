"""ArUco extraction on synthetic images with known ground truth.

Each image is made by warping the project's own marker textures (``render_texture``) through
known plane-to-image homographies of a synthetic pinhole camera (several yaws up to 180 deg,
fx != fy, off-centre principal points, strongly oblique views), so the true image of every
body point is known exactly. Pixel convention: the centre of pixel (row i, column j) is
(u, v) = (j, i), in both OpenCV's warp and detector; the images are rendered at 2x and
box-filtered down (``INTER_AREA``) like a sensor integrating over each pixel.
"""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from pushviz_drake.core.angles import pixel_to_image
from pushviz_drake.core.homography import apply_homography, map_direction
from pushviz_drake.perception.extract import (
    ExtractionConfig,
    MarkerDetector,
    detect_markers,
    extract_features,
    features_from_corners,
    refine_marker_edges,
)
from pushviz_drake.perception.markers import (
    PUSHER_MARKER_IDS,
    object_marker_layout,
    pusher_marker_layout,
    render_texture,
)

WIDTH, HEIGHT = 1280, 960
#: Acceptance tolerances (the issue's: < 1 px centre, < 1 deg heading at 1280 x 960).
CENTRE_TOLERANCE_PX = 1.0
HEADING_TOLERANCE_DEG = 1.0
#: The contour is extrapolated from the markers to the footprint corners: looser.
CONTOUR_TOLERANCE_PX = 2.0
#: Marker corners after edge refinement on these (antialiased) images.
CORNER_TOLERANCE_PX = 0.25

BOX_FOOTPRINT = np.array([[-0.4, -0.2], [0.4, -0.2], [0.4, 0.2], [-0.4, 0.2]])
BOX_HEIGHT = 0.07
PUSHER_RADIUS = 0.065
PUSHER_HEIGHT = 0.07
OBJECT_LAYOUT = object_marker_layout(BOX_FOOTPRINT)
PUSHER_LAYOUTS = (pusher_marker_layout(0, PUSHER_RADIUS), pusher_marker_layout(1, PUSHER_RADIUS))
# Texture resolutions at which render_texture's rounding to whole texels is exact for these
# layouts (box: 1500 px/m, pusher: 1600 px/m), so the drawn markers sit where the layout says.
OBJECT_PPM = 1500.0
PUSHER_PPM = 1600.0
GREY = 128
SUPERSAMPLE = 2


def look_at_camera(position, target, *, fx, fy, cx, cy, roll_deg=0.0):
    """(K, R_CW, t_C) of a pinhole at ``position`` looking at ``target`` (x right, y down)."""
    position = np.asarray(position, dtype=float)
    z = np.asarray(target, dtype=float) - position
    z /= np.linalg.norm(z)
    x = np.cross(z, [0.0, 0.0, 1.0])
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    c, s = np.cos(np.radians(roll_deg)), np.sin(np.radians(roll_deg))
    x, y = c * x + s * y, -s * x + c * y
    R_CW = np.vstack([x, y, z])
    K = np.array([[fx, 0.0, cx], [0.0, fy, cy], [0.0, 0.0, 1.0]])
    return K, R_CW, -R_CW @ position


def plane_homography(camera, pose, height):
    """Body-frame (x, y) at z = ``height`` of a body at planar ``pose`` -> pixels (u, v)."""
    K, R_CW, t_C = camera
    px, py, yaw = pose
    c, s = np.cos(yaw), np.sin(yaw)
    rot = np.array([[c, -s], [s, c], [0.0, 0.0]])
    H = K @ np.column_stack([R_CW @ rot, R_CW @ np.array([px, py, height]) + t_C])
    return H / H[2, 2]


def texel_to_body(layout, texture):
    """3 x 3 map from texture pixel coordinates (col, row; centres at integers) to body (m)."""
    (x0, y0), (x1, y1) = layout.bbox_min, layout.bbox_max
    sx = (x1 - x0) / texture.shape[1]
    sy = (y1 - y0) / texture.shape[0]
    return np.array([[sx, 0.0, x0 + 0.5 * sx], [0.0, -sy, y1 - 0.5 * sy], [0.0, 0.0, 1.0]])


def paste(canvas, texture, M):
    """Warp ``texture`` into ``canvas`` (both supersampled) by texel -> canvas pixel map M."""
    size = (canvas.shape[1], canvas.shape[0])
    warped = cv2.warpPerspective(texture, M, size, flags=cv2.INTER_LINEAR)
    mask = cv2.warpPerspective(
        np.ones(texture.shape[:2], np.float32), M, size, flags=cv2.INTER_LINEAR
    )[..., None]
    canvas[:] = mask * warped + (1.0 - mask) * canvas


def synthetic_image(camera, object_pose, pusher_poses=(), *, occlude=(), size=(WIDTH, HEIGHT)):
    """RGB uint8 image of the box (and pushers) plus the true pixel homographies used."""
    width, height = size
    k = SUPERSAMPLE
    # Output pixel centre u maps to supersampled coordinate k u + (k - 1) / 2.
    S = np.array([[k, 0.0, 0.5 * (k - 1)], [0.0, k, 0.5 * (k - 1)], [0.0, 0.0, 1.0]])
    canvas = np.full((height * k, width * k, 3), GREY, np.float32)
    texture = render_texture(OBJECT_LAYOUT, pixels_per_metre=OBJECT_PPM).astype(np.float32)
    H_object = plane_homography(camera, object_pose, BOX_HEIGHT)
    paste(canvas, texture, S @ H_object @ texel_to_body(OBJECT_LAYOUT, texture))
    for marker_id in occlude:
        marker = OBJECT_LAYOUT.corners_by_id()[marker_id]
        quad = apply_homography(S @ H_object, marker)
        cv2.fillConvexPoly(canvas, np.round(quad).astype(np.int32), (0, 0, 0))
    H_pushers = []
    for layout, pose in zip(PUSHER_LAYOUTS, pusher_poses, strict=False):
        texture = render_texture(layout, pixels_per_metre=PUSHER_PPM).astype(np.float32)
        H = plane_homography(camera, pose, PUSHER_HEIGHT)
        paste(canvas, texture, S @ H @ texel_to_body(layout, texture))
        H_pushers.append(H)
    image = cv2.resize(canvas, (width, height), interpolation=cv2.INTER_AREA)
    return np.clip(np.round(image), 0, 255).astype(np.uint8), H_object, H_pushers


def true_centre(H_px):
    """Image-frame (x right, y up) image of body point (0, 0) under pixel homography H_px."""
    return pixel_to_image(apply_homography(H_px, np.zeros(2)))


def true_heading(H_px):
    """Image-frame unit direction of body +x at the origin under pixel homography H_px."""
    flip = np.diag([1.0, -1.0, 1.0])
    return map_direction(flip @ H_px, np.zeros(2), np.array([1.0, 0.0]))


def heading_error_deg(a, b):
    return abs(np.degrees(np.arctan2(a[0] * b[1] - a[1] * b[0], a @ b)))


# Cameras: (position, target, fx, fy, cx, cy, roll).
CAMERAS = {
    "overhead_anisotropic": look_at_camera(
        [0.1, -0.3, 1.6], [0.0, 0.0, 0.0], fx=900.0, fy=1150.0, cx=700.0, cy=430.0
    ),
    "oblique": look_at_camera(
        [0.0, -1.4, 0.8], [0.0, 0.0, 0.0], fx=1100.0, fy=1100.0, cx=640.0, cy=480.0
    ),
    "rolled_side": look_at_camera(
        [1.1, -0.6, 1.0], [0.0, 0.1, 0.0], fx=1000.0, fy=820.0, cx=610.0, cy=520.0, roll_deg=35.0
    ),
}
YAWS_DEG = (0.0, 35.0, 90.0, 140.0, 180.0)
PUSHER_POSES = ((-0.3, -0.45, np.radians(70.0)), (0.35, -0.4, np.radians(125.0)))


@pytest.fixture(scope="module")
def detector():
    return MarkerDetector()


def _features(image, detector):
    return extract_features(
        image,
        detector=detector,
        object_layout=OBJECT_LAYOUT,
        footprint=BOX_FOOTPRINT,
        pusher_layouts=PUSHER_LAYOUTS,
    )


@pytest.mark.parametrize("camera_name", sorted(CAMERAS))
@pytest.mark.parametrize("yaw_deg", YAWS_DEG)
def test_centre_and_pusher_headings(camera_name, yaw_deg, detector):
    camera = CAMERAS[camera_name]
    pose = (0.05, 0.1, np.radians(yaw_deg))
    image, H_object, H_pushers = synthetic_image(camera, pose, PUSHER_POSES)

    corners = detector.detect(image)
    assert set(OBJECT_LAYOUT.ids()) | set(PUSHER_MARKER_IDS) == set(corners)

    features = _features(image, detector)
    assert features.valid
    assert features.num_object_markers == len(OBJECT_LAYOUT.markers)
    assert np.linalg.norm(features.centre - true_centre(H_object)) < CENTRE_TOLERANCE_PX
    true_contour = pixel_to_image(apply_homography(H_object, BOX_FOOTPRINT))
    assert np.max(np.linalg.norm(features.contour - true_contour, axis=1)) < CONTOUR_TOLERANCE_PX
    for pusher, H in zip(features.pushers, H_pushers, strict=True):
        assert pusher.valid
        assert np.linalg.norm(pusher.position - true_centre(H)) < CENTRE_TOLERANCE_PX
        assert heading_error_deg(pusher.heading, true_heading(H)) < HEADING_TOLERANCE_DEG


def test_object_heading_direction(detector):
    """The object's +x direction mapped through the fitted homography matches the truth."""
    camera = CAMERAS["oblique"]
    for yaw_deg in YAWS_DEG:
        image, H_object, _ = synthetic_image(camera, (0.0, 0.0, np.radians(yaw_deg)))
        features = _features(image, detector)
        heading = map_direction(features.object_homography, np.zeros(2), np.array([1.0, 0.0]))
        assert heading_error_deg(heading, true_heading(H_object)) < HEADING_TOLERANCE_DEG


def test_contour_is_ccw_in_image_frame(detector):
    image, _, _ = synthetic_image(CAMERAS["rolled_side"], (0.0, 0.0, np.radians(140.0)))
    contour = _features(image, detector).contour
    x, y = contour[:, 0], contour[:, 1]
    assert np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y) > 0


@pytest.mark.parametrize("hidden", [(0,), (2,), (1, 3)])
def test_occluded_object_markers(hidden, detector):
    """Blacked-out markers are missed; two or more left still give an accurate centre."""
    camera = CAMERAS["overhead_anisotropic"]
    image, H_object, _ = synthetic_image(camera, (0.0, 0.05, np.radians(35.0)), occlude=hidden)
    features = _features(image, detector)
    assert features.valid
    assert features.num_object_markers == len(OBJECT_LAYOUT.markers) - len(hidden)
    assert np.linalg.norm(features.centre - true_centre(H_object)) < CENTRE_TOLERANCE_PX


def test_single_marker_needs_flag(detector):
    camera = CAMERAS["overhead_anisotropic"]
    image, H_object, _ = synthetic_image(camera, (0.0, 0.0, 0.0), occlude=(0, 1, 2))
    assert not _features(image, detector).valid
    features = extract_features(
        image,
        detector=detector,
        object_layout=OBJECT_LAYOUT,
        footprint=BOX_FOOTPRINT,
        pusher_layouts=PUSHER_LAYOUTS,
        config=ExtractionConfig(min_object_markers=1),
    )
    assert features.valid
    assert features.num_object_markers == 1
    # Extrapolated from one small square: only a coarse check.
    assert np.linalg.norm(features.centre - true_centre(H_object)) < 5 * CENTRE_TOLERANCE_PX


def test_outlier_marker_is_dropped():
    """A marker whose corners are displaced is rejected; the others still fit."""
    camera = CAMERAS["oblique"]
    H = plane_homography(camera, (0.0, 0.0, 0.3), BOX_HEIGHT)
    corners = {i: apply_homography(H, c) for i, c in OBJECT_LAYOUT.corners_by_id().items()}
    corners[2] = corners[2] + np.array([[9.0, -4.0], [9.0, 4.0], [7.0, 4.0], [8.0, -6.0]])
    features = features_from_corners(
        corners,
        object_layout=OBJECT_LAYOUT,
        footprint=BOX_FOOTPRINT,
        pusher_layouts=PUSHER_LAYOUTS,
    )
    assert features.valid
    assert features.num_object_markers == 3
    assert np.linalg.norm(features.centre - true_centre(H)) < 1e-6


def test_inconsistent_markers_are_invalid():
    """Two markers that disagree (beyond the threshold) cannot be resolved: invalid."""
    H = plane_homography(CAMERAS["oblique"], (0.0, 0.0, 0.0), BOX_HEIGHT)
    all_corners = OBJECT_LAYOUT.corners_by_id()
    corners = {0: apply_homography(H, all_corners[0]), 1: apply_homography(H, all_corners[1])}
    corners[1] = corners[1] + np.array([[0.0, 15.0], [0.0, 15.0], [0.0, 12.0], [0.0, 12.0]])
    features = features_from_corners(
        corners,
        object_layout=OBJECT_LAYOUT,
        footprint=BOX_FOOTPRINT,
        pusher_layouts=PUSHER_LAYOUTS,
    )
    assert not features.valid
    assert features.reprojection_error > ExtractionConfig().max_reprojection_error_px


def test_mirrored_markers_are_invalid():
    """Corners seen 'from below' (mirror image) fail the orientation check."""
    H = plane_homography(CAMERAS["oblique"], (0.0, 0.0, 0.0), BOX_HEIGHT)
    mirror = np.diag([-1.0, 1.0, 1.0])
    corners = {i: apply_homography(mirror @ H, c) for i, c in OBJECT_LAYOUT.corners_by_id().items()}
    pusher = PUSHER_LAYOUTS[0].markers[0]
    corners[pusher.marker_id] = apply_homography(mirror @ H, pusher.corners())
    features = features_from_corners(
        corners,
        object_layout=OBJECT_LAYOUT,
        footprint=BOX_FOOTPRINT,
        pusher_layouts=PUSHER_LAYOUTS,
    )
    assert not features.valid
    assert not features.pushers[0].valid


@pytest.mark.parametrize(
    "image",
    [
        np.full((HEIGHT, WIDTH, 3), GREY, np.uint8),
        np.zeros((HEIGHT, WIDTH, 4), np.uint8),
        np.random.default_rng(0).integers(0, 256, (480, 640, 3), dtype=np.uint8),
        np.zeros((1, 1, 3), np.uint8),
    ],
    ids=["grey", "black_rgba", "noise", "one_pixel"],
)
def test_nothing_found_is_invalid(image, detector):
    features = _features(image, detector)
    assert not features.valid
    assert features.num_object_markers == 0
    assert not any(p.valid for p in features.pushers)


def test_rgba_and_grey_inputs_agree(detector):
    image, _, _ = synthetic_image(CAMERAS["oblique"], (0.0, 0.0, 0.2), PUSHER_POSES)
    rgba = np.dstack([image, np.full(image.shape[:2], 255, np.uint8)])
    grey = cv2.cvtColor(image, cv2.COLOR_RGB2GRAY)
    reference = detector.detect(image)
    for other in (detector.detect(rgba), detector.detect(grey), detect_markers(image)):
        assert set(other) == set(reference)
        for marker_id, quad in reference.items():
            np.testing.assert_allclose(other[marker_id], quad, atol=1e-9)


def test_unknown_ids_and_bad_arrays_are_ignored():
    H = plane_homography(CAMERAS["oblique"], (0.0, 0.0, 0.0), BOX_HEIGHT)
    corners = {i: apply_homography(H, c) for i, c in OBJECT_LAYOUT.corners_by_id().items()}
    corners[42] = np.zeros((4, 2))  # not ours
    corners[PUSHER_MARKER_IDS[0]] = np.full((4, 2), np.nan)  # garbage
    corners[PUSHER_MARKER_IDS[1]] = np.zeros((3, 2))  # wrong shape
    features = features_from_corners(
        corners,
        object_layout=OBJECT_LAYOUT,
        footprint=BOX_FOOTPRINT,
        pusher_layouts=PUSHER_LAYOUTS,
    )
    assert features.valid
    assert not any(p.valid for p in features.pushers)
    assert features.num_object_markers == len(OBJECT_LAYOUT.markers)


@pytest.mark.parametrize("camera_name", sorted(CAMERAS))
def test_edge_refinement_recovers_perturbed_corners(camera_name):
    """Corners pushed 2 px off in random directions come back to the true ones."""
    camera = CAMERAS[camera_name]
    image, H_object, _ = synthetic_image(camera, (0.0, 0.1, np.radians(35.0)))
    truth = np.stack(
        [apply_homography(H_object, c) for c in OBJECT_LAYOUT.corners_by_id().values()]
    )
    rng = np.random.default_rng(7)
    angle = rng.uniform(0, 2 * np.pi, truth.shape[:2])
    start = truth + 2.0 * np.stack([np.cos(angle), np.sin(angle)], axis=-1)
    grey = cv2.cvtColor(image, cv2.COLOR_RGB2GRAY).astype(np.float32)
    refined = refine_marker_edges(grey, start, iterations=3)
    assert np.max(np.linalg.norm(refined - truth, axis=-1)) < CORNER_TOLERANCE_PX
    single = refine_marker_edges(grey, start[0], iterations=3)
    assert single.shape == (4, 2)
    np.testing.assert_allclose(single, refined[0], atol=1e-9)


def test_edge_refinement_keeps_corners_without_edges():
    """On a featureless image the refinement has nothing to fit and returns its input."""
    quad = np.array([[100.0, 100.0], [160.0, 100.0], [160.0, 160.0], [100.0, 160.0]])
    flat = np.full((240, 320), 200.0, np.float32)
    np.testing.assert_array_equal(refine_marker_edges(flat, quad), quad)


def test_pusher_disc_over_a_marker_corner(detector):
    """A pusher-sized dark disc covering one object marker's corner: still accurate."""
    camera = CAMERAS["overhead_anisotropic"]
    pose = (0.0, 0.05, np.radians(20.0))
    image, H_object, _ = synthetic_image(camera, pose)
    corner = apply_homography(H_object, OBJECT_LAYOUT.corners_by_id()[1][1])
    radius = np.linalg.norm(
        apply_homography(H_object, np.array([0.065, 0.0])) - apply_homography(H_object, np.zeros(2))
    )
    cv2.circle(image, tuple(int(round(c)) for c in corner), int(round(radius)), (40, 40, 40), -1)
    features = _features(image, detector)
    assert features.valid
    assert features.num_object_markers >= 3
    assert np.linalg.norm(features.centre - true_centre(H_object)) < CENTRE_TOLERANCE_PX


def test_refinement_choice_is_validated():
    with pytest.raises(ValueError):
        MarkerDetector(refinement="magic")
