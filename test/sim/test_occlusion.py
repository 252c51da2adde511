"""What core.visibility computes from the URDF is what PyBullet renders: the share of the tip
marker left in sight, and the ring target's centre where beads nearer the camera look larger."""
import math

import numpy as np
import pytest

from lvs_ros.core import fit, simulate, tracking
from lvs_ros.core.camera import project
from lvs_ros.core.kinematics import LegEyeModel
from lvs_ros.core.urdf_model import load_robot, urdf_path
from lvs_ros.core.visibility import TipVisibility
from lvs_ros.sim.scene import StereoScene

K = simulate.default_intrinsics()
MODEL = LegEyeModel(load_robot("hoap1"))


@pytest.fixture(scope="module")
def scene():
    s = StereoScene(urdf_path("hoap1"), K)
    s.set_target(None)
    yield s
    s.close()


def _marker_pixels(image):
    hsv = tracking.to_hsv(image)
    return int(np.count_nonzero(tracking.threshold(hsv, tracking.TIP_HSV)))


def test_visible_share_is_the_rendered_share(scene):
    """At j3 = 0 the shank often hides part of the marker from the right camera: over random
    pairs' targets the geometric share is within 0.08 of the rendered pixel share (the marker
    rendered alone is the whole), and both see the hidden cases."""
    sight = TipVisibility(MODEL)
    pairs, _ = simulate.sample_pairs(MODEL, 0.0, 8, np.random.default_rng(3), fit.PAPER_SPHERICAL_REGION)
    shares = []
    for p in pairs:
        q = MODEL.camera_angles(*MODEL.fixation_angles(0.5 * (p.start_xyz + p.target_xyz)))
        geometric = sight.fractions(p.target_joints, 0.0, q)
        q.update(MODEL.leg_angles(p.target_joints, 0.0))
        scene.show_links(None)
        seen = scene.render(q)
        scene.show_links(["tip_marker"])
        whole = scene.render(q)
        for side, g in enumerate(geometric):
            rendered = _marker_pixels(seen[side]) / _marker_pixels(whole[side])
            shares.append((g, rendered))
    scene.show_links(None)
    g, r = np.array(shares).T
    assert np.max(np.abs(g - r)) < 0.08, shares
    assert g.min() < 0.7 and r.min() < 0.7      # the case matters: some targets are hidden


def test_ring_centre_with_larger_near_beads():
    """The end pose of graph sweep run j3 = 60 pair 9 (before the bead test by depth and shape):
    the right camera sees the ring's near side larger, its beads were dropped as 'merged' and the
    ring centre came out 1.8 px off (the servo converged 12 mm off). Now within 0.25 px."""
    s = StereoScene(urdf_path("hoap1"), K)
    try:
        target = np.array([0.171366, -0.119842, -0.038559])
        q = {"j0_hip_yaw": -0.9903, "j1_hip_pitch": 0.1242, "j3_hip_rotation": math.radians(60.0),
             "j2_knee_pitch": 1.1837, "camera_tilt": 1.0933, "left_camera_pan": 0.2146,
             "right_camera_pan": 0.0041}
        s.set_joint_positions(q)
        s.set_target(target)
        for side, image in zip(("left", "right"), s.render(q)):
            ring = tracking.find_ring_hsv(tracking.to_hsv(image), tracking.TARGET_HSV)
            u, v, _ = project(s.camera_pose(side), K, target)
            assert ring.found
            assert math.hypot(ring.u - u, ring.v - v) < 0.25, (side, ring, u, v)
    finally:
        s.close()
