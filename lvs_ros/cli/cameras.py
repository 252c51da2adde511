"""The camera options lvs demo and lvs sweep --graph share (experiments/cameras.py)."""
from __future__ import annotations

import argparse

from ..experiments.cameras import camera_overrides


def coefficients(text: str) -> tuple[float, ...]:
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        values = ()
    if len(values) not in (5, 10):
        raise argparse.ArgumentTypeError(f"expected K1,K2,P1,P2,K3 (or 10 values: left, then right), got {text!r}")
    return values


def url_pair(text: str) -> tuple[str, str]:
    parts = text.split(",")
    if len(parts) != 2 or not all(parts):
        raise argparse.ArgumentTypeError(f"expected LEFT,RIGHT calibration files, got {text!r}")
    return parts[0], parts[1]


def add_camera_arguments(ap: argparse.ArgumentParser) -> None:
    g = ap.add_argument_group("cameras")
    g.add_argument("--distortion", type=coefficients, metavar="K1,K2,P1,P2,K3",
                   help="lens distortion of both simulated cameras (plumb_bob, OpenCV's order; 10 "
                        "values: left, then right), reported in CameraInfo and undistorted by binocular_space")
    g.add_argument("--uncalibrated", action="store_true",
                   help="CameraInfo reports D = 0 whatever the lens: the image points are not undistorted")
    g.add_argument("--camera-info-url", type=url_pair, metavar="LEFT,RIGHT",
                   help="calibration files stereo_camera publishes (e.g. from `lvs calibrate`)")
    g.add_argument("--capture-skew", type=float, default=0.0, metavar="MS",
                   help="the right camera takes its frame MS ms after the left (blob_tracker pairs "
                        "them within that)")


def overrides_from(args) -> dict[str, dict]:
    if not 0.0 <= args.capture_skew <= 1000.0:
        raise SystemExit(f"--capture-skew must be within 0..1000 ms, got {args.capture_skew:g}")
    return camera_overrides(args.distortion, args.uncalibrated, args.camera_info_url, args.capture_skew / 1000.0)
