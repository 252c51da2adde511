"""The stereo tracker for cluttered scenes: shape and stereo tests, ambiguity -> lost with a
reason, the window keeping the tracked feature beside a rival, a region of interest."""
import dataclasses
import math
import pathlib

import numpy as np
import pytest

from lvs_ros.core import stereo_tracking, tracking
from lvs_ros.core.stereo_tracking import SIDES

YELLOW, RED = (255, 230, 0), (255, 0, 0)
W, H = 200, 150
FINDERS = {"tip": (tracking.TIP_HSV, "sphere"), "target": (tracking.TARGET_HSV, "blob")}


def scene(tips=(), targets=(), clutter=()):
    import cv2
    image = np.full((H, W, 3), 255, np.uint8)
    for u, v, r in tips:
        cv2.circle(image, (u, v), r, YELLOW, -1)
    for u, v, r in targets:
        cv2.circle(image, (u, v), r, RED, -1)
    for pts in clutter:
        cv2.fillPoly(image, [np.array(pts, np.int32)], YELLOW)
    return image


def test_one_marker_is_found_sure_and_equals_the_plain_finder():
    image = scene([(60, 50, 8)], [(140, 90, 9)])
    out = stereo_tracking.StereoTracker(FINDERS).track(image, image)
    plain = tracking.find_sphere_hsv(tracking.to_hsv(image), tracking.TIP_HSV, image=image)
    assert out["tip"].found and out["tip"].confidence == (1.0, 1.0) and out["tip"].detail == ""
    assert (out["tip"].left.u, out["tip"].left.v) == pytest.approx((plain.u, plain.v), abs=1e-9)


def test_a_thin_or_ragged_blob_of_the_colour_is_no_marker():
    # a yellow sliver and a star: neither solid nor round; the marker is lost, not taken from them
    image = scene([], [(140, 90, 9)], clutter=[[(10, 10), (90, 14), (90, 18), (10, 14)],
                                                [(100, 30), (110, 60), (140, 64), (112, 74), (120, 110),
                                                 (100, 84), (80, 110), (88, 74), (60, 64), (90, 60)]])
    out = stereo_tracking.StereoTracker(FINDERS).track(image, image)
    assert not out["tip"].found and "no sphere" in out["tip"].detail


def test_two_plausible_markers_at_start_are_ambiguous():
    image = scene([(50, 50, 8), (150, 52, 8)], [(100, 110, 9)])
    out = stereo_tracking.StereoTracker(FINDERS).track(image, image)
    assert not out["tip"].found and out["tip"].confidence == (0.0, 0.0)
    assert out["tip"].detail.startswith("ambiguous")
    # a region of interest tells it where to look at start-up
    roi = stereo_tracking.StereoTracker(FINDERS, rois={"tip": (0, 0, 100, 150)}).track(image, image)
    assert roi["tip"].found and roi["tip"].left.u == pytest.approx(50.0, abs=0.5)


def test_rows_that_disagree_are_not_one_point():
    left, right = scene([(60, 40, 8)], [(140, 90, 9)]), scene([(60, 80, 8)], [(140, 90, 9)])
    out = stereo_tracking.StereoTracker(FINDERS).track(left, right)
    assert not out["tip"].found and "disagree" in out["tip"].detail
    assert out["target"].found


def test_rows_apart_on_the_epipolar_line_are_one_point_and_off_it_are_not():
    # rows 10 px apart (the two pans' perspective of an off-centre point at 640 px): the flat
    # test refuses the pair, the frame's epipolar distance (here 0 and 10 px) decides instead
    left, right = scene([(60, 40, 8)], [(140, 90, 9)]), scene([(60, 50, 8)], [(140, 90, 9)])
    assert not stereo_tracking.StereoTracker(FINDERS).track(left, right)["tip"].found
    on_line = stereo_tracking.StereoTracker(FINDERS).track(left, right, rows=lambda uv: 0.0)
    assert on_line["tip"].found and on_line["target"].found
    # the tip's pair 10 px off its epipolar line, the target's on it
    off_line = stereo_tracking.StereoTracker(FINDERS).track(
        left, right, rows=lambda uv: 10.0 if uv[0][1] < 60 else 0.0)
    assert not off_line["tip"].found and "disagree" in off_line["tip"].detail
    assert off_line["target"].found


def test_two_rings_pair_by_their_bead_radii_not_by_their_pixels():
    # one eye's ring group also holds a red blob joined to it (clutter in its pixel count)
    ring = stereo_tracking.Candidate(tracking.Blob(True, 100.0, 80.0, 5000.0), (70, 50, 60, 60), beads=16, radius=24.0)
    cluttered = dataclasses.replace(ring, blob=tracking.Blob(True, 101.0, 80.5, 14000.0), radius=25.0)
    config = stereo_tracking.StereoTrackerConfig()
    assert stereo_tracking.consistent(ring, cluttered, config)
    plain = [dataclasses.replace(c, radius=0.0) for c in (ring, cluttered)]
    assert not stereo_tracking.consistent(*plain, config)      # by their areas: 2.8 x apart
    assert not stereo_tracking.consistent(ring, dataclasses.replace(cluttered, radius=40.0), config)


def test_a_rival_far_from_the_tracked_marker_is_ignored_one_near_it_makes_it_lost():
    t = stereo_tracking.StereoTracker(FINDERS)
    image = scene([(60, 50, 8)], [(140, 90, 9)])
    assert t.track(image, image)["tip"].found
    far = scene([(62, 50, 8), (170, 130, 8)], [(140, 90, 9)])   # a decoy appears far off
    out = t.track(far, far)["tip"]
    assert out.found and out.left.u == pytest.approx(62.0, abs=0.5)
    # a decoy about as near the last position as the marker itself: lost, "ambiguous"
    near = scene([(52, 50, 8), (84, 50, 8)], [(140, 90, 9)])
    out = t.track(near, near)["tip"]
    assert not out.found and out.detail.startswith("ambiguous")


# Crops (76 x 74 px at (130, 62)) of the two eyes of a rendered frame before the chelsea photo
# (`lvs bench tracking --background skimage:chelsea --hsv default --poses 36 --seed 5`, pose
# 010_converged): with blob_tracker's default ranges the cat's fur joins some of the ring's
# beads. The target's true image points in the frames:
FUR_TRUTH = {"left": (171.521, 101.096), "right": (173.970, 100.962)}


def fur_frame(side):
    """The crop back in a white 320 x 240 frame (the size tests are fractions of the width)."""
    import cv2
    path = pathlib.Path(__file__).parent.parent / "data" / f"ring_chelsea_fur_{side}.png"
    crop = cv2.imread(str(path))[..., ::-1]
    frame = np.full((240, 320, 3), 255, np.uint8)
    frame[62:62 + crop.shape[0], 130:130 + crop.shape[1]] = crop
    return frame


# the bead fit as it was before the known bead count and the bead influence test
ANY_COUNT = stereo_tracking.StereoTrackerConfig(ring_beads=0, max_bead_influence=math.inf)


def test_a_ring_with_fur_among_its_beads_is_fitted_on_its_beads_not_off():
    images = [fur_frame(s) for s in ("left", "right")]
    # the bead homography alone takes the fur's cores: 2.3 px off in the left eye, 2.4 in the right
    finders = {"target": (tracking.TARGET_HSV, "ring")}
    plain = [stereo_tracking.candidates("ring", tracking.to_hsv(im), im, tracking.TARGET_HSV,
                                        dataclasses.replace(ANY_COUNT, max_ring_shift=math.inf)) for im in images]
    errors = [np.hypot(c[0].blob.u - FUR_TRUTH[s][0], c[0].blob.v - FUR_TRUTH[s][1]) for c, s in zip(plain, ("left", "right"))]
    assert min(errors) > 2.0
    # the known bead count labels the fur's cores by their angles and the residual loop drops
    # them: both eyes within 0.3 px
    out = stereo_tracking.StereoTracker(finders).track(*images)["target"]
    assert out.found
    assert max(math.hypot(b.u - FUR_TRUTH[s][0], b.v - FUR_TRUTH[s][1]) for b, s in zip((out.left, out.right), SIDES)) < 0.3
    # with any bead count, the right eye's bead that the fur pulls moves the centre by over
    # max_bead_influence: dropped, the fit redone on the others is right
    right = stereo_tracking.candidates("ring", tracking.to_hsv(images[1]), images[1], tracking.TARGET_HSV,
                                       dataclasses.replace(ANY_COUNT, max_bead_influence=0.5))
    assert len(right) == 1
    assert np.hypot(right[0].blob.u - FUR_TRUTH["right"][0], right[0].blob.v - FUR_TRUTH["right"][1]) < 0.3


# Crops (84 x 84 px at (90, 88)) of the two eyes of the graph demo's j3 = 30 deg run at its
# start (`lvs demo --background skimage:chelsea -p blob_tracker.robust:=true`, blob_tracker's
# default ranges; start j0..j2 [-39.4, 41.5, 103.0] deg, the cameras fixating the midpoint of
# the tip and the target): fur lies along the left eye's beads, and one bead's pull makes a
# fit of 17 beads the best one, its centre 2.6 px off. The target's true image points:
DEMO_TRUTH = {"left": (130.636, 129.759), "right": (133.725, 129.808)}


def demo_frame(side):
    import cv2
    path = pathlib.Path(__file__).parent.parent / "data" / f"ring_chelsea_demo_{side}.png"
    frame = np.full((240, 320, 3), 255, np.uint8)
    frame[88:172, 90:174] = cv2.imread(str(path))[..., ::-1]
    return frame


def test_the_rings_known_bead_count_corrects_a_fit_that_fur_pulls_off():
    images = [demo_frame(s) for s in ("left", "right")]
    finders = {"target": (tracking.TARGET_HSV, "ring")}

    def errors(config):
        out = stereo_tracking.StereoTracker(finders, config).track(*images)["target"]
        assert out.found
        return [math.hypot(b.u - DEMO_TRUTH[s][0], b.v - DEMO_TRUTH[s][1]) for b, s in zip((out.left, out.right), SIDES)]
    # any bead count: found, the left eye 2.6 px off (about 18 mm of depth): silently wrong
    assert errors(ANY_COUNT)[0] > 2.0
    # the simulation's ring has stereo_tracking.TARGET_RING_BEADS beads: N fixed, both eyes right
    assert max(errors(stereo_tracking.StereoTrackerConfig())) < 0.3


def test_a_clean_ring_has_no_clutter():
    import cv2
    image = np.full((H, W, 3), 255, np.uint8)
    for k in range(18):
        a = 2 * np.pi * k / 18
        cv2.circle(image, (int(round((100.3 + 30 * np.cos(a)) * 16)), int(round((75.6 + 30 * np.sin(a)) * 16))),
                   64, RED, -1, cv2.LINE_AA, 4)
    mask = tracking.threshold(tracking.to_hsv(image), tracking.TARGET_HSV)
    blob, centres = tracking.ring_bead_fit(mask)
    assert stereo_tracking.ring_clutter(mask, centres, blob, tracking.MIN_AREA) == ""
    # a ring of 18 beads: that count (the outline fallback off, so that the beads find it)
    config = stereo_tracking.StereoTrackerConfig(ring_beads=18, ring_outline=False)
    out = stereo_tracking.StereoTracker({"target": (tracking.TARGET_HSV, "ring")}, config).track(image, image)
    assert out["target"].found and (out["target"].left.u, out["target"].left.v) == pytest.approx((100.3, 75.6), abs=0.2)


def blurred_ring(cu, cv, sigma=1.5, quality=30, ring=30.0, bead=4.5):
    """A ring of 18 beads on a dark blue 320 x 240 frame, blurred and JPEG-compressed so that
    its beads merge (no bead homography holds)."""
    import cv2
    image = np.full((240, 320, 3), (40, 50, 110), np.uint8)
    for k in range(18):
        a = 2 * np.pi * k / 18
        cv2.circle(image, (int(round((cu + ring * np.cos(a)) * 16)), int(round((cv + ring * np.sin(a)) * 16))),
                   int(bead * 16), RED, -1, cv2.LINE_AA, 4)
    image = cv2.GaussianBlur(image, (0, 0), sigma)
    _, buf = cv2.imencode(".jpg", image[..., ::-1], [cv2.IMWRITE_JPEG_QUALITY, quality])
    return np.ascontiguousarray(cv2.imdecode(buf, cv2.IMREAD_COLOR)[..., ::-1])


def test_a_blurred_jpeg_ring_is_found_by_its_outline_from_both_eyes_only_when_asked_and_coarse():
    left, right = blurred_ring(150.3, 120.6), blurred_ring(156.8, 120.4)
    finders = {"target": (tracking.TARGET_HSV, "ring")}
    assert tracking.ring_bead_fit(tracking.threshold(tracking.to_hsv(left), tracking.TARGET_HSV)) is None
    # off by default: a point triangulated from two outline centres is millimetres off the
    # ring's centre, too coarse to converge on (docs/tracking.md)
    default = stereo_tracking.StereoTracker(finders).track(left, right)["target"]
    assert not default.found
    outlines = stereo_tracking.StereoTrackerConfig(ring_outline=True)
    out = stereo_tracking.StereoTracker(finders, outlines).track(left, right)["target"]
    assert out.found
    assert (out.left.u, out.left.v, out.right.u, out.right.v) == pytest.approx((150.3, 120.6, 156.8, 120.4), abs=0.5)
    # found, but reported coarse: confidence below 1 and the reason
    assert max(out.confidence) == stereo_tracking.OUTLINE_CONFIDENCE < 1.0
    assert out.detail == "coarse: ring outline"
    # an outline is no bead fit: it pairs only with an outline of about its size in the other eye
    other = stereo_tracking.StereoTracker(finders, outlines).track(left, blurred_ring(156.8, 120.4, ring=36.0))["target"]
    assert not other.found and "disagree" in other.detail
    one_eyed = np.full_like(right, (40, 50, 110))
    assert not stereo_tracking.StereoTracker(finders, outlines).track(left, one_eyed)["target"].found


def test_a_ring_found_by_its_beads_is_not_reported_coarse():
    import cv2
    image = np.full((240, 320, 3), 255, np.uint8)
    for k in range(16):
        a = 2 * np.pi * k / 16
        cv2.circle(image, (int(round((150.3 + 30 * np.cos(a)) * 16)), int(round((120.6 + 30 * np.sin(a)) * 16))),
                   64, RED, -1, cv2.LINE_AA, 4)
    config = stereo_tracking.StereoTrackerConfig(ring_outline=True)
    out = stereo_tracking.StereoTracker({"target": (tracking.TARGET_HSV, "ring")}, config).track(image, image)["target"]
    assert out.found and out.confidence == (1.0, 1.0) and out.detail == ""


def test_an_arc_or_a_disc_of_the_ring_colour_is_no_outline():
    import cv2
    config = stereo_tracking.StereoTrackerConfig()
    arc = np.zeros((240, 320), np.uint8)
    cv2.ellipse(arc, (150, 120), (30, 30), 0, 0, 180, 255, 8)   # half a ring: a gap of 180 deg
    disc = np.zeros((240, 320), np.uint8)
    cv2.circle(disc, (150, 120), 30, 255, -1)                    # no hole
    ring = np.zeros((240, 320), np.uint8)
    cv2.circle(ring, (150, 120), 30, 255, 8)
    assert stereo_tracking.ring_outline(arc, 320, config) is None
    assert stereo_tracking.ring_outline(disc, 320, config) is None
    assert stereo_tracking.ring_outline(ring, 320, config)[:3] == pytest.approx((150, 120, 30), abs=0.5)


def test_the_known_bead_count_is_the_simulated_targets():
    from lvs_ros.sim import scene
    assert stereo_tracking.TARGET_RING_BEADS == scene.RING_BEADS


# Crops (120 x 120 px at (44, 86)) of the same demo's j3 = 60 deg run at its start: fur strands
# cross the left eye's beads and spread its pixels beyond the beads' box. The true points:
DEMO60_TRUTH = {"left": (129.597, 139.456), "right": (129.026, 139.616)}


def framed(name: str, x: int, y: int, size=(320, 240)) -> list[np.ndarray]:
    """The left and right crops test/data/<name>_<side>.png back at (x, y) in white frames of
    size (width, height) (the size tests are fractions of the width)."""
    import cv2
    images = []
    for side in SIDES:
        crop = cv2.imread(str(pathlib.Path(__file__).parent.parent / "data" / f"{name}_{side}.png"))[..., ::-1]
        frame = np.full((size[1], size[0], 3), 255, np.uint8)
        frame[y:y + crop.shape[0], x:x + crop.shape[1]] = crop
        images.append(frame)
    return images


def test_a_ring_with_fur_across_its_beads_is_fitted_on_its_band():
    import cv2
    images = framed("ring_chelsea_demo60", 44, 86)
    # the fur: the left ring's pixels spread beyond RING_BOX_SLACK x its bead centres' box
    mask = tracking.threshold(tracking.to_hsv(images[0]), tracking.TARGET_HSV)
    _, centres = tracking.ring_bead_fit(mask, beads=stereo_tracking.TARGET_RING_BEADS)
    bx, by, bw, bh = cv2.boundingRect(cv2.findNonZero(mask))
    assert max(bw, bh) > stereo_tracking.RING_BOX_SLACK * np.ptp(centres, axis=0).max()
    out = stereo_tracking.StereoTracker({"target": (tracking.TARGET_HSV, "ring")}).track(*images)["target"]
    assert out.found
    assert max(math.hypot(b.u - DEMO60_TRUTH[s][0], b.v - DEMO60_TRUTH[s][1]) for b, s in zip((out.left, out.right), SIDES)) < 0.3


# Crops (48 x 48 px at (140, 89)) of the two eyes of a graph demo frame (`lvs demo --j3 0
# --background skimage:astronaut --distractors default --camera-effects realistic`, robust,
# tight ranges, tip prior 25 px, t = 2.467 s): the marker in front of the ring's beads, its
# yellow cut by their red and by the shank in the right eye. The sphere's true image centres,
# the prior (the tip's projection from the joint angles) and the URDF marker's image radii:
CUT_TRUTH = {"left": (164.073, 113.166), "right": (163.259, 112.846)}
CUT_PRIOR = ((164.054, 113.192), (163.242, 112.876))
CUT_RADII = (14.095, 14.804)
TIGHT_TIP = (tracking.HsvRange((21, 190, 100), (33, 255, 255)),)


def cut_frames():
    return framed("tip_cut_astronaut", 140, 89)


def test_a_marker_cut_by_red_beads_is_taken_within_the_prior_at_its_circle():
    images = cut_frames()
    tracker = stereo_tracking.StereoTracker({"tip": (TIGHT_TIP, "sphere")})
    # the right eye's blob fails the sphere's shape tests: without its size the prior cannot help
    out = tracker.track(*images, priors={"tip": (CUT_PRIOR, 25.0)})["tip"]
    assert not out.found and out.detail == "a sphere in the left image only"
    # with the marker's expected image size: the circle of its free contour, within 0.2 px (the
    # left eye's blob passes the usual tests: its circle, 0.69 px off, the blur and the red
    # beside it thin its tight-range pixels on that side)
    out = tracker.track(*images, priors={"tip": (CUT_PRIOR, 25.0, CUT_RADII)})["tip"]
    assert out.found and out.detail == stereo_tracking.CUT_DETAIL and out.confidence == (1.0, 1.0)
    error = [math.hypot(b.u - CUT_TRUTH[s][0], b.v - CUT_TRUTH[s][1]) for b, s in zip((out.left, out.right), SIDES)]
    assert error[1] < 0.2 and error[0] < 0.8


@pytest.mark.parametrize("prior", [
    (CUT_PRIOR, 25.0, (2.0 * CUT_RADII[0], 2.0 * CUT_RADII[1])),             # twice the marker's size
    (CUT_PRIOR, 25.0, (0.6 * CUT_RADII[0], 0.6 * CUT_RADII[1])),             # too small
    (((134.0, 113.0), (133.0, 113.0)), 25.0, CUT_RADII),                     # the prior 30 px aside
], ids=["too large", "too small", "beyond the radius"])
def test_a_cut_blob_is_not_the_marker_unless_of_its_size_within_the_prior(prior):
    out = stereo_tracking.StereoTracker({"tip": (TIGHT_TIP, "sphere")}).track(*cut_frames(), priors={"tip": prior})["tip"]
    assert not out.found


def test_the_looser_test_is_for_a_disc_cut_not_for_any_blob_of_the_colour():
    import cv2

    def star(image, inner):
        points = [(100 + r * math.cos(a), 100 + r * math.sin(a))
                  for a, r in zip(np.linspace(0, 2 * math.pi, 16, endpoint=False), [14, inner] * 8)]
        cv2.fillPoly(image, [np.array(points, np.int32)], YELLOW)
    # stars and a ring of the marker's colour and size where the prior puts the marker: no marker
    for draw in (lambda im: star(im, 4), lambda im: star(im, 8),
                 lambda im: (cv2.circle(im, (100, 100), 14, YELLOW, -1), cv2.circle(im, (100, 100), 10, (255,) * 3, -1))):
        image = np.full((240, 320, 3), 255, np.uint8)
        draw(image)
        out = stereo_tracking.StereoTracker({"tip": (TIGHT_TIP, "sphere")}).track(
            image, image, priors={"tip": (((100.0, 100.0), (100.0, 100.0)), 25.0, (14.0, 14.0))})["tip"]
        assert not out.found and out.detail.startswith("no sphere")


# Crops (112 x 96 px at (292, 253)) of a rendered 640 x 480 start frame of the photo sweep (j3 =
# 0, pair 13: the astronaut wall, the default decoys, the realistic effects): the right eye sees
# a sliver of the marker beside the thigh (227 px of the 1700 of its disc), its free contour
# 116 deg. The sphere's true image centres, the prior and the URDF marker's image radii:
SHANK_TRUTH = {"left": (340.107, 302.062), "right": (353.823, 301.586)}
SHANK_PRIOR = ((340.047, 301.878), (353.723, 301.406))
SHANK_RADII = (23.594, 23.374)
COARSE = stereo_tracking.StereoTrackerConfig(row_tolerance=8.0, min_separation=40.0, coarse_tip=True)


def shank_frames():
    return framed("tip_shank_astronaut", 292, 253, (640, 480))


def test_a_marker_mostly_behind_the_shank_is_found_coarse_and_only_with_coarse_tip():
    images, prior = shank_frames(), {"tip": (SHANK_PRIOR, 50.0, SHANK_RADII)}
    off = stereo_tracking.StereoTracker({"tip": (TIGHT_TIP, "sphere")}, dataclasses.replace(COARSE, coarse_tip=False))
    out = off.track(*images, priors=prior)["tip"]
    assert not out.found and out.detail == "a sphere in the left image only"
    out = stereo_tracking.StereoTracker({"tip": (TIGHT_TIP, "sphere")}, COARSE).track(*images, priors=prior)["tip"]
    assert out.found and out.detail == stereo_tracking.COARSE_DETAIL
    # coarse: the servo moves on it, never converges on it (lvs_controller's min_converge_confidence 1)
    assert out.confidence == (stereo_tracking.COARSE_CONFIDENCE,) * 2
    error = errors(out, SHANK_TRUTH)
    assert error[0] < 0.3 and error[1] < 2.0     # measured 0.08 and 1.48 px


# Crops (112 x 96 px at (222, 250)) of the start frame of the photo sweep's pair 37 at j3 = 0
# (as above): in the right eye the ring's beads hide most of the marker and leave a solid
# piece of it (434 px of its 2098 px disc) whose centroid is 16 px off its centre.
PART_TRUTH = {"left": (271.157, 298.531), "right": (281.394, 299.041)}
PART_PRIOR = ((271.325, 298.326), (281.529, 298.831))
PART_RADII = (25.568, 25.841)


def test_a_solid_piece_of_a_hidden_marker_is_no_whole_one_and_is_found_coarse():
    images = framed("tip_part_astronaut", 222, 250, (640, 480))
    piece = [c for c in stereo_tracking.candidates("sphere", tracking.to_hsv(images[1]), images[1], TIGHT_TIP, COARSE)
             if math.hypot(c.blob.u - PART_TRUTH["right"][0], c.blob.v - PART_TRUTH["right"][1]) < 30]
    # without the marker's expected size it passes the sphere's tests, its centroid far off
    assert len(piece) == 1 and not piece[0].coarse
    assert math.hypot(piece[0].blob.u - PART_TRUTH["right"][0], piece[0].blob.v - PART_TRUTH["right"][1]) > 10
    assert piece[0].blob.area < stereo_tracking.WHOLE_SHARE * math.pi * PART_RADII[1] ** 2
    # with it: a part of the marker, found by the circle of its free contour, coarse
    out = stereo_tracking.StereoTracker({"tip": (TIGHT_TIP, "sphere")}, COARSE).track(
        *images, priors={"tip": (PART_PRIOR, 50.0, PART_RADII)})["tip"]
    assert out.found and out.detail == stereo_tracking.COARSE_DETAIL
    assert max(errors(out, PART_TRUTH)) < 1.0
    # without coarse_tip it is lost, never taken at its centroid
    out = stereo_tracking.StereoTracker({"tip": (TIGHT_TIP, "sphere")}, dataclasses.replace(COARSE, coarse_tip=False)).track(
        *images, priors={"tip": (PART_PRIOR, 50.0, PART_RADII)})["tip"]
    assert not out.found and out.detail == "a sphere in the left image only"


@pytest.mark.parametrize("prior", [
    (SHANK_PRIOR, 50.0),                                                      # no expected size
    (SHANK_PRIOR, 50.0, (1.5 * SHANK_RADII[0], 1.5 * SHANK_RADII[1])),       # too large
    (SHANK_PRIOR, 50.0, (0.6 * SHANK_RADII[0], 0.6 * SHANK_RADII[1])),       # too small
    (((280.0, 302.0), (294.0, 301.0)), 50.0, SHANK_RADII),                   # the prior 60 px aside
], ids=["no size", "too large", "too small", "beyond the radius"])
def test_a_sliver_is_no_coarse_marker_unless_of_its_size_within_the_prior(prior):
    out = stereo_tracking.StereoTracker({"tip": (TIGHT_TIP, "sphere")}, COARSE).track(
        *shank_frames(), priors={"tip": prior})["tip"]
    assert not out.found


def test_coarse_tip_takes_no_star_or_ring_of_the_marker_colour():
    import cv2
    # a star's contour is on no circle over 90 deg; a ring of the colour has a hole
    for draw in (lambda im: cv2.fillPoly(im, [np.array([(100 + r * math.cos(a), 100 + r * math.sin(a)) for a, r in
                                                        zip(np.linspace(0, 2 * math.pi, 16, endpoint=False),
                                                            [14, 6] * 8)], np.int32)], YELLOW),
                 lambda im: (cv2.circle(im, (100, 100), 14, YELLOW, -1), cv2.circle(im, (100, 100), 10, (255,) * 3, -1))):
        image = np.full((240, 320, 3), 255, np.uint8)
        draw(image)
        out = stereo_tracking.StereoTracker({"tip": (TIGHT_TIP, "sphere")}, dataclasses.replace(COARSE, row_tolerance=4.0)).track(
            image, image, priors={"tip": (((100.0, 100.0), (100.0, 100.0)), 25.0, (14.0, 14.0))})["tip"]
        assert not out.found and out.detail.startswith("no sphere")


# Crops (112 x 112 px at (215, 92)) of a rendered 640 x 480 frame of the same sweep (j3 = 0,
# pair 13, the tip at its target): a decoy ball behind the marker touches it in both eyes, one
# blob of the marker's colour. The sphere's true image centres, the prior and the radii:
DECOY_TRUTH = {"left": (289.392, 148.095), "right": (271.388, 152.471)}
DECOY_PRIOR = ((289.58, 148.665), (271.66, 152.963))
DECOY_RADII = (33.996, 32.328)


def decoy_frames():
    return framed("tip_decoy_astronaut", 215, 92, (640, 480))


def errors(out, truth):
    return [math.hypot(b.u - truth[s][0], b.v - truth[s][1]) for b, s in zip((out.left, out.right), SIDES)]


def test_a_marker_touching_a_decoy_ball_is_never_taken_with_the_decoy_and_is_found_coarse():
    images, tracker = decoy_frames(), lambda cfg: stereo_tracking.StereoTracker({"tip": (TIGHT_TIP, "sphere")}, cfg)
    # without the marker's expected size: the blob of both is taken, its point pulled to the decoy
    out = tracker(COARSE).track(*images, priors={"tip": (DECOY_PRIOR, 50.0)})["tip"]
    assert out.found and min(errors(out, DECOY_TRUTH)) > 10.0
    # with it: a blob larger than the marker is not the marker (lost), or, coarse_tip, its own circle
    prior = {"tip": (DECOY_PRIOR, 50.0, DECOY_RADII)}
    out = tracker(dataclasses.replace(COARSE, coarse_tip=False)).track(*images, priors=prior)["tip"]
    assert not out.found and out.detail.startswith("no sphere")
    out = tracker(COARSE).track(*images, priors=prior)["tip"]
    assert out.found and out.detail == stereo_tracking.MERGED_DETAIL
    assert out.confidence == (stereo_tracking.COARSE_CONFIDENCE,) * 2
    assert max(errors(out, DECOY_TRUTH)) < 0.3     # measured 0.02 and 0.15 px


JUMP = dataclasses.replace(stereo_tracking.StereoTrackerConfig(), target_max_jump=30.0)


def test_the_target_does_not_jump_to_a_decoy_found_while_it_is_lost():
    t = stereo_tracking.StereoTracker(FINDERS, JUMP)
    assert t.track(*[scene([(60, 50, 8)], [(140, 90, 9)])] * 2)["target"].found
    # the true target gone, a decoy of its shape 80 px away: lost, with the distance
    decoy = scene([(60, 50, 8)], [(60, 110, 9)])
    out = t.track(decoy, decoy)["target"]
    assert not out.found
    assert out.detail == "a blob 82 px from the target's last position (target_max_jump 30 px)"
    assert not t.track(decoy, decoy)["target"].found          # every frame, not once
    # the true target back: found again
    back = scene([(60, 50, 8)], [(141, 90, 9), (60, 110, 9)])
    out = t.track(back, back)["target"]
    assert out.found and out.left.u == pytest.approx(141.0, abs=0.5)
    # moved on purpose: reset() forgets where it was
    t.track(decoy, decoy)
    t.reset()
    out = t.track(decoy, decoy)["target"]
    assert out.found and out.left.u == pytest.approx(60.0, abs=0.5)
    # off (the default): the decoy is taken at once
    t = stereo_tracking.StereoTracker(FINDERS)
    t.track(*[scene([(60, 50, 8)], [(140, 90, 9)])] * 2)
    assert t.track(decoy, decoy)["target"].found


def test_when_the_cameras_move_the_targets_last_position_moves_with_them():
    moved = []

    def reproject(points, then, now):
        moved.append((then, now))
        shift = 100.0 * (now[0] - then[0])    # a pan of 0.4 rad moves the image 40 px left
        return [(u - shift, v) for u, v in points]
    t = stereo_tracking.StereoTracker(FINDERS, JUMP, reproject=reproject)
    assert t.track(*[scene([(60, 50, 8)], [(140, 90, 9)])] * 2, view=(0.0,))["target"].found
    # the eyes panned: the target is 40 px left where reproject puts it; a decoy that stayed
    # at the old image position is 40 px from there
    panned = scene([(60, 50, 8)], [(100, 90, 9)])
    out = t.track(panned, panned, view=(0.4,))["target"]
    assert out.found and out.left.u == pytest.approx(100.0, abs=0.5) and moved == [((0.0,), (0.4,))]
    assert t.track(panned, panned, view=(0.4,))["target"].found and len(moved) == 1   # same view: not moved again
    decoy = scene([(60, 50, 8)], [(140, 90, 9)])
    t.track(decoy, decoy, view=(0.4,))
    assert not t.track(decoy, decoy, view=(0.4,))["target"].found
    # a move it cannot follow (no reproject, or reproject says None): the position is forgotten
    t = stereo_tracking.StereoTracker(FINDERS, JUMP)
    t.track(*[scene([(60, 50, 8)], [(140, 90, 9)])] * 2, view=(0.0,))
    assert t.track(panned, panned, view=(0.4,))["target"].found
HOLD = dataclasses.replace(JUMP, target_hold=True)


def test_a_still_target_hidden_in_one_eye_is_held_while_the_other_eye_sees_it_there():
    t = stereo_tracking.StereoTracker(FINDERS, HOLD)
    both = scene([(60, 50, 8)], [(140, 90, 9)])
    hidden = scene([(60, 50, 8)])                      # the leg in front of it in the right eye
    first = t.track(both, both, view=(0.0,))["target"]
    assert first.found and first.detail == ""
    out = t.track(both, hidden, view=(0.0,))["target"]
    assert out.found and out.confidence == (1.0, 1.0)
    assert out.detail == "held: its last confident position, hidden in the right image"
    assert (out.right.u, out.right.v) == (first.right.u, first.right.v)
    assert out.left.u == pytest.approx(first.left.u, abs=0.1)
    assert t.track(both, hidden, view=(0.0,))["target"].found      # as long as it stays so
    # not held: the cameras moved since it was seen, the seeing eye finds it elsewhere, a ring
    # near the anchor in the hidden eye too (another thing, or the target moved), or the
    # rule off
    assert not t.track(both, hidden, view=(0.1,))["target"].found
    t = stereo_tracking.StereoTracker(FINDERS, HOLD)
    t.track(both, both, view=(0.0,))
    moved = scene([(60, 50, 8)], [(143, 90, 9)])
    assert not t.track(moved, hidden, view=(0.0,))["target"].found
    t = stereo_tracking.StereoTracker(FINDERS, HOLD)
    t.track(both, both, view=(0.0,))
    elsewhere = scene([(60, 50, 8)], [(150, 100, 9)])     # no stereo pair with the left one
    assert not t.track(both, elsewhere, view=(0.0,))["target"].found
    t = stereo_tracking.StereoTracker(FINDERS, JUMP)
    t.track(both, both, view=(0.0,))
    assert not t.track(both, hidden, view=(0.0,))["target"].found
    # without the cameras' angles (no view) nothing says they did not move: not held
    t = stereo_tracking.StereoTracker(FINDERS, HOLD)
    t.track(both, both)
    assert not t.track(both, hidden)["target"].found


def perspective_ring(H, ring=30.0, bead=5.0, sigma=1.5, quality=30, bg=(40, 50, 110), S=4):
    """A 16-bead ring about (160, 120) of a plane, imaged by the homography H (plane pixels to
    image pixels), supersampled S x, blurred and JPEG-compressed; and the true image of its centre."""
    import cv2
    canvas = np.full((240 * S, 320 * S, 3), bg, np.uint8)
    shift = (S - 1) / 2.0   # pixel centres: image x is canvas S x + shift
    for k in range(16):
        a = 2 * np.pi * k / 16
        centre = (S * (160.0 + ring * np.cos(a)) + shift, S * (120.0 + ring * np.sin(a)) + shift)
        cv2.circle(canvas, (int(round(centre[0] * 16)), int(round(centre[1] * 16))), int(bead * S * 16), RED, -1, cv2.LINE_AA, 4)
    T = np.array([[S, 0, shift], [0, S, shift], [0, 0, 1.0]])
    warped = cv2.warpPerspective(canvas, T @ H @ np.linalg.inv(T), (320 * S, 240 * S), flags=cv2.INTER_LINEAR, borderValue=bg)
    image = cv2.GaussianBlur(cv2.resize(warped, (320, 240), interpolation=cv2.INTER_AREA), (0, 0), sigma)
    _, buf = cv2.imencode(".jpg", image[..., ::-1], [cv2.IMWRITE_JPEG_QUALITY, quality])
    t = H @ [160.0, 120.0, 1.0]
    return np.ascontiguousarray(cv2.imdecode(buf, cv2.IMREAD_COLOR)[..., ::-1]), t[:2] / t[2]


def tilted(tilt, du, f=250.0):
    """The homography of the plane of a 320 x 240 frontal image turned by tilt [rad] about its
    vertical axis through (160, 120), moved du px right, seen by a camera of focal length f px."""
    K = np.array([[f, 0, 160], [0, f, 120], [0, 0, 1.0]])
    R = np.array([[math.cos(tilt), 0, math.sin(tilt)], [0, 1, 0], [-math.sin(tilt), 0, math.cos(tilt)]])
    A = np.array([[1 / f, 0, -160 / f], [0, 1 / f, -120 / f], [0, 0, 0]])
    return K @ (R @ A + np.array([[0, 0, du / f], [0, 0, 0.0], [0, 0, 1.0]]))


def test_a_merged_ring_seen_at_a_slant_is_found_by_its_concentric_edges_not_its_circle():
    # blur and JPEG merge the beads (no bead homography); turned by 0.6 and 0.5 rad the
    # outline circle's centre is pixels off the image of the ring's centre, the centre from the
    # ellipses of the band's two edges (core.tracking.concentric_centre) is not
    (left, l_truth), (right, r_truth) = perspective_ring(tilted(0.6, 30.0)), perspective_ring(tilted(0.5, 20.0))
    config = stereo_tracking.StereoTrackerConfig(ring_outline=True)
    for image, truth in ((left, l_truth), (right, r_truth)):
        mask = tracking.threshold(tracking.to_hsv(image), tracking.TARGET_HSV)
        assert tracking.ring_bead_fit(mask) is None
        circle = stereo_tracking.ring_outline(mask, 320, config)
        assert math.dist(circle[:2], truth) > 1.0
        point, why = stereo_tracking.ring_conic_centre(image, mask, circle[:2], circle[2])
        assert why == "" and math.dist(point, truth) < 0.5
    out = stereo_tracking.StereoTracker({"target": (tracking.TARGET_HSV, "ring")}, config).track(left, right)["target"]
    assert out.found and out.detail == "coarse: ring outline" and max(out.confidence) < 1.0
    assert math.dist((out.left.u, out.left.v), l_truth) < 0.5 and math.dist((out.right.u, out.right.v), r_truth) < 0.5


def test_a_disc_a_c_or_two_unrelated_ellipses_have_no_concentric_ring_centre():
    import cv2
    image = np.full((240, 320, 3), (40, 50, 110), np.uint8)

    def refused(mask):
        rgb = image.copy()
        rgb[mask > 0] = RED
        rgb = cv2.GaussianBlur(rgb, (0, 0), 1.0)
        return stereo_tracking.ring_conic_centre(rgb, mask, (150.0, 120.0), 30.0)
    disc = np.zeros((240, 320), np.uint8)
    cv2.circle(disc, (150, 120), 34, 255, -1)
    c_shape = np.zeros((240, 320), np.uint8)
    cv2.ellipse(c_shape, (150, 120), (30, 30), 0, 140, 360, 255, 8)     # a gap of 140 deg
    unrelated = np.zeros((240, 320), np.uint8)
    cv2.ellipse(unrelated, (150, 120), (40, 34), 0, 0, 360, 255, -1)
    cv2.ellipse(unrelated, (154, 118), (31, 25), 25, 0, 360, 0, -1)    # a hole of another centre
    for mask, why in ((disc, "no inner"), (c_shape, "edge off its ellipse"), (unrelated, "not concentric")):
        point, reason = refused(mask)
        assert point is None and why in reason, reason
    # the same band, concentric: taken
    ring = np.zeros((240, 320), np.uint8)
    cv2.circle(ring, (150, 120), 30, 255, 10)
    point, reason = refused(ring)
    assert reason == "" and point == pytest.approx((150, 120), abs=0.1)


def test_an_outline_leaves_out_a_patch_of_its_colour_joined_to_the_ring():
    import cv2
    image, truth = perspective_ring(tilted(0.3, 0.0))
    # a red patch touching the ring's lower side (a photo's red joined to the ring's pixels)
    cv2.rectangle(image, (152, 146), (168, 178), RED, -1)
    mask = tracking.threshold(tracking.to_hsv(image), tracking.TARGET_HSV)
    outline = stereo_tracking.ring_outline(mask, 320, stereo_tracking.StereoTrackerConfig())
    assert outline is not None and np.count_nonzero(outline[3]) < np.count_nonzero(mask)
    assert math.dist(outline[:2], truth) < 2.5
    point, why = stereo_tracking.ring_conic_centre(image, outline[3], outline[:2], outline[2])
    assert why == "" and math.dist(point, truth) < 0.5


def beyond_reach_right_of(u_max):
    """A stand-in for core.reach.reach_check: the pairs whose left point is right of u_max are
    "beyond the leg's reach"."""
    return lambda uv: f"a blob at u = {uv[0][0]:.0f} px, beyond the leg's reach" if uv[0][0] > u_max else ""


def test_a_target_beyond_reach_is_no_candidate_before_the_start_up_or_the_jump_rule():
    check = {"target": beyond_reach_right_of(100)}
    decoy_only = scene([(60, 50, 8)], [(140, 90, 9)])      # the one consistent pair: beyond reach
    t = stereo_tracking.StereoTracker(FINDERS, JUMP)
    out = t.track(decoy_only, decoy_only, reach=check)["target"]
    assert not out.found and out.detail == "a blob at u = 140 px, beyond the leg's reach"
    assert t.anchor is None and t.last["target"] is None   # nothing anchored on it
    # the true target appears beside the decoy: taken as the one candidate left, at once
    both = scene([(60, 50, 8)], [(140, 90, 9), (60, 110, 9)])
    out = t.track(both, both, reach=check)["target"]
    assert out.found and out.confidence == (1.0, 1.0) and out.left.u == pytest.approx(60.0, abs=0.5)
    assert t.anchor is not None and t.anchor[0][0][0] == pytest.approx(60.0, abs=0.5)
    # tracked, then only the decoy in view: lost (here the jump rule says so first), not taken
    assert not t.track(decoy_only, decoy_only, reach=check)["target"].found
    # without the check (the default) the same decoy is taken at start-up, sure
    out = stereo_tracking.StereoTracker(FINDERS).track(decoy_only, decoy_only)["target"]
    assert out.found and out.confidence == (1.0, 1.0)


def bead_ring(image, centre, radius, bead, count=16, squash=(1.0, 0.9), skip=(), phase=0.3):
    """Draws `count` red beads (radius `bead` px, anti-aliased, sub-pixel) evenly round an
    ellipse (the circle of `radius` squashed by an affine map, whose image of the centre is the
    ellipse's centre) of centre `centre` into image; skip: bead indices left out."""
    import cv2
    for k in range(count):
        if k in skip:
            continue
        a = phase + 2 * np.pi * k / count
        u, v = centre[0] + squash[0] * radius * np.cos(a), centre[1] + squash[1] * radius * np.sin(a)
        cv2.circle(image, (int(round(u * 16)), int(round(v * 16))), int(round(bead * 16)), RED, -1, cv2.LINE_AA, 4)
    return image


RING_FINDERS = {"target": (tracking.TARGET_HSV, "ring")}


def ring_candidates(image, config=None):
    return stereo_tracking.candidates("ring", tracking.to_hsv(image), image, tracking.TARGET_HSV,
                                      config or stereo_tracking.StereoTrackerConfig())


def test_two_rings_whose_beads_touch_are_both_found_from_the_beads_of_their_group():
    image = np.full((240, 320, 3), 255, np.uint8)
    target, decoy = (120.3, 120.6), (180.3, 105.6)     # a decoy farther off: smaller beads
    bead_ring(image, target, 30.0, 5.0)
    bead_ring(image, decoy, 24.0, 4.0, phase=0.1)
    mask = tracking.threshold(tracking.to_hsv(image), tracking.TARGET_HSV)
    assert tracking.components(mask)[0] == 2          # one group of both rings' beads
    found = ring_candidates(image)
    assert len(found) == 2
    errors = sorted(min(math.dist((c.blob.u, c.blob.v), p) for c in found) for p in (target, decoy))
    assert errors[1] < 0.3
    # the same rings apart (in the other eye) are found one by one, at the same points
    apart = np.full((240, 320, 3), 255, np.uint8)
    bead_ring(apart, target, 30.0, 5.0)
    bead_ring(apart, (decoy[0] + 12, decoy[1]), 24.0, 4.0, phase=0.1)
    assert min(math.dist((c.blob.u, c.blob.v), target) for c in ring_candidates(apart)) < 0.3


def test_a_ring_with_beads_under_a_yellow_disc_is_found_from_the_others():
    import cv2
    image = bead_ring(np.full((240, 320, 3), 255, np.uint8), (150.4, 119.7), 30.0, 5.0)
    # the marker in front of three beads (and of part of two more), touching a decoy ring too
    cv2.circle(image, (150 + 30, 120), 14, YELLOW, -1)
    bead_ring(image, (150.4 + 30 + 24 + 6, 119.7 + 8), 24.0, 4.0, phase=0.1)
    tip = tracking.threshold(tracking.to_hsv(image), tracking.TIP_HSV)
    hidden = sum(tip[int(round(119.7 + 27 * np.sin(0.3 + 2 * np.pi * k / 16))),
                     int(round(150.4 + 30 * np.cos(0.3 + 2 * np.pi * k / 16)))] > 0 for k in range(16))
    assert hidden == 3
    found = ring_candidates(image)
    assert min(math.dist((c.blob.u, c.blob.v), (150.4, 119.7)) for c in found) < 0.3


def test_a_ring_of_another_bead_count_beside_a_ring_or_clutter_is_refused():
    import cv2
    # 17 beads (of the target's 16) with a red patch joined to them: no ring, split or whole
    image = bead_ring(np.full((240, 320, 3), 255, np.uint8), (150.4, 119.7), 30.0, 5.6, count=17)
    cv2.rectangle(image, (178, 100), (200, 112), RED, -1)
    assert ring_candidates(image) == []
    # the split takes a ring of the known count only
    assert ring_candidates(image, stereo_tracking.StereoTrackerConfig(ring_beads=17)) != []


def test_a_split_leaves_no_ring_when_part_of_another_is_left_beside_it():
    # the beads of a ring and 8 beads of another (the rest of it hidden, as the target behind
    # the leg beside a decoy ring) in one group: the split takes neither, either could be the
    # target; both rings whole: both
    def split(skip):
        image = bead_ring(np.full((240, 320, 3), 255, np.uint8), (120.3, 120.6), 30.0, 5.0)
        bead_ring(image, (180.3, 105.6), 24.0, 4.0, phase=0.1, skip=skip)
        mask = tracking.threshold(tracking.to_hsv(image), tracking.TARGET_HSV)
        assert tracking.components(mask)[0] == 2
        return stereo_tracking._split_ring(mask, stereo_tracking.StereoTrackerConfig())
    assert split((12, 13, 14, 15, 0, 1, 2, 3)) == []
    assert [round(b.u, 1) for b, *_ in split(())] == [120.3, 180.3]


PIECED = stereo_tracking.StereoTrackerConfig(pieced_rings=True)


def test_with_pieced_rings_a_ring_hidden_in_part_beside_another_is_a_coarse_candidate_too():
    # the group above (a whole ring and 8 beads of another): both, the part coarse, each at
    # its centre; the stereo test and the reach check then tell which is the target
    image = bead_ring(np.full((240, 320, 3), 255, np.uint8), (120.3, 120.6), 30.0, 5.0)
    bead_ring(image, (180.3, 105.6), 24.0, 4.0, phase=0.1, skip=(12, 13, 14, 15, 0, 1, 2, 3))
    assert ring_candidates(image) == []
    found = sorted(ring_candidates(image, PIECED), key=lambda c: c.blob.u)
    assert [c.coarse for c in found] == [False, True] and found[0].beads == 16 and 6 <= found[1].beads <= 8
    assert math.dist((found[0].blob.u, found[0].blob.v), (120.3, 120.6)) < 0.3
    assert math.dist((found[1].blob.u, found[1].blob.v), (180.3, 105.6)) < 0.5


def shank_across(image, ends, width=12):
    """A blue bar (the shank) drawn across image from ends[0] to ends[1] [px]."""
    import cv2
    cv2.line(image, *[(int(u), int(v)) for u, v in ends], (40, 60, 200), width)
    return image


def test_a_ring_the_shank_cuts_in_two_is_pieced_from_its_parts_only_with_pieced_rings():
    centre = (150.4, 119.7)
    frames = [shank_across(bead_ring(np.full((240, 320, 3), 255, np.uint8), (centre[0] + du, centre[1]), 30.0, 5.0),
                           ((100 + du, 144), (200 + du, 95)), width=24) for du in (0.0, -6.0)]
    assert ring_candidates(frames[0]) == []           # two parts, neither a ring alone
    (one,) = ring_candidates(frames[0], PIECED)
    assert one.pieced and not one.coarse and one.beads >= stereo_tracking.PIECED_MIN_BEADS
    assert math.dist((one.blob.u, one.blob.v), centre) < 0.3
    out = stereo_tracking.StereoTracker(RING_FINDERS, PIECED).track(*frames)["target"]
    assert out.found and out.confidence == (1.0, 1.0) and out.detail == stereo_tracking.PIECED_DETAIL
    off = stereo_tracking.StereoTracker(RING_FINDERS).track(*frames)["target"]
    assert not off.found and off.detail.startswith("no ring")


def test_beads_of_two_rings_cut_apart_piece_no_ring_of_another_size():
    # the shank across a ring and a smaller decoy ring: their parts' beads lie on no one ring
    image = bead_ring(np.full((240, 320, 3), 255, np.uint8), (110.4, 119.7), 30.0, 5.0)
    bead_ring(image, (196.3, 119.6), 22.0, 3.8, phase=0.1)
    shank_across(image, ((60, 121), (260, 117)))
    found = ring_candidates(image, PIECED)
    assert ring_candidates(image) == [] and any(c.pieced for c in found)
    assert all(min(math.dist((c.blob.u, c.blob.v), p) for p in ((110.4, 119.7), (196.3, 119.6))) < 0.5
               for c in found)


def merged_ring(cu, cv, skip=(), sigma=1.0, quality=80):
    """The target's ring of 16 beads on a dark blue 320 x 240 frame, blurred and JPEG-compressed
    (chroma halved) as the `realistic` camera effects do, so that its beads merge in the colour
    mask; skip: bead indices left out."""
    import cv2
    image = bead_ring(np.full((240, 320, 3), (40, 50, 110), np.uint8), (cu, cv), 30.0, 5.0, squash=(1.0, 1.0),
                      skip=skip)
    image = cv2.GaussianBlur(image, (0, 0), sigma)
    _, buf = cv2.imencode(".jpg", image[..., ::-1], [cv2.IMWRITE_JPEG_QUALITY, quality])
    return np.ascontiguousarray(cv2.imdecode(buf, cv2.IMREAD_COLOR)[..., ::-1])


def test_beads_merged_by_blur_and_jpeg_part_again_on_their_chroma_and_give_the_ring():
    left, right = merged_ring(150.3, 120.6), merged_ring(156.8, 120.4)
    assert ring_candidates(left) == [] and ring_candidates(right) == []
    config = stereo_tracking.StereoTrackerConfig(bead_contrast=0.85)
    out = stereo_tracking.StereoTracker(RING_FINDERS, config).track(left, right)["target"]
    assert out.found and out.confidence == (1.0, 1.0) and out.detail == ""
    assert (out.left.u, out.left.v, out.right.u, out.right.v) == pytest.approx((150.3, 120.6, 156.8, 120.4), abs=0.3)
    # its area is the colour mask's, as a ring found by the plain mask in the other eye counts it
    mask = tracking.threshold(tracking.to_hsv(left), tracking.TARGET_HSV)
    assert out.left.area == pytest.approx(np.count_nonzero(mask), rel=0.05)


def test_a_ring_touching_a_large_dark_red_thing_is_parted_from_it_on_its_chroma():
    import cv2
    # a dark red cup behind the ring (in the target's colour range: saturated, darker), the
    # ring's lower beads on it: one group of the colour, too large for a ring
    image = np.full((240, 320, 3), 255, np.uint8)
    cv2.rectangle(image, (20, 148), (300, 235), (120, 12, 10), -1)
    bead_ring(image, (150.3, 120.6), 30.0, 4.5)
    assert ring_candidates(image) == []
    found = ring_candidates(image, stereo_tracking.StereoTrackerConfig(bead_contrast=0.85))
    assert len(found) == 1 and math.dist((found[0].blob.u, found[0].blob.v), (150.3, 120.6)) < 0.3


def test_a_ring_parted_on_its_chroma_must_keep_ten_beads():
    config = stereo_tracking.StereoTrackerConfig(bead_contrast=0.85)
    assert ring_candidates(merged_ring(150.3, 120.6, skip=(0, 1, 2)), config) != []
    # half of it (the rest hidden, or merged with a decoy ring across it) fits within the rms
    # but is poorly determined: not taken
    half = merged_ring(150.3, 120.6, skip=tuple(range(8)))
    assert ring_candidates(half, config) == []


def test_a_still_targets_points_are_the_mean_of_its_last_finds_restarted_when_it_moves():
    def frames(du, dv=0.0):
        return [bead_ring(np.full((240, 320, 3), 255, np.uint8), (150.3 + du + e, 119.6 + dv), 30.0, 5.0)
                for e in (0.0, -7.0)]
    config = dataclasses.replace(stereo_tracking.StereoTrackerConfig(), target_average=4, target_average_radius=2.0)
    tracker, plain = stereo_tracking.StereoTracker(RING_FINDERS, config), stereo_tracking.StereoTracker(RING_FINDERS)
    seen, raw = [], []
    for du in (0.4, -0.4, 0.4, -0.4, 0.4, -0.4):     # the fit flipping by 0.8 px from frame to frame
        seen.append(tracker.track(*frames(du), view=(0.1,))["target"].left.u)
        raw.append(plain.track(*frames(du), view=(0.1,))["target"].left.u)
    assert max(raw) - min(raw) > 0.7
    assert seen[0] == raw[0] and abs(seen[-1] - 0.5 * (max(raw) + min(raw))) < 0.05
    assert max(seen[3:]) - min(seen[3:]) < 0.05      # the last 4 finds' mean holds still
    # moved by 5 px (more than the radius): the new find's own point at once, the mean from there
    moved = tracker.track(*frames(5.0), view=(0.1,))["target"].left.u
    assert moved == plain.track(*frames(5.0), view=(0.1,))["target"].left.u
    # another view: no mean across the two
    other = tracker.track(*frames(5.4), view=(0.2,))["target"].left.u
    assert other == plain.track(*frames(5.4), view=(0.2,))["target"].left.u


def test_a_tip_hidden_in_one_image_is_predicted_there_from_its_prior_and_last_offset():
    tips = {"tip": (tracking.TIP_HSV, "sphere")}
    on = stereo_tracking.StereoTracker(tips, stereo_tracking.StereoTrackerConfig(tip_predict=True))
    off = stereo_tracking.StereoTracker(tips)

    def frame(du, hidden=False, seen_drift=0.0):
        left, right = scene(tips=[(100 + du, 120, 12)]), scene(tips=() if hidden else [(90 + du, 120, 12)])
        # the prior 1.5 px left of and 0.5 px below the marker in each image (a model a little off)
        prior = {"tip": (((98.5 + du - seen_drift, 120.5), (88.5 + du, 120.5)), 30.0, (12.0, 12.0))}
        return (left, right), prior
    for tracker in (on, off):
        out = tracker.track(*frame(0)[0], priors=frame(0)[1])["tip"]
        assert out.found and out.confidence == (1.0, 1.0)
    # the marker 10 px on, hidden in the right image: predicted there at its prior + its offset
    images, prior = frame(10, hidden=True)
    assert off.track(*images, priors=prior)["tip"].detail == "a sphere in the left image only"
    out = on.track(*images, priors=prior)["tip"]
    assert out.found and out.confidence == (stereo_tracking.COARSE_CONFIDENCE,) * 2
    assert out.detail == f"{stereo_tracking.PREDICTED_DETAIL} right image"
    assert math.hypot(out.right.u - 100.0, out.right.v - 120.0) < 0.05
    assert (out.left.u, out.left.v) == pytest.approx((110.0, 120.0), abs=0.05)
    # the seen image's find off its prior by 5 px more than it was: the model no longer holds
    assert not on.track(*frame(20, hidden=True, seen_drift=5.0)[0], priors=frame(20, True, 5.0)[1])["tip"].found
    # a point predicted outside the right image: out of its view, not hidden there
    left = scene(tips=[(30, 120, 12)])
    edge = {"tip": (((28.5, 120.5), (-81.5, 120.5)), 30.0, (12.0, 12.0))}
    assert not on.track(left, scene(), priors=edge)["tip"].found
    # predicted for PREDICT_FRAMES frames after both images last found it, then lost
    for k in range(stereo_tracking.PREDICT_FRAMES - 3):
        assert on.track(*frame(10, hidden=True)[0], priors=frame(10, True)[1])["tip"].found
    out = on.track(*frame(10, hidden=True)[0], priors=frame(10, True)[1])["tip"]
    assert not out.found and out.detail == "a sphere in the left image only"
