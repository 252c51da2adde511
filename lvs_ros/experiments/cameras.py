"""The camera options of the experiments (lvs demo, lvs sweep --graph): lens distortion of the
simulated cameras, calibrated or not, calibration files, unsynchronised eyes, as the node
parameters they stand for."""
from __future__ import annotations

import pathlib

# blob_tracker pairs the eyes up to the capture skew and this much more [s]: the right eye's
# stamp is skew_ns after the left to the nanosecond, the margin only absorbs its rounding
PAIR_SKEW_MARGIN = 0.001


def camera_overrides(distortion=None, uncalibrated: bool = False, camera_info_urls=None,
                     capture_skew: float = 0.0) -> dict[str, dict]:
    """{node: {parameter: value}}: distortion (k1, k2, p1, p2, k3 of both simulated lenses, or 10
    values: left then right); uncalibrated: CameraInfo reports D = 0; camera_info_urls (left,
    right): the calibration files stereo_camera publishes (paths or file:// / package:// URLs);
    capture_skew [s]: the right eye's frame that much after the left, and blob_tracker's
    max_pair_skew to pair them."""
    camera: dict = {}
    if distortion is not None:
        camera["pybullet.distortion"] = [float(v) for v in distortion]
    if uncalibrated:
        camera["pybullet.report_distortion"] = False
    if camera_info_urls is not None:
        for side, url in zip(("left", "right"), camera_info_urls):
            camera[f"{side}_camera_info_url"] = url if "://" in url else str(pathlib.Path(url).resolve())
    out = {"stereo_camera": camera} if camera else {}
    if capture_skew > 0:
        camera["pybullet.capture_skew"] = float(capture_skew)
        out = {"stereo_camera": camera, "blob_tracker": {"max_pair_skew": min(1.0, capture_skew + PAIR_SKEW_MARGIN)}}
    return out


def merged(base: dict[str, dict], extra: dict[str, dict]) -> dict[str, dict]:
    """base's node overrides with extra's added; where both set a parameter, base's wins."""
    out = {node: dict(params) for node, params in extra.items()}
    for node, params in base.items():
        out.setdefault(node, {}).update(params)
    return out
