"""core.visibility: the ray tests against boxes, spheres and cylinders agree with point-in-shape
tests along the rays, and the tip marker's visible share behaves as geometry says."""
import math

import numpy as np
import pytest

from lvs_ros.core import fit, simulate
from lvs_ros.core import visibility as vis
from lvs_ros.core.kinematics import LegEyeModel
from lvs_ros.core.urdf_model import load_robot

MODEL = LegEyeModel(load_robot("hoap1"))


def _first_inside(o, d, inside, t_max=1.0, steps=4001):
    """Brute force: the first t on each ray o + t d with inside(point) (inf: none)."""
    t = np.linspace(0.0, t_max, steps)
    out = np.full(len(d), np.inf)
    for i, di in enumerate(d):
        hit = np.nonzero(inside(o + t[:, None] * di))[0]
        if len(hit):
            out[i] = t[hit[0]]
    return out


def _rays(n, rng):
    d = rng.normal(size=(n, 3)) * 0.2 + np.array([1.0, 0.0, 0.0])
    return d / np.linalg.norm(d, axis=1, keepdims=True)


@pytest.mark.parametrize("shape", ["sphere", "box", "cylinder"])
def test_ray_entry_matches_point_in_shape(shape):
    rng = np.random.default_rng(1)
    o = np.array([-0.3, 0.02, -0.01])
    d = _rays(200, rng)
    if shape == "sphere":
        c, r = np.array([0.1, 0.0, 0.0]), 0.08
        t = vis._sphere_entry(o, d, c, r)
        ref = _first_inside(o, d, lambda p: np.linalg.norm(p - c, axis=1) <= r)
    elif shape == "box":
        half = np.array([0.05, 0.08, 0.03])
        t = vis._box_entry(o - np.array([0.1, 0, 0]), d, half)
        ref = _first_inside(o, d, lambda p: np.all(np.abs(p - [0.1, 0, 0]) <= half, axis=1))
    else:
        r, h = 0.06, 0.05
        t = vis._cylinder_entry(o - np.array([0.1, 0, 0]), d, r, h)
        ref = _first_inside(o, d, lambda p: (np.hypot(p[:, 0] - 0.1, p[:, 1]) <= r) & (np.abs(p[:, 2]) <= h))
    hits = np.isfinite(ref)
    assert 20 < hits.sum() < 190              # both hits and misses are tested
    assert np.array_equal(np.isfinite(t), hits) or np.sum(np.isfinite(t) != hits) <= 2  # grazing rays
    both = hits & np.isfinite(t)
    assert np.allclose(t[both], ref[both], atol=1.0 / 4000 + 1e-9)


def test_ray_along_a_cylinder_axis_and_from_inside():
    d = np.array([[0.0, 0.0, 1.0], [0.0, 0.0, -1.0]])
    assert np.allclose(vis._cylinder_entry(np.array([0.0, 0.0, -1.0]), d, 0.1, 0.5), [0.5, np.inf])
    assert np.all(vis._cylinder_entry(np.array([0.2, 0.0, -1.0]), d, 0.1, 0.5) == np.inf)
    assert np.allclose(vis._box_entry(np.zeros(3), d, np.ones(3)), 0.0)   # inside: hit at once


def test_disc_pattern_fills_the_unit_disc():
    p = vis.disc_pattern(400)
    assert p.shape == (400, 2) and np.all(np.hypot(p[:, 0], p[:, 1]) <= 1.0)
    assert np.mean(np.hypot(p[:, 0], p[:, 1]) <= math.sqrt(0.5)) == pytest.approx(0.5, abs=0.01)


def test_marker_in_the_open_is_fully_visible_and_behind_the_shank_is_not():
    sight = vis.TipVisibility(MODEL)
    assert sight.marker_radius > 0 and sight.occluders
    # the leg stretched forward and down at j3 = 60 deg: nothing between the cameras and the tip
    j, j3 = np.radians([0.0, 20.0, 60.0]), math.radians(60.0)
    q = MODEL.camera_angles(*MODEL.fixation_angles(MODEL.tip_position(j, j3)))
    assert sight.fractions(j, j3, q) == (1.0, 1.0)
    # seen from 5 cm behind the knee along the shank, the knee hides the whole tip marker
    q.update(MODEL.leg_angles(j, j3))
    tip = MODEL.tip_position(j, j3)
    knee = MODEL.leg.frames(q)[-2][:3, 3]
    along = (tip - knee) / np.linalg.norm(tip - knee)
    poses = sight._poses(q)
    assert sight._sphere_fraction(poses, knee - 0.05 * along, tip, sight.marker_radius, sight.occluders) == 0.0
    # and from 5 cm beyond the tip, nothing is in front of it
    assert sight._sphere_fraction(poses, tip + 0.05 * along, tip, sight.marker_radius, sight.occluders) == 1.0


def test_sample_pairs_redraws_targets_the_leg_hides():
    rng = np.random.default_rng(0)
    why = {}
    pairs, rejected = simulate.sample_pairs(MODEL, 0.0, 10, rng, fit.PAPER_SPHERICAL_REGION,
                                            min_visible=0.9, rejections=why)
    assert why["hidden"] > 0 and rejected == sum(why.values())
    sight = vis.TipVisibility(MODEL)
    for p in pairs:
        q = MODEL.camera_angles(*MODEL.fixation_angles(0.5 * (p.start_xyz + p.target_xyz)))
        assert min(sight.fractions(p.target_joints, 0.0, q)) >= 0.9
    # without the test the same draws give pairs whose target is hidden
    plain, _ = simulate.sample_pairs(MODEL, 0.0, 10, np.random.default_rng(0), fit.PAPER_SPHERICAL_REGION)
    seen = [min(sight.fractions(p.target_joints, 0.0, MODEL.camera_angles(
        *MODEL.fixation_angles(0.5 * (p.start_xyz + p.target_xyz))))) for p in plain]
    assert min(seen) < 0.9
