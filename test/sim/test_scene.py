"""The PyBullet scene renders the robot and the target where our URDF kinematics and
core.camera.project say they are."""
import itertools
import math

import numpy as np
import pybullet as p
import pytest

from lvs_ros.core import tracking
from lvs_ros.core.camera import Intrinsics, project
from lvs_ros.core.fit import PAPER_JOINT_REGION_DEG
from lvs_ros.core.kinematics import OPTICAL_FRAMES, TIP_LINK
from lvs_ros.core.urdf_model import urdf_path
from lvs_ros.sim.scene import StereoScene, projection_matrix, sphere_image_centre

K = Intrinsics.from_vertical_fov(320, 240, 1.0)
PRESETS = ("hoap1", "paper")


@pytest.fixture(scope="module", params=PRESETS)
def scene(request):
    s = StereoScene(urdf_path(request.param), K, target_shape="sphere")
    yield s
    s.close()


def leg_poses():
    """(j, j3): the corners and the centre of the paper's joint region (section 2.3), with the
    redundant joint at a few values."""
    region = np.radians(PAPER_JOINT_REGION_DEG)
    corners = [np.array(c) for c in itertools.product(*region)]
    return [(region.mean(axis=1), 0.0)] + [(c, j3) for c, j3 in zip(corners, [0.0, 0.4, 0.8, 1.2] * 2)]


def camera_q(scene, j, j3, offset=(0.0, 0.0, 0.0)):
    """Joint angles of the leg at (j, j3) with both cameras fixating the tip, then turned by
    `offset` [rad] so that the tip lands away from the image centre."""
    m = scene.model
    a = m.fixation_angles(m.tip_position(j, j3)) + np.asarray(offset)
    return {**m.leg_angles(j, j3), **m.camera_angles(*a)}


def assert_centroid(blob, T, centre, radius):
    """The blob of a rendered sphere: its centroid within 0.3 px of the centre of the ellipse
    the sphere projects to, and so within 0.5 px of the projected centre plus the perspective
    offset between the two (which grows as (radius / distance)^2 off the optical axis)."""
    u, v, _ = project(T, K, centre)
    ue, ve = sphere_image_centre(T, K, centre, radius)
    assert abs(blob.u - ue) < 0.3 and abs(blob.v - ve) < 0.3, (blob, (ue, ve))
    assert abs(blob.u - u) < 0.5 + abs(ue - u) and abs(blob.v - v) < 0.5 + abs(ve - v), (blob, (u, v))


def test_projection_matrix_is_pybullets_for_a_centred_camera():
    ours = projection_matrix(K, 0.01, 10.0)
    theirs = p.computeProjectionMatrixFOV(np.degrees(K.vertical_fov), K.width / K.height, 0.01, 10.0)
    np.testing.assert_allclose(ours, theirs, atol=1e-6)


def test_pybullet_link_frames_are_our_forward_kinematics(scene):
    m = scene.model
    for (j, j3), offset in zip(leg_poses(), itertools.cycle([(0, 0, 0), (0.1, -0.2, 0.15)])):
        q = camera_q(scene, j, j3, offset)
        scene.set_joint_positions(q)
        np.testing.assert_allclose(scene.link_pose(TIP_LINK)[:3, 3], m.tip_position(j, j3), atol=1e-5)
        for side, frame in OPTICAL_FRAMES.items():
            np.testing.assert_allclose(scene.link_pose(frame), m.camera_pose(side, q), atol=1e-5)


def test_marker_centroid_is_the_projected_tip(scene):
    """Only the marker drawn: nothing of the leg in front of it (see test_marker_visible_...)."""
    m = scene.model
    scene.set_target(None)
    scene.show_links([TIP_LINK])
    try:
        offsets = itertools.cycle([(0, 0, 0), (0.25, 0.15, -0.2), (-0.2, -0.3, 0.25)])
        for (j, j3), offset in zip(leg_poses(), offsets):
            q = camera_q(scene, j, j3, offset)
            tip = m.tip_position(j, j3)
            for side, image in zip(("left", "right"), scene.render(q)):
                T = m.camera_pose(side, q)
                u, v, visible = project(T, K, tip)
                assert visible
                blob = tracking.find_blob(image, tracking.TIP_HSV)
                assert blob.found, (side, j, j3)
                assert_centroid(blob, T, tip, scene.marker_radius)
    finally:
        scene.show_links()


def test_target_centroid_is_the_projected_target(scene):
    """The red target at points spread over both images (the robot hidden so that it cannot
    occlude them; the target is no part of the URDF)."""
    m = scene.model
    rng = np.random.default_rng(7)
    j, j3 = leg_poses()[0]
    q = camera_q(scene, j, j3)
    scene.set_joint_positions(q)
    scene.show_links([])
    try:
        T_left = m.camera_pose("left", q)
        distance = np.linalg.norm(np.linalg.solve(T_left, np.append(m.tip_position(j, j3), 1))[:3])
        for _ in range(6):
            ray = np.array([rng.uniform(-0.5, 0.5), rng.uniform(-0.35, 0.35), 1.0])
            xyz = (T_left @ np.append(ray * distance * rng.uniform(0.7, 1.3) / np.linalg.norm(ray), 1))[:3]
            scene.set_target(xyz)
            for side, image in zip(("left", "right"), scene.render()):
                T = m.camera_pose(side, q)
                u, v, visible = project(T, K, xyz)
                blob = tracking.find_blob(image, tracking.TARGET_HSV)
                assert blob.found == visible, (side, blob, u, v)
                if visible and 8 < u < K.width - 8 and 8 < v < K.height - 8:
                    assert_centroid(blob, T, xyz, scene.target_radius)
    finally:
        scene.show_links()


def test_target_in_full_scene_and_hidden(scene):
    m = scene.model
    j, j3 = leg_poses()[0]
    q = camera_q(scene, j, j3)
    tip = m.tip_position(j, j3)
    # above the tip, toward the cameras: nothing of the robot in front of it
    cams = np.mean([m.camera_pose(s, q)[:3, 3] for s in ("left", "right")], axis=0)
    xyz = tip + 0.3 * (cams - tip)
    scene.set_target(xyz)
    for side, image in zip(("left", "right"), scene.render(q)):
        u, v, _ = project(m.camera_pose(side, q), K, xyz)
        blob = tracking.find_blob(image, tracking.TARGET_HSV)
        assert blob.found and abs(blob.u - u) < 0.5 and abs(blob.v - v) < 0.5
        assert blob.area > 20
    # behind the cameras, then far off to the side: out of view
    for xyz in (cams - 0.5 * (tip - cams), cams + np.array([0.0, 50.0, 0.0])):
        scene.set_target(xyz)
        for image in scene.render():
            assert not tracking.find_blob(image, tracking.TARGET_HSV).found
    scene.set_target(None)
    for image in scene.render():
        assert not tracking.find_blob(image, tracking.TARGET_HSV).found


def test_images_are_rgb_uint8_and_deterministic(scene):
    j, j3 = leg_poses()[0]
    q = camera_q(scene, j, j3)
    a = scene.render(q)
    b = scene.render(q)
    for x, y in zip(a, b):
        assert x.shape == (K.height, K.width, 3) and x.dtype == np.uint8
        np.testing.assert_array_equal(x, y)
    # the robot itself shows up neither as marker yellow nor as target red
    scene.set_target(None)
    scene.show_links([link for link in scene.link_index if link != TIP_LINK])
    try:
        for image in scene.render(q):
            assert not tracking.find_blob(image, tracking.TIP_HSV).found
            assert not tracking.find_blob(image, tracking.TARGET_HSV).found
            assert (image != 255).any()  # the robot is in view
    finally:
        scene.show_links()


@pytest.mark.parametrize("preset", ["hoap1", "paper"])
def test_ring_target_centroid_is_the_projected_point_and_leaves_the_marker_visible(preset):
    """The ring faces the cameras: unoccluded, its red centroid is the projection of its centre;
    with the tip marker at its centre, the marker is found there too (no mutual occlusion)."""
    with StereoScene(urdf_path(preset), K) as s:
        m = s.model
        j, j3 = leg_poses()[0]
        q = camera_q(s, j, j3)
        tip = m.tip_position(j, j3)
        s.set_target(tip)
        for side, image in zip(("left", "right"), s.render(q)):
            u, v, _ = project(m.camera_pose(side, q), K, tip)
            ring = tracking.find_blob(image, tracking.TARGET_HSV)
            marker = tracking.find_blob(image, tracking.TIP_HSV)
            assert ring.found and marker.found, side
            # the marker is found in the ring's hole; the shank still hides a part of it from
            # these cameras (test_marker_centroid_in_full_scene), so its centroid is a few px off
            assert abs(marker.u - u) < 4 and abs(marker.v - v) < 4, (side, marker, u, v)
        s.show_links([])
        cams = np.mean([m.camera_pose(x, q)[:3, 3] for x in ("left", "right")], axis=0)
        xyz = tip + 0.1 * (cams - tip)
        s.set_target(xyz)
        for side, image in zip(("left", "right"), s.render(q)):
            u, v, _ = project(m.camera_pose(side, q), K, xyz)
            ring = tracking.find_blob(image, tracking.TARGET_HSV)
            # the ring faces the midpoint of the two cameras, so each camera sees it slightly
            # tilted: perspective moves its centroid up to ~0.7 px off the projected centre
            assert abs(ring.u - u) < 1.0 and abs(ring.v - v) < 1.0, (side, ring, u, v)


def test_target_radius_defaults_to_the_marker():
    with StereoScene(urdf_path("hoap1"), K, target_shape="sphere") as s:
        assert s.target_radius == s.marker_radius > 0
    with StereoScene(urdf_path("hoap1"), K, target_radius=0.02, target_shape="sphere") as s:
        assert s.target_radius == 0.02
    with StereoScene(urdf_path("hoap1"), K) as s:
        assert s.target_shape == "ring" and s.target_radius == 2 * s.marker_radius
    with pytest.raises(ValueError, match="no room for the tip marker"):
        StereoScene(urdf_path("hoap1"), K, target_radius=0.01)


def full_and_marker_only(scene, q):
    """The marker's blob in the full scene and with the marker alone, for both cameras."""
    scene.set_target(None)
    full = scene.render(q)
    scene.show_links([TIP_LINK])
    try:
        alone = scene.render(q)
    finally:
        scene.show_links()
    return [(tracking.find_blob(a, tracking.TIP_HSV), tracking.find_blob(b, tracking.TIP_HSV))
            for a, b in zip(full, alone)]


def test_marker_found_in_full_scene(scene):
    """Over the paper's 3-DOF joint region (j3 = 0) both cameras find the marker with the whole
    robot drawn, with at least a fifth of its unoccluded blob: the servo needs the tip in both
    images (the shank may hide much of it, see the xfail below)."""
    region = np.radians(PAPER_JOINT_REGION_DEG)
    for j in [region.mean(axis=1)] + [np.array(c) for c in itertools.product(*region)]:
        q = camera_q(scene, j, 0.0)
        for blob, unoccluded in full_and_marker_only(scene, q):
            assert blob.found and blob.area >= unoccluded.area / 5, (j, blob, unoccluded)


def test_marker_centroid_in_full_scene(scene):
    """With the whole robot drawn, the marker centroid near the projected tip at the centre of
    the joint region. Not to sub-pixel: in this region the knee is above the tip, toward the
    cameras, and the shank still hides an edge of the marker (measured: up to 1.3 px for
    hoap1, 0.6 px for paper at 320x240); the servo's final 3-D error carries this bias."""
    m = scene.model
    j, j3 = leg_poses()[0]
    q = camera_q(scene, j, j3)
    for side, (blob, _) in zip(("left", "right"), full_and_marker_only(scene, q)):
        u, v, _ = project(m.camera_pose(side, q), K, m.tip_position(j, j3))
        assert abs(blob.u - u) < 2.0 and abs(blob.v - v) < 2.0, (side, blob, u, v)


def converged_poses(model, j3_deg=(0.0, 30.0, 60.0), random_per_j3=6, seed=8):
    """(label, q, tip) with the tip on its target and the cameras fixating the midpoint of
    start and target as `lvs demo` does: the three default demo runs, and random start/target
    pairs over Table 2's region (the sweep's draws: targets that leave at least MIN_VISIBLE of
    the tip marker in sight of both cameras) at each j3."""
    from lvs_ros.experiments.scenarios import DEFAULT_RUNS
    from lvs_ros.core.fit import PAPER_SPHERICAL_REGION
    from lvs_ros.core.simulate import sample_pairs
    from lvs_ros.core.visibility import MIN_VISIBLE

    def sp(s):
        return model.spherical_to_cartesian(s[0], math.radians(s[1]), math.radians(s[2]))
    cases = [(f"demo j3={d['j3_deg']:g}", math.radians(d["j3_deg"]), sp(d["start"]), sp(d["target"]))
             for d in DEFAULT_RUNS]
    rng = np.random.default_rng(seed)
    for j3d in j3_deg:
        pairs, _ = sample_pairs(model, math.radians(j3d), random_per_j3, rng, PAPER_SPHERICAL_REGION,
                                intrinsics=K, min_visible=MIN_VISIBLE)
        cases += [(f"random j3={j3d:g}", math.radians(j3d), pr.start_xyz, pr.target_xyz) for pr in pairs]
    out = []
    for label, j3, start, target in cases:
        j = model.inverse_kinematics(target, j3)
        q = {**model.leg_angles(j, j3), **model.camera_angles(*model.fixation_angles((start + target) / 2))}
        out.append((label, q, model.tip_position(j, j3)))
    return out


def test_tracked_tip_and_ring_centre_at_convergence():
    """The end of a servo run: tip marker in the ring's hole, the leg in front of parts of both.
    The tracked tip (find_sphere_hsv) within 1.0 px of the projected URDF tip point in every
    image, the ring centre (find_ring_hsv) within 0.6 px; at the demo poses within 0.5 and
    0.2 px, and the stereo pair's 3-D error (the tip triangulated minus the target
    triangulated: where a converged servo stops) under 1.5 mm. The plain centroid of the
    marker is off by more than 1 px in some of these images (the shank hides up to a tenth
    of it; 3 px and more where it hides more, targets the sweep no longer draws)."""
    from lvs_ros.bench.tip_bias import triangulate
    worst_centroid = 0.0
    with StereoScene(urdf_path("hoap1"), K) as s:
        m = s.model
        for label, q, tip in converged_poses(m):
            s.set_target(tip)
            points = {"tip": [], "ring": []}
            poses = [m.camera_pose(side, q) for side in ("left", "right")]
            for T, image in zip(poses, s.render(q)):
                u, v, visible = project(T, K, tip)
                assert visible, label
                hsv = tracking.to_hsv(image)
                marker = tracking.find_sphere_hsv(hsv, tracking.TIP_HSV, tracking.MIN_AREA, image)
                ring = tracking.find_ring_hsv(hsv, tracking.TARGET_HSV)
                centroid = tracking.find_blob_hsv(hsv, tracking.TIP_HSV, tracking.MIN_AREA, image)
                assert marker.found and ring.found, label
                tip_px, ring_px = math.hypot(marker.u - u, marker.v - v), math.hypot(ring.u - u, ring.v - v)
                demo = label.startswith("demo")
                assert tip_px < (0.5 if demo else 1.0), (label, marker, u, v)
                assert ring_px < (0.2 if demo else 0.6), (label, ring, u, v)
                worst_centroid = max(worst_centroid, math.hypot(centroid.u - u, centroid.v - v))
                points["tip"].append((marker.u, marker.v))
                points["ring"].append((ring.u, ring.v))
            if label.startswith("demo"):
                error = triangulate(poses, K, points["tip"]) - triangulate(poses, K, points["ring"])
                assert np.linalg.norm(error) < 1.5e-3, (label, error)
    assert worst_centroid > 1.0
