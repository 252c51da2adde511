"""Calibration files (camera_calibration_parsers YAML): written, read back, every malformed
field refused by name; URLs; undistorted image points."""
import cv2
import numpy as np
import pytest
import yaml

from lvs_ros.core import calibration
from lvs_ros.core.calibration import CalibrationError, CameraCalibration
from lvs_ros.core.camera import Intrinsics

K = Intrinsics(640, 480, 520.0, 518.0, 321.5, 238.25)
D = (-0.25, 0.07, 0.001, -0.0005, -0.01)

# a file as camera_calibration's cameracalibrator writes one
ROS_FILE = """image_width: 640
image_height: 480
camera_name: narrow_stereo/left
camera_matrix:
  rows: 3
  cols: 3
  data: [520.0, 0.0, 321.5, 0.0, 518.0, 238.25, 0.0, 0.0, 1.0]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [-0.25, 0.07, 0.001, -0.0005, -0.01]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
projection_matrix:
  rows: 3
  cols: 4
  data: [520.0, 0.0, 321.5, 0.0, 0.0, 518.0, 238.25, 0.0, 0.0, 0.0, 1.0, 0.0]
"""


def test_reads_the_ros_layout(tmp_path):
    path = tmp_path / "left.yaml"
    path.write_text(ROS_FILE)
    cal = calibration.read(path)
    assert (cal.width, cal.height, cal.camera_name) == (640, 480, "narrow_stereo/left")
    assert cal.k == tuple(K.k) and cal.d == D and cal.p == tuple(K.p)
    assert cal.intrinsics == Intrinsics(640, 480, 520.0, 518.0, 321.5, 238.25)


def test_write_read_round_trip(tmp_path):
    cal = CameraCalibration.from_intrinsics(K, D, camera_name="left")
    path = calibration.write(tmp_path / "sub" / "left.yaml", cal)
    assert calibration.read(path) == cal
    assert yaml.safe_load(path.read_text()) == yaml.safe_load(ROS_FILE.replace("narrow_stereo/left", "left"))


def _broken(**change):
    doc = yaml.safe_load(ROS_FILE)
    for key, value in change.items():
        if value is None:
            del doc[key]
        else:
            doc[key] = value
    return doc


@pytest.mark.parametrize("change, field", [
    ({"image_width": None}, "image_width"),
    ({"image_height": -1}, "image_height"),
    ({"camera_matrix": None}, "camera_matrix"),
    ({"camera_matrix": {"rows": 3, "cols": 3, "data": [1.0] * 8}}, "camera_matrix.data"),
    ({"camera_matrix": {"rows": 3, "cols": 3, "data": [0.0, 0, 320, 0, 500, 240, 0, 0, 1]}}, "camera_matrix"),
    ({"camera_matrix": {"rows": 3, "cols": 3, "data": [500.0, 0, 900, 0, 500, 240, 0, 0, 1]}}, "camera_matrix"),
    ({"camera_matrix": {"rows": 3, "cols": 3, "data": ["a", 0, 320, 0, 500, 240, 0, 0, 1]}}, "camera_matrix.data"),
    ({"distortion_model": "fancy"}, "distortion_model"),
    ({"distortion_coefficients": {"rows": 1, "cols": 3, "data": [0.1, 0.0, 0.0]}}, "distortion_coefficients"),
    ({"distortion_coefficients": {"rows": 1, "cols": 5, "data": [float("nan"), 0, 0, 0, 0]}},
     "distortion_coefficients.data"),
    ({"rectification_matrix": {"rows": 2, "cols": 3, "data": [1.0] * 6}}, "rectification_matrix"),
    ({"projection_matrix": None}, "projection_matrix"),
])
def test_a_malformed_file_is_refused_naming_the_file_and_the_field(tmp_path, change, field):
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(_broken(**change)))
    with pytest.raises(CalibrationError) as err:
        calibration.read(path)
    assert str(path) in str(err.value) and f" {field} " in str(err.value)


def test_missing_and_non_yaml_files(tmp_path):
    with pytest.raises(CalibrationError, match="cannot be read"):
        calibration.read(tmp_path / "none.yaml")
    (tmp_path / "x.yaml").write_text("image_width: [1,\n")
    with pytest.raises(CalibrationError, match="not valid YAML"):
        calibration.read(tmp_path / "x.yaml")
    (tmp_path / "y.yaml").write_text("- 1\n")
    with pytest.raises(CalibrationError, match="not a YAML mapping"):
        calibration.read(tmp_path / "y.yaml")


def test_size_must_be_the_streams(tmp_path):
    cal = CameraCalibration.from_intrinsics(K, D)
    calibration.check_size(cal, 640, 480)
    with pytest.raises(CalibrationError, match="640x480 is not the stream's 320x240"):
        calibration.check_size(cal, 320, 240, tmp_path / "left.yaml")


def test_urls(tmp_path):
    assert calibration.resolve_url(f"file://{tmp_path}/a.yaml") == tmp_path / "a.yaml"
    assert calibration.resolve_url("rel/a.yaml").as_posix() == "rel/a.yaml"
    shared = calibration.resolve_url("package://lvs_ros/config/left.yaml")
    assert shared.as_posix().endswith("lvs_ros/config/left.yaml")
    for bad, why in (("http://host/a.yaml", "only file://"), ("package://lvs_ros", "package://PACKAGE"),
                     ("package://no_such_package_xyz/a.yaml", "no package")):
        with pytest.raises(CalibrationError, match=why):
            calibration.resolve_url(bad)


def test_parse_distortion():
    both = calibration.parse_distortion(D)
    assert both == {"left": D, "right": D}
    per_eye = calibration.parse_distortion((*D, 0.1, 0, 0, 0, 0))
    assert per_eye["left"] == D and per_eye["right"] == (0.1, 0, 0, 0, 0)
    with pytest.raises(ValueError, match="5 .* or 10"):
        calibration.parse_distortion((0.1, 0.2))


def test_undistort_points_inverts_the_lens_and_leaves_pinhole_points_alone():
    uv = np.array([[3.0, 4.0], [600.5, 450.25], [321.5, 238.25], [100.0, 400.0]])
    assert np.array_equal(calibration.undistort_points(uv, K), uv)                      # D empty
    zero = Intrinsics.from_k(640, 480, K.k, (0.0,) * 5)
    assert np.array_equal(calibration.undistort_points(uv, zero), uv)                   # D = 0
    lensed = Intrinsics.from_k(640, 480, K.k, D)
    ideal = calibration.undistort_points(uv, lensed)
    Km = np.array(K.k).reshape(3, 3)
    rays = np.c_[ideal, np.ones(len(uv))] @ np.linalg.inv(Km).T
    back, _ = cv2.projectPoints(rays, np.zeros(3), np.zeros(3), Km, np.array(D))
    assert back.reshape(-1, 2) == pytest.approx(uv, abs=1e-6)
    assert np.abs(ideal - uv).max() > 10     # the lens moves the corners by tens of pixels


def test_stereo_image_vector_undistorts_found_points_and_keeps_nan():
    from lvs_ros.core.binocular import image_vector
    nan = float("nan")
    uv = (20.5, 600.0, 15.0, 450.0)
    assert np.array_equal(calibration.stereo_image_vector(uv, K, K), image_vector(*uv, K.cx, K.cx, K.cy, K.cy))
    lensed = Intrinsics.from_k(640, 480, K.k, D)
    I = calibration.stereo_image_vector((20.5, nan, 15.0, nan), lensed, lensed)
    (u, v), = calibration.undistort_points([[20.5, 15.0]], lensed)
    assert I[0] == pytest.approx(u - K.cx) and I[2] == pytest.approx(v - K.cy)
    assert np.isnan(I[1]) and np.isnan(I[3])


# a fisheye file as cameracalibrator --fisheye writes one (OpenCV's cv2.fisheye model: k1..k4)
FISHEYE_D = (-0.02, 0.004, -0.0015, 0.0002)
FISHEYE_FILE = (ROS_FILE.replace("distortion_model: plumb_bob", "distortion_model: equidistant")
                .replace("  cols: 5\n  data: [-0.25, 0.07, 0.001, -0.0005, -0.01]",
                         "  cols: 4\n  data: [-0.02, 0.004, -0.0015, 0.0002]"))


def test_a_fisheye_file_reads_and_round_trips(tmp_path):
    assert "equidistant" in FISHEYE_FILE and "cols: 4" in FISHEYE_FILE
    path = tmp_path / "fisheye.yaml"
    path.write_text(FISHEYE_FILE)
    cal = calibration.read(path)
    assert cal.distortion_model == "equidistant" and cal.d == FISHEYE_D and cal.k == tuple(K.k)
    again = calibration.read(calibration.write(tmp_path / "again.yaml", cal))
    assert again == cal
    assert yaml.safe_load((tmp_path / "again.yaml").read_text()) == yaml.safe_load(FISHEYE_FILE)
    assert Intrinsics.from_k(cal.width, cal.height, cal.k, cal.d, cal.distortion_model).distortion_model == "equidistant"


def test_a_fisheye_file_needs_four_coefficients(tmp_path):
    path = tmp_path / "fisheye.yaml"
    path.write_text(FISHEYE_FILE.replace("  cols: 4\n  data: [-0.02, 0.004, -0.0015, 0.0002]",
                                         "  cols: 5\n  data: [-0.02, 0.004, -0.0015, 0.0002, 0.0]"))
    with pytest.raises(CalibrationError, match="distortion_coefficients has 5 values, equidistant needs 4"):
        calibration.read(path)


def test_undistort_points_inverts_the_fisheye_lens():
    """equidistant: the points undistorted by cv2.fisheye's model, projected back through the
    fisheye lens, land where they were; read as plumb_bob the same four numbers would not."""
    uv = np.array([[3.0, 4.0], [600.5, 450.25], [321.5, 238.25], [100.0, 400.0]])
    fisheye = Intrinsics.from_k(640, 480, K.k, FISHEYE_D, "equidistant")
    ideal = calibration.undistort_points(uv, fisheye)
    Km = np.array(K.k).reshape(3, 3)
    rays = np.c_[ideal, np.ones(len(uv))] @ np.linalg.inv(Km).T
    back, _ = cv2.fisheye.projectPoints(rays.reshape(-1, 1, 3), np.zeros(3), np.zeros(3), Km, np.array(FISHEYE_D))
    assert back.reshape(-1, 2) == pytest.approx(uv, abs=1e-6)
    assert ideal[2] == pytest.approx(uv[2], abs=1e-9)          # the principal point stays
    assert np.abs(ideal - uv).max() > 50                        # an equidistant lens: far from a pinhole
    as_plumb_bob = calibration.undistort_points(uv, Intrinsics.from_k(640, 480, K.k, FISHEYE_D))
    assert np.abs(as_plumb_bob - ideal).max() > 50
