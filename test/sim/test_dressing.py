"""Scene dressing: the photo wall is rendered (textured, upright, with the parallax of its
distance, hidden by the leg), decoys are where core.camera.project puts them and move with sim
time, the light's parameters reach the renderer, and the defaults are today's image."""
import itertools

import cv2
import numpy as np
import pybullet as p
import pytest

from lvs_ros.core import tracking
from lvs_ros.core.camera import Intrinsics, project
from lvs_ros.core.fit import region_centre, spherical_region
from lvs_ros.core.urdf_model import urdf_path
from lvs_ros.experiments.scenarios import default_runs
from lvs_ros.sim.dressing import (COLOUR_PHOTOS, Distractor, DressingError, Lighting, Motion, SceneDressing,
                                  distractors_yaml, head_frame, load_image, parse_distractors)
from lvs_ros.sim.scene import StereoScene, sphere_image_centre, view_matrix

K = Intrinsics.from_vertical_fov(320, 240, 1.0)
SIDES = ("left", "right")


def pose(scene):
    """The leg at the middle of its region, both cameras fixating the region centre."""
    m = scene.model
    return {**m.leg_angles([0.0, 0.6, 1.4], 0.0), **m.camera_angles(*m.fixation_angles(region_centre(m)))}


def scene_with(**dressing):
    s = StereoScene(urdf_path("hoap1"), K, dressing=SceneDressing(**dressing))
    s.set_target(region_centre(s.model))
    return s


@pytest.fixture
def image_file(tmp_path):
    """A photo file: left half one colour, right half another, a black square at its centre
    (symmetric about the image's centre point, which is the wall's)."""
    def make(left=(40, 160, 90), right=(200, 60, 30), disc=0):
        rgb = np.zeros((300, 400, 3), np.uint8)
        rgb[:, :200], rgb[:, 200:] = left, right
        if disc:
            rgb[150 - disc:150 + disc, 200 - disc:200 + disc] = 0
        path = tmp_path / f"wall{len(list(tmp_path.iterdir()))}.png"
        cv2.imwrite(str(path), cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR))
        return str(path)
    return make


def test_default_dressing_is_todays_render_bit_for_bit():
    """SceneDressing() and no dressing render what getCameraImage gave with today's literal
    light (from behind the camera, white, ambient 0.65, diffuse 0.35, no specular)."""
    with StereoScene(urdf_path("hoap1"), K) as plain, scene_with() as dressed:
        plain.set_target(region_centre(plain.model))
        q = pose(plain)
        a, b = plain.render(q), dressed.render(q, t=3.0)
        for side, image, other in zip(SIDES, a, b):
            T = plain.camera_pose(side)
            _, _, rgba, _, _ = p.getCameraImage(
                K.width, K.height, viewMatrix=view_matrix(T),
                projectionMatrix=plain._projection, renderer=p.ER_TINY_RENDERER,
                flags=p.ER_NO_SEGMENTATION_MASK, lightDirection=(-T[:3, 2]).tolist(),
                lightColor=(1.0, 1.0, 1.0), shadow=0, lightAmbientCoeff=0.65,
                lightDiffuseCoeff=0.35, lightSpecularCoeff=0.0, physicsClientId=plain.client)
            today = np.asarray(rgba, np.uint8).reshape(K.height, K.width, 4)[:, :, :3]
            assert np.array_equal(image, today), side
            assert np.array_equal(other, today), side


def test_wall_is_the_textured_photo_upright(image_file):
    """Where no robot or target is, the image is the photo: the left half's colour on the
    left, the right half's on the right (TinyRenderer samples the texture)."""
    left, right = (40, 160, 90), (200, 60, 30)
    with scene_with(background=image_file(left, right)) as s:
        s.set_target(None)
        s.show_links([])
        for side, image in zip(SIDES, s.render(pose(s))):
            # lit facing the light: ambient + diffuse cos(angle) >= 0.97 of the texture colour
            for colour, patch in ((left, image[100:140, 20:60]), (right, image[100:140, 260:300])):
                mean = patch.reshape(-1, 3).mean(axis=0)
                assert np.all(np.abs(mean - np.array(colour) * 0.985) < 0.03 * 255), (side, mean, colour)
                assert patch.reshape(-1, 3).std(axis=0).max() < 2.0


def test_skimage_photo_background_fills_both_views():
    with StereoScene(urdf_path("hoap1"), K) as plain, scene_with(background="skimage:astronaut") as s:
        plain.set_target(region_centre(plain.model))
        for white, photo in zip(plain.render(pose(plain)), s.render(pose(s))):
            background = np.all(white == 255, axis=2)     # today's white world
            assert background.mean() > 0.5
            assert np.all(photo[background] == 255, axis=1).mean() < 0.02   # now the photo
            assert photo[background].std() > 30


def test_leg_and_marker_hide_the_wall():
    """Pixels of the tip marker (and of every robot or target pixel) are the same with the
    photo behind them as with the white world."""
    with StereoScene(urdf_path("hoap1"), K) as plain, scene_with(background="skimage:coffee") as s:
        plain.set_target(region_centre(plain.model))
        for side, white, photo in zip(SIDES, plain.render(pose(plain)), s.render(pose(s))):
            marker = tracking.threshold(tracking.to_hsv(white), tracking.TIP_HSV) > 0
            marker = cv2.erode(marker.astype(np.uint8), np.ones((3, 3), np.uint8)) > 0
            assert marker.sum() > 30, side
            assert np.array_equal(photo[marker], white[marker]), side
            robot = np.any(white != 255, axis=2)
            robot = cv2.erode(robot.astype(np.uint8), np.ones((3, 3), np.uint8)) > 0
            assert np.array_equal(photo[robot], white[robot]), side


@pytest.mark.parametrize("distance", [0.6, 1.2])
def test_wall_parallax_is_that_of_its_distance(image_file, distance):
    """The photo's centre (a black square) is imaged in each eye where core.camera.project puts
    the wall's centre: the disparity between the eyes is that of the wall's distance."""
    with scene_with(background=image_file(disc=12), background_distance=distance) as s:
        s.set_target(None)
        s.show_links([])
        frame = head_frame(s.model, region_centre(s.model))
        centre = frame[:3, 3] + distance * frame[:3, 2]
        found = {}
        for side, image in zip(SIDES, s.render(pose(s))):
            dark = np.all(image < 40, axis=2)
            v, u = np.nonzero(dark)
            assert len(u) > 20
            found[side] = (u.mean(), v.mean())
            pu, pv, visible = project(s.camera_pose(side), K, centre)
            assert visible
            # the texture is sampled at the nearest texel: within about half a texel
            assert abs(u.mean() - pu) < 0.75 and abs(v.mean() - pv) < 0.75, (side, found[side], (pu, pv))
        disparity = found["left"][0] - found["right"][0]
        expected = project(s.camera_pose("left"), K, centre)[0] - project(s.camera_pose("right"), K, centre)[0]
        assert abs(disparity - expected) < 1.0 and abs(expected) > 15.0


@pytest.mark.parametrize("robot", ["hoap1", "paper"])
def test_default_decoys_are_in_both_views_and_away_from_the_region(robot):
    """At the fixation of the region centre and, for hoap1, at those of lvs demo's three runs."""
    with StereoScene(urdf_path(robot), K, dressing=SceneDressing(distractors="default")) as s:
        m = s.model
        reg = spherical_region(m)
        region = np.array([m.spherical_to_cartesian(r, np.radians(a), np.radians(b))
                           for r in np.linspace(*reg["r"], 21) for a in np.linspace(*reg["phi_deg"], 29)
                           for b in np.linspace(*reg["psi_deg"], 23)])
        fixations = [region_centre(m)]
        if robot == "hoap1":      # lvs demo's robot (its runs are out of the paper chain's reach)
            fixations += [run.fixation_point(m) for run in default_runs(m)]
        shapes = [d.shape for d, _ in s.decoys]
        assert shapes == ["sphere", "ring", "patch"]
        ball = s.decoys[0][0]
        assert ball.rgba == (1.0, 1.0, 0.0, 1.0) and ball.size == s.marker_radius
        assert all(d.size == s.target_radius for d, _ in s.decoys[1:])
        for d, _ in s.decoys:
            clearance = np.min(np.linalg.norm(region - d.position(), axis=1))
            assert clearance > 1.4 * d.size and (robot != "hoap1" or clearance > 0.05), (d, clearance)
            for side, point in itertools.product(SIDES, fixations):
                T = m.camera_pose(side, m.camera_angles(*m.fixation_angles(point)))
                u, v, visible = project(T, K, d.position())
                depth = np.linalg.solve(T, np.append(d.position(), 1.0))[2]
                margin = K.fx * (d.size + 0.01) / depth    # the object's image radius and more
                assert visible and margin < u < K.width - margin and margin < v < K.height - margin, (d, side, u, v)


def test_decoy_ball_is_where_project_puts_it_and_moves_with_sim_time():
    ball = Distractor("sphere", (1.0, 1.0, 0.0, 1.0), 0.018, (0.30, 0.05, -0.12),
                      Motion((0.0, 1.0, 0.0), 0.03, 4.0))
    with scene_with(distractors=(ball,)) as s:
        s.show_links([])
        s.set_target(None)
        q = pose(s)
        for t in (0.0, 1.0, 2.5):
            centre = ball.position(t)
            for side, image in zip(SIDES, s.render(q, t=t)):
                blob = tracking.find_blob(image, tracking.TIP_HSV)
                ue, ve = sphere_image_centre(s.camera_pose(side), K, centre, ball.size)
                assert blob.found and abs(blob.u - ue) < 0.3 and abs(blob.v - ve) < 0.3, (t, side, blob, ue, ve)
        np.testing.assert_allclose(ball.position(1.0), (0.30, 0.08, -0.12))
        again = s.render(q, t=2.5)
        assert all(np.array_equal(a, b) for a, b in zip(again, s.render(q, t=2.5)))


def test_decoys_replaced_at_run_time_from_inline_yaml():
    with scene_with() as s:
        s.show_links([])
        s.set_target(None)
        q = pose(s)
        assert not tracking.find_blob(s.render(q)[0], tracking.TIP_HSV).found
        s.set_distractors("[{shape: sphere, rgba: [1, 1, 0, 1], size: 0.018, xyz: [0.3, 0.0, -0.1]}]")
        assert tracking.find_blob(s.render(q)[0], tracking.TIP_HSV).found
        s.set_distractors("none")
        assert not tracking.find_blob(s.render(q)[0], tracking.TIP_HSV).found


def test_distractors_yaml_round_trip():
    objects = (Distractor("sphere", (1.0, 1.0, 0.0, 1.0), 0.018, (0.3, 0.0, -0.1)),
               Distractor("ring", (1.0, 0.0, 0.0, 0.5), 0.036, (0.2, 0.1, -0.05), Motion((1.0, 0.0, 0.0), 0.02, 3.0)))
    text = distractors_yaml(objects)
    assert text.startswith("[") and "\n" not in text
    assert parse_distractors(text) == objects


def test_every_shape_renders():
    with scene_with() as s:
        s.show_links([])
        s.set_target(None)
        q = pose(s)
        for shape in ("sphere", "ring", "box", "patch"):
            s.set_distractors((Distractor(shape, (1.0, 0.0, 0.0, 1.0), 0.03, tuple(region_centre(s.model))),))
            blob = tracking.find_blob(s.render(q)[0], tracking.TARGET_HSV)
            assert blob.found, shape


def test_light_parameters_reach_the_renderer_and_drift_with_time():
    with scene_with() as base, scene_with(lighting=Lighting(ambient=0.3, diffuse=0.3)) as dim, \
            scene_with(lighting=Lighting(drift=(0.0, 0.2, 10.0))) as drifting, \
            scene_with(lighting=Lighting(color=(1.0, 0.5, 0.5), direction=(0.0, 0.0, 1.0))) as tinted:
        q = pose(base)
        lit = base.render(q)[0]
        robot = np.any(lit < 250, axis=2)
        assert dim.render(q)[0][robot].mean() < lit[robot].mean() - 20
        a, b = drifting.render(q, t=0.0)[0], drifting.render(q, t=2.5)[0]   # sin 0 and sin(pi/2)
        assert np.array_equal(a, lit)
        assert b[robot].mean() > a[robot].mean() + 5
        red = tinted.render(q)[0]
        assert red[robot][:, 1].mean() < red[robot][:, 0].mean() - 10


@pytest.mark.parametrize("name", COLOUR_PHOTOS)
def test_the_colour_photos_load_without_a_download(name):
    """(the venv has no pooch: scikit-image could not download one)"""
    image = load_image(f"skimage:{name}")
    assert image.dtype == np.uint8 and image.ndim == 3 and image.shape[2] == 3 and min(image.shape[:2]) >= 200
    assert np.abs(image[:, :, 0].astype(int) - image[:, :, 2]).mean() > 5     # colour, not grey


def test_bad_values_are_clear_errors(tmp_path):
    with pytest.raises(DressingError, match="nosuchphoto"):
        load_image("skimage:nosuchphoto")
    with pytest.raises(DressingError, match="missing.png"):
        load_image(str(tmp_path / "missing.png"))
    with pytest.raises(DressingError, match="missing.png"):
        StereoScene(urdf_path("hoap1"), K, dressing=SceneDressing(background=str(tmp_path / "missing.png")))
    with pytest.raises(DressingError, match="preset"):
        parse_distractors("clutter")
    bad = tmp_path / "bad.yaml"
    bad.write_text("- {shape: cone, size: 0.01, xyz: [0, 0, 0]}\n")
    with pytest.raises(DressingError, match=r"bad.yaml\[0\]: shape"):
        parse_distractors(str(bad))
    bad.write_text("- {shape: sphere, size: -1, xyz: [0, 0, 0]}\n")
    with pytest.raises(DressingError, match="size"):
        parse_distractors(str(bad))
    bad.write_text("- {shape: sphere, size: 0.01, xyz: [0, .nan, 0]}\n")
    with pytest.raises(DressingError, match="xyz"):
        parse_distractors(str(bad))
    with pytest.raises(DressingError, match="background_distance"):
        SceneDressing(background_distance=0.0)
    with pytest.raises(DressingError, match="far plane"):
        StereoScene(urdf_path("hoap1"), K, dressing=SceneDressing(background="skimage:coffee",
                                                                  background_distance=7.0))


def test_floor_texture_is_rendered_below_the_leg(image_file):
    """A floor alone: where today's image is white, the floor's colours (both halves of the
    photo) are seen, and the leg hides it as it hides the wall."""
    with StereoScene(urdf_path("hoap1"), K) as plain, scene_with(floor=image_file()) as s:
        plain.set_target(region_centre(plain.model))
        for white, image in zip(plain.render(pose(plain)), s.render(pose(s))):
            background = np.all(white == 255, axis=2)
            colours = image[background].astype(int)
            green = np.all(np.abs(colours - [40, 160, 90]) < 30, axis=1).mean()
            orange = np.all(np.abs(colours - [200, 60, 30]) < 30, axis=1).mean()
            assert green > 0.1 and orange > 0.1 and green + orange > 0.9, (green, orange)
            robot = cv2.erode((~background).astype(np.uint8), np.ones((3, 3), np.uint8)) > 0
            assert np.array_equal(image[robot], white[robot])
