"""Camera calibration files in the YAML format of ROS's camera_calibration_parsers (what
`camera_calibration`'s cameracalibrator writes and camera_info_manager reads):

    image_width: 640
    image_height: 480
    camera_name: left
    camera_matrix: {rows: 3, cols: 3, data: [fx, 0, cx, 0, fy, cy, 0, 0, 1]}
    distortion_model: plumb_bob
    distortion_coefficients: {rows: 1, cols: 5, data: [k1, k2, p1, p2, k3]}
    rectification_matrix: {rows: 3, cols: 3, data: [...]}
    projection_matrix: {rows: 3, cols: 4, data: [...]}

No ROS import: the node's CameraInfo is built from a CameraCalibration in ros/camera_info.py.
Every error is a CalibrationError (a ValueError) that names the file and the field.
"""
from __future__ import annotations

import dataclasses
import math
import pathlib

import numpy as np
import yaml

from .camera import Intrinsics

IDENTITY3 = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)
# distortion models (sensor_msgs/distortion_models.hpp) and the numbers of coefficients each
# takes (OpenCV's order; plumb_bob's k3 and its rational terms are optional to OpenCV)
MODELS = {"plumb_bob": (5, 4, 8), "rational_polynomial": (8,), "equidistant": (4,)}
_MATRICES = (("camera_matrix", 3, 3), ("rectification_matrix", 3, 3), ("projection_matrix", 3, 4))


class CalibrationError(ValueError):
    """A calibration file that cannot be used: the message names the file and the field."""


@dataclasses.dataclass(frozen=True)
class CameraCalibration:
    """One camera's calibration: the fields of sensor_msgs/CameraInfo a file holds."""
    width: int
    height: int
    k: tuple[float, ...]            # 3x3 row-major camera matrix
    d: tuple[float, ...] = (0.0,) * 5
    distortion_model: str = "plumb_bob"
    r: tuple[float, ...] = IDENTITY3
    p: tuple[float, ...] = ()       # 3x4 row-major; empty: [K | 0]
    camera_name: str = "camera"

    def __post_init__(self):
        for name in ("k", "d", "r", "p"):
            object.__setattr__(self, name, tuple(float(v) for v in getattr(self, name)))
        if not self.p:
            k = self.k
            object.__setattr__(self, "p", (k[0], k[1], k[2], 0.0, k[3], k[4], k[5], 0.0, k[6], k[7], k[8], 0.0))

    @classmethod
    def from_intrinsics(cls, K: Intrinsics, d=(0.0,) * 5, camera_name: str = "camera") -> "CameraCalibration":
        return cls(K.width, K.height, K.k, tuple(d), "plumb_bob", IDENTITY3, K.p, camera_name)

    @property
    def intrinsics(self) -> Intrinsics:
        return Intrinsics.from_k(self.width, self.height, self.k)

    def to_dict(self) -> dict:
        def matrix(rows, cols, data):
            return {"rows": rows, "cols": cols, "data": [float(v) for v in data]}
        return {"image_width": int(self.width), "image_height": int(self.height),
                "camera_name": self.camera_name,
                "camera_matrix": matrix(3, 3, self.k),
                "distortion_model": self.distortion_model,
                "distortion_coefficients": matrix(1, len(self.d), self.d),
                "rectification_matrix": matrix(3, 3, self.r),
                "projection_matrix": matrix(3, 4, self.p)}


def _error(path, field: str, what: str) -> CalibrationError:
    return CalibrationError(f"calibration file {path}: {field} {what}")


def _matrix(doc: dict, path, field: str, rows: int | None, cols: int | None) -> tuple[float, ...]:
    m = doc.get(field)
    if not isinstance(m, dict):
        raise _error(path, field, "is missing (a mapping with rows, cols and data)" if m is None
                     else f"must be a mapping with rows, cols and data, got {m!r}")
    r, c, data = m.get("rows"), m.get("cols"), m.get("data")
    if not isinstance(r, int) or not isinstance(c, int) or isinstance(r, bool) or isinstance(c, bool):
        raise _error(path, field, f"needs integer rows and cols, got rows={r!r}, cols={c!r}")
    if (rows is not None and r != rows) or (cols is not None and c != cols):
        raise _error(path, field, f"is {r}x{c}, must be {rows}x{cols}")
    if not isinstance(data, list) or len(data) != r * c:
        raise _error(path, f"{field}.data", f"must be a list of rows x cols = {r * c} numbers, got {data!r}")
    if not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in data):
        raise _error(path, f"{field}.data", f"holds a value that is not a number: {data!r}")
    values = tuple(float(v) for v in data)
    if not all(math.isfinite(v) for v in values):
        raise _error(path, f"{field}.data", f"is not finite: {list(values)}")
    return values


def from_dict(doc, path="<calibration>") -> CameraCalibration:
    """A CameraCalibration from a parsed calibration YAML; CalibrationError naming the field."""
    if not isinstance(doc, dict):
        raise CalibrationError(f"calibration file {path}: not a YAML mapping of calibration fields")
    size = []
    for field in ("image_width", "image_height"):
        v = doc.get(field)
        if not isinstance(v, int) or isinstance(v, bool) or v <= 0:
            raise _error(path, field, "is missing" if v is None else f"must be a positive integer, got {v!r}")
        size.append(v)
    name = doc.get("camera_name", "camera")
    if not isinstance(name, str):
        raise _error(path, "camera_name", f"must be a string, got {name!r}")
    model = doc.get("distortion_model")
    if model not in MODELS:
        raise _error(path, "distortion_model", f"must be one of {', '.join(MODELS)}, got {model!r}")
    k, r, p = (_matrix(doc, path, f, rows, cols) for f, rows, cols in _MATRICES)
    d = _matrix(doc, path, "distortion_coefficients", 1, None)
    if len(d) not in MODELS[model]:
        raise _error(path, "distortion_coefficients", f"has {len(d)} values, {model} needs {MODELS[model][0]}")
    if k[0] <= 0 or k[4] <= 0 or k[1] != 0 or k[3] != 0 or k[6] != 0 or k[7] != 0 or k[8] != 1:
        raise _error(path, "camera_matrix", f"is not [fx 0 cx; 0 fy cy; 0 0 1] with fx, fy > 0: {list(k)}")
    w, h = size
    if not (-0.5 <= k[2] <= w - 0.5 and -0.5 <= k[5] <= h - 0.5):
        raise _error(path, "camera_matrix", f"puts the principal point ({k[2]:g}, {k[5]:g}) outside the {w}x{h} image")
    return CameraCalibration(w, h, k, d, model, r, p, name)


def read(path) -> CameraCalibration:
    """The calibration in the YAML file `path`; CalibrationError naming the file and the field
    for a missing, unreadable or malformed file."""
    path = pathlib.Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise CalibrationError(f"calibration file {path}: cannot be read ({exc.strerror or exc})") from None
    try:
        doc = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise CalibrationError(f"calibration file {path}: not valid YAML ({exc})") from None
    return from_dict(doc, path)


def write(path, calibration: CameraCalibration) -> pathlib.Path:
    """Write `calibration` to `path` (parent folders created) in the parsers' layout."""
    path = pathlib.Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(yaml.safe_dump(calibration.to_dict(), sort_keys=False, default_flow_style=None))
    return path


def check_size(calibration: CameraCalibration, width: int, height: int, source="") -> None:
    """CalibrationError unless the calibration is of a width x height stream."""
    if (calibration.width, calibration.height) != (width, height):
        raise CalibrationError(f"calibration file {source}: image_width x image_height = "
                               f"{calibration.width}x{calibration.height} is not the stream's "
                               f"{width}x{height}")


def undistort_points(uv, K: Intrinsics) -> np.ndarray:
    """Pixel points (N x 2) of the camera K, whose lens distortion is K.d (K.distortion_model),
    mapped to the pixels of its ideal pinhole (cv2.undistortPoints with P = K; the fisheye
    model's for equidistant). With no distortion the points come back unchanged, untouched."""
    uv = np.asarray(uv, dtype=float).reshape(-1, 2)
    if not K.distorted:
        return uv
    import cv2
    Km = np.array(K.k, dtype=float).reshape(3, 3)
    d = np.asarray(K.d, dtype=float)
    criteria = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 50, 1e-12)
    if K.distortion_model == "equidistant":
        out = cv2.fisheye.undistortPoints(uv.reshape(-1, 1, 2), Km, d, P=Km, criteria=criteria)
    else:
        out = cv2.undistortPoints(uv.reshape(-1, 1, 2), Km, d, R=None, P=Km, criteria=criteria)
    return out.reshape(-1, 2)


def stereo_image_vector(uv, left: Intrinsics, right: Intrinsics) -> np.ndarray:
    """Eq. 2's I = (X^L, X^R, Y^L, Y^R) [px] of the stereo image points uv = (u_L, u_R, v_L,
    v_R) [px] of the cameras left and right, each point undistorted through its camera's K and
    D first (a point not found, NaN, stays NaN; with no distortion nothing changes)."""
    from .binocular import image_vector
    points = []
    for (u, v), K in (((uv[0], uv[2]), left), ((uv[1], uv[3]), right)):
        finite = math.isfinite(u) and math.isfinite(v)
        points.append(undistort_points((u, v), K)[0] if finite else (u, v))
    (u_l, v_l), (u_r, v_r) = points
    return image_vector(u_l, u_r, v_l, v_r, left.cx, right.cx, left.cy, right.cy)


def parse_distortion(values) -> dict[str, tuple[float, ...]]:
    """pybullet.distortion: 5 coefficients for both eyes or 10 (left then right) -> per eye.
    ValueError for another length."""
    values = tuple(float(v) for v in values)
    if len(values) == 5:
        return {"left": values, "right": values}
    if len(values) == 10:
        return {"left": values[:5], "right": values[5:]}
    raise ValueError(f"{len(values)} coefficients: 5 (k1, k2, p1, p2, k3 of both eyes) or 10 (left, then right)")


def resolve_url(url: str) -> pathlib.Path:
    """The file of a camera_info_manager URL: file:///abs/path.yaml, package://PKG/rel/path.yaml
    (PKG's share directory from the ament index), or a plain path. CalibrationError for another
    scheme or an unknown package."""
    if url.startswith("file://"):
        return pathlib.Path(url[len("file://"):])
    if url.startswith("package://"):
        package, _, rest = url[len("package://"):].partition("/")
        if not package or not rest:
            raise CalibrationError(f"camera_info_url {url!r}: package://PACKAGE/path/to/file.yaml")
        try:
            from ament_index_python.packages import PackageNotFoundError, get_package_share_directory
        except ImportError:
            raise CalibrationError(f"camera_info_url {url!r}: package:// needs ament_index_python") from None
        try:
            return pathlib.Path(get_package_share_directory(package)) / rest
        except PackageNotFoundError:
            raise CalibrationError(f"camera_info_url {url!r}: no package {package!r} in the ament index") from None
    if "://" in url:
        raise CalibrationError(f"camera_info_url {url!r}: only file:// and package:// URLs (or a path)")
    return pathlib.Path(url)


def read_url(url: str) -> CameraCalibration:
    """read(resolve_url(url)); the error names the URL's file."""
    return read(resolve_url(url))
