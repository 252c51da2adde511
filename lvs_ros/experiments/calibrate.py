"""Stereo calibration from chessboard views (`lvs calibrate`): OpenCV's corner finder, each
camera's calibration and the stereo calibration, written as the two calibration files
stereo_camera reads (core/calibration.py) with a report: RMS reprojection error, per-view
errors and a picture of where in each image the corners were.

Sources of views: two image folders (paired by sorted file name), two video files (paired by
frame number), a bag (the two image topics paired by stamp) or the live stereo topics; in the
simulation (`--sim`), a chessboard rendered at sampled poses in front of the robot's eye
cameras through the given lens distortion (sim/chessboard.py), so that the whole loop can be
checked against the truth.
"""
from __future__ import annotations

import dataclasses
import json
import pathlib

import cv2
import numpy as np

from ..core import calibration
from ..core.calibration import CameraCalibration
from ..core.camera import Intrinsics

SIDES = ("left", "right")
SUBPIX = (cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, 100, 1e-4)
FIND_FLAGS = cv2.CALIB_CB_ADAPTIVE_THRESH | cv2.CALIB_CB_NORMALIZE_IMAGE


@dataclasses.dataclass(frozen=True)
class Board:
    cols: int       # inner corners along a row
    rows: int       # inner corners along a column
    square: float   # [m]

    @classmethod
    def parse(cls, text: str, square: float) -> "Board":
        """COLSxROWS (inner corners), e.g. 9x6."""
        try:
            cols, rows = (int(v) for v in text.lower().split("x"))
        except ValueError:
            raise ValueError(f"--board takes COLSxROWS inner corners (e.g. 9x6), got {text!r}") from None
        if cols < 2 or rows < 2 or not square > 0:
            raise ValueError(f"a board needs at least 2x2 inner corners and a square > 0 m, got {text}, {square}")
        return cls(cols, rows, float(square))

    def object_points(self) -> np.ndarray:
        from ..sim.chessboard import board_points
        return board_points(self.cols, self.rows, self.square).astype(np.float32)


def find_corners(image: np.ndarray, board: Board) -> np.ndarray | None:
    """N x 2 sub-pixel inner corners of the board in an RGB/BGR or grey image, or None."""
    gray = image if image.ndim == 2 else cv2.cvtColor(image, cv2.COLOR_RGB2GRAY)
    found, corners = cv2.findChessboardCorners(gray, (board.cols, board.rows), flags=FIND_FLAGS)
    if not found:
        return None
    corners = cv2.cornerSubPix(gray, corners, (5, 5), (-1, -1), SUBPIX)
    return corners.reshape(-1, 2)


@dataclasses.dataclass
class Result:
    calibrations: dict[str, CameraCalibration]
    rms: dict[str, float]               # [px] per camera (cv2.calibrateCamera)
    stereo_rms: float                   # [px] cv2.stereoCalibrate, both cameras
    per_view: dict[str, list[float]]    # [px] RMS of each view, per camera
    views: int
    names: list[str]                    # the views used
    skipped: list[str]                  # views without the board in both images
    R: np.ndarray                       # right camera from left camera
    T: np.ndarray                       # [m]
    corners: dict[str, list[np.ndarray]]    # the corners found in each view used, per camera


def calibrate(pairs, board: Board, size: tuple[int, int] | None = None, progress=None) -> Result:
    """pairs: iterable of (name, left image, right image); size (width, height): the images'
    (default: the first pair's). Views where either image lacks the board are skipped.
    ValueError when fewer than 3 views remain or the images differ in size."""
    corners = {s: [] for s in SIDES}
    names, skipped = [], []
    for name, left, right in pairs:
        shape = (left.shape[1], left.shape[0])
        size = size or shape
        if shape != size or (right.shape[1], right.shape[0]) != size:
            raise ValueError(f"view {name}: images of {shape} and {(right.shape[1], right.shape[0])} px, "
                             f"the first were {size}")
        found = [find_corners(img, board) for img in (left, right)]
        if found[0] is None or found[1] is None:
            skipped.append(name)
        else:
            names.append(name)
            for s, c in zip(SIDES, found):
                corners[s].append(c.astype(np.float32))
        if progress:
            progress(name, found[0] is not None and found[1] is not None)
    if len(names) < 3:
        raise ValueError(f"the board ({board.cols}x{board.rows} inner corners) was found in both images of "
                         f"{len(names)} views ({len(skipped)} without it): at least 3 needed")
    obj = [board.object_points()] * len(names)
    K, D, rms, per_view = {}, {}, {}, {}
    for s in SIDES:
        rms[s], K[s], D[s], rvecs, tvecs = cv2.calibrateCamera(obj, corners[s], size, None, None)
        per_view[s] = [_view_rms(o, c, r, t, K[s], D[s]) for o, c, r, t in zip(obj, corners[s], rvecs, tvecs)]
    stereo_rms, *_, R, T, _, _ = cv2.stereoCalibrate(
        obj, corners["left"], corners["right"], K["left"], D["left"], K["right"], D["right"], size,
        flags=cv2.CALIB_FIX_INTRINSIC, criteria=(cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, 100, 1e-6))
    # ROS's stereo calibrator's R and P: the rectification of the pair (stereoRectify)
    R1, R2, P1, P2, *_ = cv2.stereoRectify(K["left"], D["left"], K["right"], D["right"], size, R, T, alpha=0)
    cals = {s: CameraCalibration(size[0], size[1], K[s].ravel(), D[s].ravel(), "plumb_bob", Rs.ravel(), Ps.ravel(), s)
            for s, Rs, Ps in (("left", R1, P1), ("right", R2, P2))}
    return Result(cals, {s: float(v) for s, v in rms.items()}, float(stereo_rms), per_view, len(names), names,
                  skipped, R, T.ravel(), corners)


def _view_rms(obj, corners, rvec, tvec, K, D) -> float:
    projected, _ = cv2.projectPoints(obj, rvec, tvec, K, D)
    return float(np.sqrt(np.mean(np.sum((projected.reshape(-1, 2) - corners) ** 2, axis=1))))


def coverage_png(path, corners_by_side: dict[str, list[np.ndarray]], size) -> None:
    """Both images side by side, every view's corners drawn in a colour of its own."""
    w, h = size
    canvas = np.full((h, 2 * w + 10, 3), 255, np.uint8)
    for k, side in enumerate(SIDES):
        x0 = k * (w + 10)
        cv2.rectangle(canvas, (x0, 0), (x0 + w - 1, h - 1), (0, 0, 0), 1)
        cv2.putText(canvas, side, (x0 + 8, 24), cv2.FONT_HERSHEY_SIMPLEX, 0.7, (0, 0, 0), 2)
        for i, corners in enumerate(corners_by_side[side]):
            hue = int(179 * i / max(1, len(corners_by_side[side])))
            colour = cv2.cvtColor(np.uint8([[[hue, 255, 200]]]), cv2.COLOR_HSV2BGR)[0, 0].tolist()
            for u, v in corners:
                cv2.circle(canvas, (int(round(x0 + u)), int(round(v))), 2, colour, -1)
    cv2.imwrite(str(path), canvas)


def write(out, result: Result, extra: dict | None = None) -> dict:
    """DIR/left.yaml, DIR/right.yaml, DIR/report.json, DIR/report.md, DIR/coverage.png;
    returns the report."""
    out = pathlib.Path(out)
    out.mkdir(parents=True, exist_ok=True)
    for side, cal in result.calibrations.items():
        calibration.write(out / f"{side}.yaml", cal)
    report = {"views": result.views, "skipped": result.skipped, "rms_px": result.rms,
              "stereo_rms_px": result.stereo_rms, "per_view_rms_px": dict(zip(result.names, zip(
                  result.per_view["left"], result.per_view["right"]))),
              "K": {s: list(c.k) for s, c in result.calibrations.items()},
              "D": {s: list(c.d) for s, c in result.calibrations.items()},
              "baseline_m": float(np.linalg.norm(result.T)), "T_m": result.T.tolist(),
              **(extra or {})}
    (out / "report.json").write_text(json.dumps(report, indent=2))
    lines = [f"# Stereo calibration ({result.views} views, {len(result.skipped)} without the board)", "",
             f"RMS reprojection error: left {result.rms['left']:.3f} px, right {result.rms['right']:.3f} px, "
             f"stereo {result.stereo_rms:.3f} px; baseline {report['baseline_m'] * 1000:.2f} mm", ""]
    for side, cal in result.calibrations.items():
        k = cal.k
        lines.append(f"- {side}: fx {k[0]:.2f}, fy {k[4]:.2f}, cx {k[2]:.2f}, cy {k[5]:.2f} px; "
                     f"D {', '.join(f'{v:.4f}' for v in cal.d)}")
    if extra and "truth" in extra:
        lines += ["", "Against the simulation's truth:", ""]
        for side, err in extra["truth"].items():
            lines.append(f"- {side}: K off by at most {err['K_max_rel'] * 100:.3f} % "
                         f"(fx, fy, cx, cy: {', '.join(f'{v * 100:.3f}' for v in err['K_rel'])} %), "
                         f"D off by at most {err['D_max_abs']:.4f} ({', '.join(f'{v:+.4f}' for v in err['D_abs'])})")
    lines += ["", "| view | left RMS [px] | right RMS [px] |", "|---|---|---|"]
    lines += [f"| {n} | {lv:.3f} | {rv:.3f} |" for n, lv, rv in zip(result.names, result.per_view["left"],
                                                                     result.per_view["right"])]
    coverage_png(out / "coverage.png", result.corners, (result.calibrations["left"].width,
                                                        result.calibrations["left"].height))
    lines += ["", "![coverage](coverage.png)"]
    (out / "report.md").write_text("\n".join(lines) + "\n")
    return report


def truth_errors(result: Result, K: Intrinsics, distortion: dict[str, tuple[float, ...]]) -> dict:
    """Per camera: the relative errors of fx, fy, cx, cy and the absolute errors of D."""
    out = {}
    for side, cal in result.calibrations.items():
        got = np.array([cal.k[0], cal.k[4], cal.k[2], cal.k[5]])
        want = np.array([K.fx, K.fy, K.cx, K.cy])
        rel = np.abs(got - want) / want
        d = np.array(cal.d[:5]) - np.array(distortion[side])
        out[side] = {"K_rel": rel.tolist(), "K_max_rel": float(rel.max()), "D_abs": d.tolist(),
                     "D_max_abs": float(np.abs(d).max())}
    return out


# ---------- sources ----------

def _read_image(path) -> np.ndarray:
    image = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if image is None:
        raise ValueError(f"{path}: not an image OpenCV can read")
    return image[:, :, ::-1]


IMAGE_SUFFIXES = {".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".pgm", ".ppm"}


def folder_pairs(left_dir, right_dir):
    """The images of two folders, paired in sorted name order (the same count in each)."""
    files = {s: sorted(f for f in pathlib.Path(d).iterdir() if f.suffix.lower() in IMAGE_SUFFIXES)
             for s, d in (("left", left_dir), ("right", right_dir))}
    if len(files["left"]) != len(files["right"]) or not files["left"]:
        raise ValueError(f"{left_dir} has {len(files['left'])} images, {right_dir} {len(files['right'])}: "
                         "the same number (at least one) needed, paired by sorted name")
    for left, right in zip(files["left"], files["right"]):
        yield left.name, _read_image(left), _read_image(right)


def video_pairs(left_video, right_video, every: int = 1):
    """Frames of two video files paired by number, every `every`-th one."""
    caps = [cv2.VideoCapture(str(v)) for v in (left_video, right_video)]
    try:
        for v, c in zip((left_video, right_video), caps):
            if not c.isOpened():
                raise ValueError(f"{v}: not a video OpenCV can open")
        k = 0
        while True:
            frames = [c.read() for c in caps]
            if not all(ok for ok, _ in frames):
                return
            if k % every == 0:
                yield f"frame {k}", frames[0][1][:, :, ::-1], frames[1][1][:, :, ::-1]
            k += 1
    finally:
        for c in caps:
            c.release()


def bag_pairs(bag, left_topic: str, right_topic: str, every: int = 1, max_skew: float = 0.0):
    """Image pairs of a bag (lvs record / rosbag2 MCAP): the two topics paired by stamp
    (nearest within max_skew [s], ros/pairing.py), every `every`-th pair."""
    from ..bag.reader import BagReader
    from ..ros import cdr
    from ..ros.pairing import StereoPairing
    pairing = StereoPairing(round(max_skew * 1e9), 8)
    k = 0
    for m in BagReader(bag).messages([left_topic, right_topic]):
        image = cdr.decode(m.data)
        side = "left" if m.topic == left_topic else "right"
        pair = pairing.add(side, image.stamp_sec * 1_000_000_000 + image.stamp_nanosec, image)
        if pair is not None:
            if k % every == 0:
                yield f"stamp {pair[2] / 1e9:.3f}", _image_of(pair[0]), _image_of(pair[1])
            k += 1


def _image_of(msg) -> np.ndarray:
    from ..nodes.blob_tracker import image_array
    image = np.array(image_array(msg))
    return image[:, :, ::-1] if msg.encoding == "bgr8" else image


def sample_board_poses(scene, board: Board, n: int, rng, K: Intrinsics, distortion, distance=(0.22, 0.42),
                       tries: int = 200) -> list[np.ndarray]:
    """n board poses in front of the cameras, tilted up to 35 deg and turned up to 20 deg about
    the board's normal, spread over the images: each keeps all its corners at least 10 px
    inside both (distorted) images."""
    from scipy.spatial.transform import Rotation
    T = {s: scene.camera_pose(s) for s in SIDES}
    eyes = (T["left"][:3, 3] + T["right"][:3, 3]) / 2
    R0 = T["left"][:3, :3]
    obj = board.object_points().astype(float)
    poses = []
    for _ in range(n):
        for _ in range(tries):
            d = rng.uniform(*distance)
            # aim at a point of the left image, anywhere but its very edge
            u, v = rng.uniform(0.12, 0.88) * K.width, rng.uniform(0.12, 0.88) * K.height
            ray = R0 @ np.array([(u - K.cx) / K.fx, (v - K.cy) / K.fy, 1.0])
            centre = eyes + d * ray / np.linalg.norm(ray)
            tilt = Rotation.from_euler("xyz", [rng.uniform(-35, 35), rng.uniform(-35, 35), rng.uniform(-20, 20)],
                                       degrees=True).as_matrix()
            Tb = np.eye(4)
            Tb[:3, :3], Tb[:3, 3] = R0 @ tilt, centre
            if all(_inside(obj, Tb, T[s], K, distortion[s]) for s in SIDES):
                poses.append(Tb)
                break
        else:
            raise RuntimeError(f"no board pose with all corners in both images in {tries} tries")
    return poses


def _inside(obj, T_board, T_cam, K: Intrinsics, d, margin: float = 10.0) -> bool:
    pts = (np.linalg.solve(T_cam, T_board) @ np.c_[obj, np.ones(len(obj))].T)[:3].T
    if np.any(pts[:, 2] <= 0.05):
        return False
    uv, _ = cv2.projectPoints(pts, np.zeros(3), np.zeros(3), np.array(K.k).reshape(3, 3), np.asarray(d, float))
    uv = uv.reshape(-1, 2)
    return bool(np.all((uv[:, 0] > margin) & (uv[:, 0] < K.width - 1 - margin)
                       & (uv[:, 1] > margin) & (uv[:, 1] < K.height - 1 - margin)))


def sim_pairs(robot: str, K: Intrinsics, distortion, board: Board, views: int, seed: int = 0,
              supersample: int = 3):
    """Rendered views of the board at sampled poses (the cameras of `robot` at their zero
    angles) through the lenses of `distortion` (per eye)."""
    from ..core.urdf_model import urdf_path
    from ..sim.chessboard import BoardScene
    scene = BoardScene(urdf_path(robot), K, distortion, board.cols, board.rows, board.square, supersample)
    try:
        poses = sample_board_poses(scene, board, views, np.random.default_rng(seed), K, distortion)
        for i, T in enumerate(poses):
            scene.pose(T)
            left, right = scene.render()
            yield f"view {i:02d}", left, right
    finally:
        scene.close()


def live_pairs(views: int, board: Board, interval: float = 1.0, timeout: float = 300.0, max_skew: float = 0.0,
               topics=None):
    """Stereo pairs from the live image topics (paired by stamp within max_skew [s]): a pair
    with the board in both images at most every `interval` s of wall time, until `views` of
    them or `timeout` s."""
    import time

    import rclpy
    from sensor_msgs.msg import Image

    from ..ros import cdr, common
    from ..ros.pairing import StereoPairing
    topics = topics or (common.LEFT_IMAGE, common.RIGHT_IMAGE)
    rclpy.init()
    node = rclpy.create_node("lvs_calibrate")
    pairing = StereoPairing(round(max_skew * 1e9), 4)
    latest = []

    def on_image(side, raw):
        image = cdr.decode(raw)
        pair = pairing.add(side, image.stamp_sec * 1_000_000_000 + image.stamp_nanosec, image)
        if pair is not None:
            latest[:] = [(pair[2], _image_of(pair[0]), _image_of(pair[1]))]
    for side, topic in zip(SIDES, topics):
        node.create_subscription(Image, topic, lambda raw, s=side: on_image(s, raw), common.IMAGE_QOS, raw=True)
    try:
        taken, last, deadline = 0, -float("inf"), time.monotonic() + timeout
        while taken < views and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.05)
            if latest and time.monotonic() - last >= interval:
                stamp, left, right = latest.pop()
                if find_corners(left, board) is not None and find_corners(right, board) is not None:
                    last, taken = time.monotonic(), taken + 1
                    yield f"stamp {stamp / 1e9:.3f}", left, right
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
