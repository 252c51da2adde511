"""The tracker's view for a person: the left and right images side by side with each
feature's image point, its search window, its confidence and the reason for a loss drawn on
them (blob_tracker's ~/debug_image, `lvs bench tracking --images`). No ROS import."""
from __future__ import annotations

import math

import cv2
import numpy as np

COLOURS = {"tip": (0, 160, 255), "target": (255, 0, 255)}   # rgb: azure, magenta
TRUTH = (0, 200, 0)


def draw(left: np.ndarray, right: np.ndarray, features: dict, windows: dict | None = None,
         truth: dict | None = None) -> np.ndarray:
    """rgb8 H x 2W image: left | right with, per feature name, a cross at its found points,
    its window (windows: name -> [(x0, y0, x1, y1) left, right] or None), a line of text
    with its confidence or its reason, and (truth: name -> [(u, v) left, right]) a green
    circle at the true point. features: name -> StereoFeature (core.stereo_tracking)."""
    H, W = left.shape[:2]
    out = np.concatenate([np.asarray(left), np.asarray(right)], axis=1).copy()
    scale = max(0.3, H / 600.0)
    for row, (name, f) in enumerate(features.items()):
        colour = COLOURS.get(name, (255, 255, 255))
        for i, blob in enumerate((f.left, f.right)):
            if blob.found and math.isfinite(blob.u + blob.v):
                p = (int(round(blob.u)) + i * W, int(round(blob.v)))
                cv2.drawMarker(out, p, colour, cv2.MARKER_CROSS, 10, 1)
            if truth and name in truth:
                u, v = truth[name][i]
                cv2.circle(out, (int(round(u)) + i * W, int(round(v))), 6, TRUTH, 1)
            win = (windows or {}).get(name)
            if win:
                x0, y0, x1, y1 = win[i]
                cv2.rectangle(out, (x0 + i * W, y0), (x1 + i * W, y1), colour, 1)
        text = f"{name}: " + (f"{min(f.confidence):.2f}" if f.found else "LOST") + \
            (f" {f.detail}" if f.detail else "")
        y = int((row + 1) * 22 * scale) + 4
        cv2.putText(out, text, (5, y), cv2.FONT_HERSHEY_SIMPLEX, 0.5 * scale, (0, 0, 0), 3, cv2.LINE_AA)
        cv2.putText(out, text, (5, y), cv2.FONT_HERSHEY_SIMPLEX, 0.5 * scale, colour, 1, cv2.LINE_AA)
    cv2.line(out, (W, 0), (W, H - 1), (255, 255, 255), 1)
    return out
