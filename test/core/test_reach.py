"""core.reach: a stereo pair of raw image points triangulated into base_link, and a point's
distance from the leg's reachable set within the URDF's joint limits."""
import math

import numpy as np
import pytest

from lvs_ros.core import fit, reach, simulate
from lvs_ros.core.baselines import TriangulationError
from lvs_ros.core.camera import Intrinsics
from lvs_ros.core.tip_prior import project_distorted
from lvs_ros.sim.dressing import distractor_preset

PINHOLE = Intrinsics.from_vertical_fov(320, 240, 1.0)
LENS = Intrinsics(PINHOLE.width, PINHOLE.height, PINHOLE.fx, PINHOLE.fy, PINHOLE.cx, PINHOLE.cy,
                  (-0.25, 0.08, 0.001, -0.001, 0.0))


@pytest.fixture(scope="module")
def leg_reach(model):
    return reach.LegReach(model)


def looking_at(model, point, neck=(0.0, 0.0)):
    return model.camera_angles(*model.fixation_angles(np.asarray(point), neck), neck=neck)


def raw_points(poses, K, point):
    return tuple(project_distorted(T, K, point) for T in poses)


@pytest.mark.parametrize("K, tolerance", [(PINHOLE, 1e-9), (LENS, 2e-6)])
def test_triangulation_recovers_a_point_from_its_raw_projections(model, K, tolerance):
    centre = fit.region_centre(model)
    q = looking_at(model, centre + [0.01, -0.02, 0.015], neck=(0.1, -0.05))
    poses = reach.camera_poses(model, q)
    moved = []
    for offset in ([0, 0, 0], [0.06, 0.05, -0.05], [-0.07, -0.05, 0.06]):   # toward the corners
        p = centre + offset
        uv = raw_points(poses, K, p)
        moved.append(max(math.dist(a, b) for a, b in zip(uv, raw_points(poses, PINHOLE, p))))
        assert np.linalg.norm(reach.triangulate(poses, (K, K), uv) - p) < tolerance
    if K is LENS:   # the lens moved the image points: the undistortion is needed
        assert max(moved) > 1.0


@pytest.mark.parametrize("K", [PINHOLE, LENS])
def test_one_points_images_are_on_each_others_epipolar_lines_and_a_shifted_one_is_not(model, K):
    centre = fit.region_centre(model)
    poses = reach.camera_poses(model, looking_at(model, centre, neck=(0.1, -0.05)))
    for offset in ([0, 0, 0], [0.06, 0.05, -0.05], [-0.07, -0.05, 0.06]):
        uv = raw_points(poses, K, centre + offset)
        assert reach.epipolar_distance(poses, (K, K), uv) < 1e-4
    # a point 3 px lower in the right pinhole image than its true image: about 3 px off
    # (the epipolar lines run close to the rows)
    uv = raw_points(poses, PINHOLE, centre + [0.06, 0.05, -0.05])
    shifted = (uv[0], (uv[1][0], uv[1][1] + 3.0))
    assert reach.epipolar_distance(poses, (PINHOLE, PINHOLE), shifted) == pytest.approx(3.0, abs=0.3)


def test_parallel_rays_cannot_be_triangulated(model):
    q = model.camera_angles(0.0, 0.0, 0.3)
    poses = reach.camera_poses(model, q)
    with pytest.raises(TriangulationError):
        reach.triangulate(poses, (PINHOLE, PINHOLE), ((PINHOLE.cx, PINHOLE.cy),) * 2)


def test_the_grid_states_its_resolution(leg_reach):
    # every reachable tip is within `resolution` of the grid; at 5 deg on hoap1 some mm
    assert 1e-3 < leg_reach.resolution < 0.01
    rng = np.random.default_rng(7)
    angles = rng.uniform(leg_reach.limits[:, 0], leg_reach.limits[:, 1], (500, 4))
    assert max(leg_reach.distance(p) for p in leg_reach.tips(angles)) <= leg_reach.resolution + 1e-3
    # a finer grid has a smaller error
    finer = reach.LegReach(leg_reach.model, step=math.radians(4.0), samples=2000)
    assert finer.resolution < leg_reach.resolution


def test_the_sweeps_targets_are_within_reach_and_beyond_them_is_not(model, leg_reach):
    for j3_deg in (0.0, 30.0, 60.0):
        pairs, _ = simulate.sample_pairs(model, math.radians(j3_deg), 5, np.random.default_rng([0, int(j3_deg)]),
                                         fit.PAPER_SPHERICAL_REGION)
        for pair in pairs:
            assert leg_reach.distance(pair.target_xyz) <= leg_reach.resolution
            # in the target's direction from the hip, 0.2 m beyond the ball of the leg's length
            out = pair.target_xyz - model.hip_center
            beyond = model.hip_center + (fit.reach(model) + 0.2) * out / np.linalg.norm(out)
            assert 0.2 <= leg_reach.distance(beyond) <= 0.2 + leg_reach.resolution


def test_the_default_decoys_are_beyond_the_margin(model, leg_reach):
    # the `default` distractor preset puts every decoy out of the leg's reach (docs/sweep.md:
    # 41-82 mm): beyond a 30 mm margin, each of them
    marker = 0.018   # [m] hoap1.urdf's tip marker sphere; the ring is twice it (sim.scene)
    for decoy in distractor_preset("default", model, marker, 2.0 * marker):
        assert leg_reach.distance(decoy.xyz) > 0.03 + leg_reach.resolution


def test_a_nan_point_is_refused(leg_reach):
    with pytest.raises(ValueError, match="finite"):
        leg_reach.distance((0.1, float("nan"), 0.0))


def test_the_check_keeps_a_reachable_ring_and_says_why_it_drops_another(model, leg_reach):
    centre = fit.region_centre(model)
    q = looking_at(model, centre)
    poses = reach.camera_poses(model, q)
    check = reach.reach_check(leg_reach, poses, (LENS, LENS), 0.03)
    assert check(raw_points(poses, LENS, centre)) == ""
    out = centre - model.hip_center
    far = model.hip_center + (fit.reach(model) + 0.1) * out / np.linalg.norm(out)   # 0.1 m beyond
    why = check(raw_points(poses, LENS, far))
    assert why.startswith(f"a ring at ({far[0]:.3f}, {far[1]:.3f}, {far[2]:.3f}) m, ")
    assert "m beyond the leg's reach (target_reach_margin 0.03 m)" in why
