"""sensor_msgs/CameraInfo from a core.calibration.CameraCalibration, and the calibration a
stereo_camera publishes per eye: the file of its camera_info_url, else the pinhole of its
parameters (with the simulated lens distortion, when it is reported)."""
from __future__ import annotations

from sensor_msgs.msg import CameraInfo

from ..core import calibration
from ..core.calibration import CameraCalibration
from ..core.camera import Intrinsics


def camera_info(cal: CameraCalibration, stamp=None, frame_id: str = "") -> CameraInfo:
    """The CameraInfo of `cal` (binning 0, full-image ROI), stamped and framed as given."""
    info = CameraInfo(height=cal.height, width=cal.width, distortion_model=cal.distortion_model,
                      d=list(cal.d), k=list(cal.k), r=list(cal.r), p=list(cal.p))
    if stamp is not None:
        info.header.stamp = stamp
    info.header.frame_id = frame_id
    return info


def from_camera_info(msg) -> CameraCalibration:
    """The calibration a CameraInfo message holds (to write it to a file)."""
    return CameraCalibration(msg.width, msg.height, msg.k, msg.d, msg.distortion_model or "plumb_bob",
                             msg.r, msg.p, msg.header.frame_id or "camera")


def eye_calibration(side: str, url: str, pinhole: Intrinsics, d=(0.0,) * 5) -> CameraCalibration:
    """One eye's calibration: the file of `url` (which must be of the pinhole's width x height:
    the stream's size), or for an empty url the pinhole with distortion d. CalibrationError
    (a ValueError) naming the file and the field."""
    if not url:
        return CameraCalibration.from_intrinsics(pinhole, d, camera_name=side)
    path = calibration.resolve_url(url)
    cal = calibration.read(path)
    calibration.check_size(cal, pinhole.width, pinhole.height, path)
    return cal
