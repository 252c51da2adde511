"""core.camera: the focal lengths eq. 2 takes for a camera pair."""
import pytest

from lvs_ros.core.camera import Intrinsics, stereo_focal


def test_stereo_focal_is_the_mean_of_each_axis():
    left = Intrinsics(160, 120, 100.0, 110.0, 79.5, 59.5)
    right = Intrinsics(160, 120, 104.0, 112.0, 80.0, 60.0)
    assert stereo_focal(left, right) == pytest.approx((102.0, 111.0))
    same = Intrinsics.from_vertical_fov(160, 120, 1.0)
    assert stereo_focal(same, same) == (same.fx, same.fy)
