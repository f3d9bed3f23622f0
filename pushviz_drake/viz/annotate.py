"""Drawing what the controller saw on a camera frame (OpenCV), for ``pushviz servo``'s video.

Drawn on the frame (colours in RGB): the detected ArUco markers (their quads and ids, yellow),
the object's contour (cyan), G (the image of the footprint centroid) and the motion direction
y there (white arrow), the goal (the target image's contour, G* and y*, magenta), the chosen
face and the pushing points P_L, P_R (orange; the face thick), the pushers seen (green, their
heading), and the state values as text: time, frame, validity, rho_bar, alpha_bar, phi_bar,
phase, the selection message, each robot's command.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from pushviz_drake.core.angles import image_to_pixel
from pushviz_drake.core.homography import apply_homography, map_direction
from pushviz_drake.core.polygon import edge_distances
from pushviz_drake.perception.features import ImageFeatures

# Colours (B, G, R) for OpenCV on a BGR frame.
MARKER = (0, 220, 255)
CONTOUR = (255, 220, 0)
GOAL = (255, 0, 255)
FACE = (0, 140, 255)
PUSHER = (0, 220, 0)
TEXT = (255, 255, 255)


def _px(points) -> np.ndarray:
    """Image-frame points (x right, y up) -> integer pixel (u, v) for OpenCV."""
    return np.round(image_to_pixel(np.asarray(points, dtype=float))).astype(np.int32)


def _arrow(bgr, start, direction, length, colour, thickness):
    a = np.asarray(start, float)
    b = a + length * np.asarray(direction, float)
    cv2.arrowedLine(bgr, tuple(_px(a)), tuple(_px(b)), colour, thickness, cv2.LINE_AA,
                    tipLength=0.2)


def _text(bgr, lines, scale):
    """``lines`` at the top left, white on a darkened band."""
    font, size, width = cv2.FONT_HERSHEY_SIMPLEX, 0.7 * scale, max(1, round(2 * scale))
    step = int(30 * scale)
    box_w = max(cv2.getTextSize(line, font, size, width)[0][0] for line in lines)
    x1, y1 = int(20 * scale) + box_w, int(12 * scale) + step * len(lines)
    band = bgr[:y1, :x1]
    band[:] = (0.45 * band).astype(np.uint8)
    for i, line in enumerate(lines):
        cv2.putText(bgr, line, (int(10 * scale), int(6 * scale) + step * (i + 1)), font, size,
                    TEXT, width, cv2.LINE_AA)


def annotate_frame(image: np.ndarray, frame, *, target: ImageFeatures,
                   footprint: np.ndarray) -> np.ndarray:
    """A BGR uint8 copy of the RGB ``image`` with ``frame``'s (a
    :class:`~pushviz_drake.servo.ServoFrame`) features, goal, selection and state drawn."""
    bgr = cv2.cvtColor(np.ascontiguousarray(np.asarray(image)[:, :, :3]), cv2.COLOR_RGB2BGR)
    scale = bgr.shape[1] / 1280.0
    thick = max(1, round(2 * scale))
    arrow_px = 90.0 * scale
    f, servo, selection = frame.features, frame.servo, frame.selection.selection

    # The goal: the target image's contour, G* and (once selected) y*.
    if target.contour.shape[0] >= 3:
        cv2.polylines(bgr, [_px(target.contour)], True, GOAL, thick, cv2.LINE_AA)
    cv2.drawMarker(bgr, tuple(_px(target.centre)), GOAL, cv2.MARKER_CROSS, int(24 * scale),
                   thick)
    cv2.putText(bgr, "goal", tuple(_px(target.centre) + int(12 * scale)),
                cv2.FONT_HERSHEY_SIMPLEX, 0.7 * scale, GOAL, thick, cv2.LINE_AA)
    if selection is not None:
        reference = selection.reference
        G_star = apply_homography(target.object_homography, reference)
        _arrow(bgr, G_star, map_direction(target.object_homography, reference, selection.y_O),
               arrow_px, GOAL, thick)

    for _, corners in sorted(f.marker_corners.items()):
        quad = np.round(np.asarray(corners, float)).astype(np.int32)
        cv2.polylines(bgr, [quad], True, MARKER, thick, cv2.LINE_AA)
    for marker_id, corners in sorted(f.marker_corners.items()):
        u, v = np.asarray(corners, float).mean(axis=0)
        cv2.putText(bgr, str(marker_id), (int(u) - 8, int(v) + 6), cv2.FONT_HERSHEY_SIMPLEX,
                    0.5 * scale, MARKER, max(1, thick // 2), cv2.LINE_AA)

    if f.valid:
        if f.contour.shape[0] >= 3:
            cv2.polylines(bgr, [_px(f.contour)], True, CONTOUR, thick, cv2.LINE_AA)
        cv2.circle(bgr, tuple(_px(f.centre)), int(7 * scale), TEXT, -1, cv2.LINE_AA)
        cv2.putText(bgr, "G", tuple(_px(f.centre) + int(10 * scale)), cv2.FONT_HERSHEY_SIMPLEX,
                    0.7 * scale, TEXT, thick, cv2.LINE_AA)
        if selection is not None:
            H = f.object_homography
            points = (selection.push.P_L, selection.push.P_R)
            for point in points:  # the chosen face: the footprint edge through the points
                i = int(np.argmin(edge_distances(footprint, point)))
                edge = footprint[[i, (i + 1) % len(footprint)]]
                cv2.line(bgr, *map(tuple, _px(apply_homography(H, edge))), FACE, 3 * thick,
                         cv2.LINE_AA)
            for name, point in zip(("P_L", "P_R"), points, strict=True):
                p = _px(apply_homography(H, point))
                cv2.circle(bgr, tuple(p), int(8 * scale), FACE, -1, cv2.LINE_AA)
                cv2.putText(bgr, name, tuple(int(x) for x in p + np.array([10, -10]) * scale),
                            cv2.FONT_HERSHEY_SIMPLEX, 0.6 * scale, FACE, thick, cv2.LINE_AA)
        if servo.geometry is not None:
            _arrow(bgr, servo.geometry.centre, servo.geometry.y_bar, arrow_px, TEXT, thick)
    for i, pusher in enumerate(f.pushers):
        if pusher.valid:
            cv2.circle(bgr, tuple(_px(pusher.position)), int(9 * scale), PUSHER, thick,
                       cv2.LINE_AA)
            _arrow(bgr, pusher.position, pusher.heading, 0.5 * arrow_px, PUSHER, thick)
            cv2.putText(bgr, str(i), tuple(_px(pusher.position) + int(12 * scale)),
                        cv2.FONT_HERSHEY_SIMPLEX, 0.6 * scale, PUSHER, thick, cv2.LINE_AA)

    _text(bgr, state_lines(frame), scale)
    return bgr


def state_lines(frame) -> list[str]:
    """The text drawn on the frame: the state values and the commands."""
    c = frame.controller_telemetry
    lines = [f"t = {frame.time:6.2f} s  frame {frame.index}  "
             f"{'object seen' if frame.features.valid else 'object NOT seen'}  "
             f"phase {frame.phase.name}"]
    if c["active"] > 0.5:
        alpha, phi = math.degrees(c["alpha_bar"]), math.degrees(c["phi_bar"])
        lines.append(f"rho_bar {c['rho_bar']:7.1f} px  alpha_bar {alpha:6.1f} deg  "
                     f"phi_bar {phi:6.1f} deg")
        lines.append(f"v {c['v']:6.1f} px/s  omega {c['omega']:6.3f} rad/s"
                     + ("  converged" if c["converged"] > 0.5 else ""))
    lines.append(frame.selection.message)
    a = frame.adapter_telemetry
    robots = sorted({name.rsplit("_", 1)[1] for name in a if name[-1].isdigit()})
    for i in robots:
        values = "  ".join(f"{name.rsplit('_', 1)[0]} {a[name]:.3f}" for name in a
                           if name.endswith(f"_{i}"))
        lines.append(f"robot {i}: {values}")
    return lines
