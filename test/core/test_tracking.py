"""Colour-blob centroids: sub-pixel accuracy, min_area, the red hue wrap, the URDF's colours."""
import math
import xml.etree.ElementTree as ET

import cv2
import numpy as np
import pytest

from lvs_ros.core import tracking
from lvs_ros.core.tracking import Blob, HsvRange
from lvs_ros.core.urdf_model import urdf_path

YELLOW = (255, 230, 0)   # the URDF marker, rgba 1.0 0.9 0.0
RED = (255, 0, 0)
WHITE = (255, 255, 255)


def disc_image(width, height, discs, background=WHITE, supersample=8):
    """An anti-aliased image: each disc (u, v, radius [px], rgb) is drawn with its exact pixel
    coverage (sampled supersample^2 times per pixel; pixel centres at integer u, v)."""
    s = supersample
    ys, xs = (np.mgrid[0:height * s, 0:width * s] + 0.5) / s - 0.5
    image = np.empty((height, width, 3))
    image[:] = background
    for u, v, r, rgb in discs:
        cover = (((xs - u) ** 2 + (ys - v) ** 2) <= r * r).reshape(height, s, width, s).mean(axis=(1, 3))
        image += cover[..., None] * (np.asarray(rgb, float) - image)
    return np.clip(np.round(image), 0, 255).astype(np.uint8)


def urdf_colours(preset):
    """name -> rgb (0..255) of the URDF's materials."""
    root = ET.parse(urdf_path(preset)).getroot()
    return {m.get("name"): tuple(round(255 * float(c)) for c in m.find("color").get("rgba").split()[:3])
            for m in root.findall("material")}


@pytest.mark.parametrize("background", [WHITE, (140, 140, 153), (51, 51, 64)])
@pytest.mark.parametrize("radius", [3.0, 5.5, 9.0])
def test_subpixel_centroid_of_an_antialiased_disc(background, radius):
    rng = np.random.default_rng(int(radius * 10) + background[0])
    for _ in range(5):
        u, v = rng.uniform(20.0, 40.0, 2)
        image = disc_image(64, 60, [(u, v, radius, YELLOW)], background)
        blob = tracking.find_blob(image, tracking.TIP_HSV)
        assert blob.found
        assert abs(blob.u - u) < 0.05 and abs(blob.v - v) < 0.05, (blob, u, v)
        assert blob.area == pytest.approx(math.pi * radius ** 2, rel=0.03)


def test_binary_centroid_without_subpixel_refinement():
    image = disc_image(64, 60, [(30.3, 27.8, 6.0, YELLOW)])
    blob = tracking.find_blob(image, tracking.TIP_HSV, subpixel=False)
    mask = tracking.threshold(tracking.to_hsv(image), tracking.TIP_HSV)
    m = cv2.moments(mask, binaryImage=True)
    assert blob.area == m["m00"] == np.count_nonzero(mask)
    assert (blob.u, blob.v) == pytest.approx((m["m10"] / m["m00"], m["m01"] / m["m00"]), abs=1e-9)
    assert abs(blob.u - 30.3) < 0.3 and abs(blob.v - 27.8) < 0.3


def test_sharp_edges_give_the_binary_centroid():
    """An aliased (unsmoothed) blob, as TinyRenderer draws: sub-pixel refinement changes nothing."""
    image = np.full((40, 50, 3), 255, np.uint8)
    cv2.circle(image, (20, 17), 6, YELLOW, thickness=-1, lineType=cv2.LINE_8)
    a = tracking.find_blob(image, tracking.TIP_HSV)
    b = tracking.find_blob(image, tracking.TIP_HSV, subpixel=False)
    assert (a.u, a.v, a.area) == pytest.approx((b.u, b.v, b.area), abs=1e-9)
    assert (a.u, a.v) == pytest.approx((20.0, 17.0), abs=1e-9)


def test_largest_blob_wins_and_blob_at_the_image_border():
    image = disc_image(80, 60, [(15.2, 20.7, 3.0, YELLOW), (50.6, 30.1, 7.0, YELLOW)])
    blob = tracking.find_blob(image, tracking.TIP_HSV)
    assert blob.u == pytest.approx(50.6, abs=0.05) and blob.v == pytest.approx(30.1, abs=0.05)
    # cut by the border: found, the centroid of the visible part, finite
    image = disc_image(40, 40, [(1.0, 20.0, 6.0, YELLOW)])
    blob = tracking.find_blob(image, tracking.TIP_HSV)
    assert blob.found and 0.0 < blob.u < 3.0 and math.isfinite(blob.v)


def test_not_found_below_min_area():
    image = disc_image(40, 40, [(20.0, 20.0, 1.6, YELLOW)])   # about 8 px^2
    assert tracking.find_blob(image, tracking.TIP_HSV, min_area=4.0).found
    small = tracking.find_blob(image, tracking.TIP_HSV, min_area=30.0)
    assert small == Blob(False, small.u, small.v, 0.0) and math.isnan(small.u) and math.isnan(small.v)
    empty = tracking.find_blob(np.full((30, 30, 3), 255, np.uint8), tracking.TIP_HSV)
    assert not empty.found and math.isnan(empty.u) and math.isnan(empty.v) and empty.area == 0.0


@pytest.mark.parametrize("rgb", [(255, 0, 0), (255, 0, 40), (255, 40, 0), (200, 0, 20)])
def test_red_hue_wraps_through_zero(rgb):
    """Red on either side of h = 0 (h 175 and h 5) is found by the one wrapping range."""
    h = int(cv2.cvtColor(np.array([[rgb]], np.uint8), cv2.COLOR_RGB2HSV)[0, 0, 0])
    image = disc_image(50, 50, [(24.4, 25.3, 5.0, rgb)])
    blob = tracking.find_blob(image, tracking.TARGET_HSV)
    assert blob.found, h
    assert abs(blob.u - 24.4) < 0.05 and abs(blob.v - 25.3) < 0.05
    assert not tracking.find_blob(image, tracking.TIP_HSV).found
    r = tracking.TARGET_HSV[0]
    assert r.wraps and [lo[0] for lo, _ in r.boxes()] == [r.low[0], 0]
    # without the wrap only one side of h = 0 is red
    upper = HsvRange((r.low[0], r.low[1], r.low[2]), (179, 255, 255))
    lower = HsvRange((0, r.low[1], r.low[2]), (r.high[0], 255, 255))
    assert tracking.find_blob(image, (upper,)).found == (h >= r.low[0])
    assert tracking.find_blob(image, (lower,)).found == (h <= r.high[0])


@pytest.mark.parametrize("preset", ["hoap1", "paper"])
def test_default_thresholds_separate_the_urdf_colours(preset):
    """Every URDF material but the marker's, lit from 30 % to 100 % (TinyRenderer's shading range
    with our light is 65-100 %), is neither marker nor target; the marker's yellow is the marker."""
    colours = urdf_colours(preset)
    assert "yellow" in colours
    for name, rgb in list(colours.items()) + [("background", WHITE)]:
        for light in (0.3, 0.65, 0.8, 1.0):
            shaded = tuple(int(round(c * light)) for c in rgb)
            image = disc_image(40, 40, [(20.0, 20.0, 8.0, shaded)])
            tip = tracking.find_blob(image, tracking.TIP_HSV)
            target = tracking.find_blob(image, tracking.TARGET_HSV)
            assert not target.found, (name, light)
            if name == "yellow" and light >= 0.65:
                assert tip.found and tip.area == pytest.approx(math.pi * 64, rel=0.03), (name, light)
            elif name != "yellow":
                assert not tip.found, (name, light)


def test_bgr_and_rgb_agree_and_find_blobs():
    image = disc_image(60, 50, [(20.3, 22.6, 5.0, YELLOW), (40.7, 25.2, 4.0, RED)])
    bgr = np.ascontiguousarray(image[:, :, ::-1])
    ranges = {"tip": tracking.TIP_HSV, "target": tracking.TARGET_HSV}
    a = tracking.find_blobs(image, ranges)
    b = tracking.find_blobs(bgr, ranges, encoding="bgr8")
    assert a == b
    assert a["tip"].u == pytest.approx(20.3, abs=0.05) and a["target"].u == pytest.approx(40.7, abs=0.05)
    assert all(math.isfinite(x) for blob in a.values() for x in (blob.u, blob.v, blob.area))
    with pytest.raises(ValueError):
        tracking.to_hsv(image, "mono8")
    with pytest.raises(ValueError):
        tracking.to_hsv(image[:, :, 0])


def test_hsv_range_validation():
    with pytest.raises(ValueError):
        HsvRange((0, 0, 0), (180, 255, 255))
    with pytest.raises(ValueError):
        HsvRange((0, 200, 0), (10, 100, 255))
    with pytest.raises(ValueError):
        HsvRange.from_lists([0, 0], [10, 255, 255])
    r = HsvRange.from_lists([20, 150, 100], [35, 255, 255])
    assert not r.wraps and r.boxes() == [((20, 150, 100), (35, 255, 255))]


def test_ring_centre_survives_a_hidden_arc():
    """A drawn ring with a quarter of it painted over: the fitted centre stays within 0.3 px
    where the plain centroid moves by several px."""
    import cv2
    img = np.full((120, 160, 3), 255, np.uint8)
    centre = (80.0, 60.0)
    cv2.circle(img, (80, 60), 30, (255, 0, 0), thickness=6)  # rgb8 red
    cv2.rectangle(img, (80, 0), (160, 60), (255, 255, 255), thickness=-1)   # hide a quarter
    ring = tracking.find_ring(img, tracking.TARGET_HSV)
    blob = tracking.find_blob(img, tracking.TARGET_HSV)
    assert ring.found and math.hypot(ring.u - centre[0], ring.v - centre[1]) < 0.3
    assert math.hypot(blob.u - centre[0], blob.v - centre[1]) > 3.0
    assert not tracking.find_ring(np.full((50, 50, 3), 255, np.uint8), tracking.TARGET_HSV).found


def disc_and_bar(u, v, radius, bar, size=(80, 70), bar_rgb=(51, 77, 204), supersample=8):
    """An anti-aliased yellow disc and, in front of it, a bar of another colour (the URDF's
    blue shank): bar = (u0, v0, u1, v1, half width) [px], the segment it covers."""
    width, height = size
    image = disc_image(width, height, [(u, v, radius, YELLOW)], supersample=supersample)
    s = supersample
    ys, xs = (np.mgrid[0:height * s, 0:width * s] + 0.5) / s - 0.5
    u0, v0, u1, v1, half = bar
    d = np.array([u1 - u0, v1 - v0], float)
    length = np.linalg.norm(d)
    d /= length
    along = (xs - u0) * d[0] + (ys - v0) * d[1]
    across = -(xs - u0) * d[1] + (ys - v0) * d[0]
    cover = ((np.abs(across) <= half) & (along >= 0) & (along <= length))
    cover = cover.reshape(height, s, width, s).mean(axis=(1, 3))[..., None]
    out = image + cover * (np.asarray(bar_rgb, float) - image)
    return np.clip(np.round(out), 0, 255).astype(np.uint8)


# (disc radius [px], bar): the shank's end over the marker from the side, across a chord, and
# coming head-on from the camera's side to cover its middle.
OCCLUSIONS = [
    (12.0, (70.0, 20.0, 40.0, 32.0, 5.0)),     # end of a bar over the disc's upper right
    (12.0, (0.0, 45.0, 80.0, 45.0, 5.0)),      # a bar across the lower part
    (9.0, (75.0, 34.0, 36.0, 34.0, 3.5)),      # a bar from the right to the disc's middle
    (14.0, (40.0, 0.0, 30.0, 30.0, 6.0)),      # a wide bar from above
]


@pytest.mark.parametrize("radius, bar", OCCLUSIONS)
def test_sphere_centre_of_a_disc_partly_behind_a_bar(radius, bar):
    """The disc's centre within 0.2 px where the plain centroid of the visible part is off by
    more than 1 px (the shank hiding the tip marker)."""
    rng = np.random.default_rng(int(radius * 10 + bar[4]))
    for _ in range(4):
        u, v = 36.0 + rng.uniform(-1, 1), 36.0 + rng.uniform(-1, 1)
        image = disc_and_bar(u, v, radius, bar)
        hsv = tracking.to_hsv(image)
        centroid = tracking.find_blob_hsv(hsv, tracking.TIP_HSV, tracking.MIN_AREA, image)
        sphere = tracking.find_sphere_hsv(hsv, tracking.TIP_HSV, tracking.MIN_AREA, image)
        assert centroid.found and sphere.found
        assert math.hypot(centroid.u - u, centroid.v - v) > 1.0, (centroid, u, v)
        assert math.hypot(sphere.u - u, sphere.v - v) < 0.2, (sphere, u, v)
        assert sphere.area == pytest.approx(np.count_nonzero(tracking.threshold(hsv, tracking.TIP_HSV)))


@pytest.mark.parametrize("radius", [3.0, 5.5, 9.0, 14.0])
def test_sphere_of_a_whole_disc_is_the_subpixel_centroid(radius):
    """Nothing in front: find_sphere_hsv is find_blob_hsv, to the last bit."""
    rng = np.random.default_rng(int(radius * 10))
    for _ in range(4):
        u, v = rng.uniform(25.0, 35.0, 2)
        image = disc_image(64, 60, [(u, v, radius, YELLOW)])
        hsv = tracking.to_hsv(image)
        a = tracking.find_sphere_hsv(hsv, tracking.TIP_HSV, tracking.MIN_AREA, image)
        b = tracking.find_blob_hsv(hsv, tracking.TIP_HSV, tracking.MIN_AREA, image)
        assert a == b and abs(a.u - u) < 0.05 and abs(a.v - v) < 0.05


def test_sphere_falls_back_to_the_centroid_when_too_little_contour_is_free():
    """A disc mostly hidden (free contour under 150 deg): the centroid, not a wild circle."""
    image = disc_and_bar(36.0, 36.0, 12.0, (36.0, 0.0, 36.0, 80.0, 9.0))   # a wide bar down the middle
    hsv = tracking.to_hsv(image)
    fit = tracking.sphere_fit(hsv, tracking.TIP_HSV)
    assert fit is not None and fit.free_arc < tracking.SPHERE_MIN_FREE_ARC
    a = tracking.find_sphere_hsv(hsv, tracking.TIP_HSV, tracking.MIN_AREA, image)
    b = tracking.find_blob_hsv(hsv, tracking.TIP_HSV, tracking.MIN_AREA, image)
    assert a == b
    assert not tracking.find_sphere_hsv(tracking.to_hsv(np.full((30, 30, 3), 255, np.uint8)),
                                        tracking.TIP_HSV).found


def test_fit_circle_and_boundary_points():
    theta = np.linspace(0.0, 1.2 * np.pi, 40)
    u, v, r = tracking.fit_circle(np.column_stack([12.5 + 7.0 * np.cos(theta), -3.0 + 7.0 * np.sin(theta)]))
    assert (u, v, r) == pytest.approx((12.5, -3.0, 7.0), abs=1e-9)
    m = np.zeros((5, 5), bool)
    m[1:3, 2] = True   # pixels (u, v) = (2, 1) and (2, 2)
    points = {tuple(p) for p in tracking.boundary_points(m)}
    assert points == {(1.5, 1.0), (2.5, 1.0), (1.5, 2.0), (2.5, 2.0), (2.0, 0.5), (2.0, 2.5)}


def bead_ring_image(centre, radius, beads, bead_radius, size=(160, 120), tilt=0.0, f=300.0,
                    distance=0.0, hidden=(), bar=None):
    """A ring of red beads of `radius` [px at unit depth scale] seen in perspective: the
    circle lies in a plane turned by `tilt` [rad] about the image's vertical axis, at
    `distance` (in ring radii; 0: orthographic) from a pinhole of focal length f [px] looking
    at its centre, whose image is `centre`. Returns the image and the exact image of the
    ring's centre. Beads in `hidden` are not drawn; bar as in disc_and_bar covers the image."""
    width, height = size
    angles = 2.0 * np.pi * np.arange(beads) / beads
    pts = np.column_stack([np.cos(angles), np.sin(angles), np.zeros(beads)])
    c, s = math.cos(tilt), math.sin(tilt)
    pts = pts @ np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]]).T
    if distance > 0:
        z = distance + pts[:, 2]
        uv = centre + radius * distance * pts[:, :2] / z[:, None]
    else:
        uv = centre + radius * pts[:, :2]
    discs = [(u, v, bead_radius, RED) for k, (u, v) in enumerate(uv) if k not in hidden]
    image = disc_image(width, height, discs)
    if bar is not None:
        bar_image = disc_and_bar(0.0, 0.0, 0.0, bar, size=size)
        covered = np.any(bar_image != 255, axis=2) & ~np.all(bar_image == bar_image[0, 0], axis=2)
        image[covered] = bar_image[covered]
    return image, np.asarray(centre, float)


@pytest.mark.parametrize("distance", [8.0, 3.0])
@pytest.mark.parametrize("hidden", [(), (3,), (2, 3, 4), tuple(range(9, 14))])
def test_ring_of_beads_centre_under_perspective(hidden, distance):
    """A ring of 16 beads at 8 ring radii (the simulation's ring at 0.3 m) and at 3, tilted
    20 deg: the image of its centre within 0.15 px where the centre of the ellipse fitted to
    every pixel is off by over 1 px, also with up to 5 beads hidden on one side (the leg in
    front). With more hidden the fit falls back to an affine map (see bead_ring_centre)."""
    image, (u, v) = bead_ring_image((80.3, 59.6), 30.0, 16, 5.5, tilt=math.radians(20.0),
                                    distance=distance, hidden=hidden)
    hsv = tracking.to_hsv(image)
    ring = tracking.find_ring_hsv(hsv, tracking.TARGET_HSV)
    pixels = tracking.find_ring_hsv(hsv, tracking.TARGET_HSV, beads=False)
    assert ring.found and math.hypot(ring.u - u, ring.v - v) < 0.15, (ring, u, v)
    assert math.hypot(pixels.u - u, pixels.v - v) > 1.0, (pixels, u, v)


def test_ring_beads_cut_by_a_bar_drop_out():
    """A bar over the ring cuts two beads: they are dropped, the centre stays within 0.2 px;
    a ring without beads (a continuous band) takes the ellipse of all its pixels."""
    image, (u, v) = bead_ring_image((80.0, 60.0), 30.0, 16, 5.5, bar=(160.0, 75.0, 95.0, 75.0, 4.0))
    hsv = tracking.to_hsv(image)
    mask = tracking.threshold(hsv, tracking.TARGET_HSV)
    assert 12 <= len(tracking.bead_centres(mask)) <= 14
    ring = tracking.find_ring_hsv(hsv, tracking.TARGET_HSV)
    assert ring.found and math.hypot(ring.u - u, ring.v - v) < 0.2, (ring, u, v)
    band = np.full((120, 160, 3), 255, np.uint8)
    cv2.circle(band, (80, 60), 30, RED, thickness=6)
    assert len(tracking.bead_centres(tracking.threshold(tracking.to_hsv(band), tracking.TARGET_HSV))) < 6
    assert tracking.find_ring(band, tracking.TARGET_HSV) == tracking.find_ring_hsv(
        tracking.to_hsv(band), tracking.TARGET_HSV, beads=False)


def _bead_centres_per_core(mask):
    """bead_centres as it was written first, one core at a time (label mask, np.cov,
    eigvalsh): the reference its vectorised form must equal."""
    dist = cv2.distanceTransform((mask > 0).astype(np.uint8), cv2.DIST_L2, 5)
    top = float(dist.max())
    if top <= 0:
        return np.zeros((0, 2))
    cores = (dist >= tracking.RING_BEAD_CORE * top).astype(np.uint8)
    n, labels, stats, centroids = cv2.connectedComponentsWithStats(cores, connectivity=8)
    if n <= 1:
        return np.zeros((0, 2))
    depth, round_ = np.zeros(n - 1), np.zeros(n - 1, dtype=bool)
    for i in range(1, n):
        x, y, w, h = stats[i, :4]
        box = labels[y:y + h, x:x + w] == i
        depth[i - 1] = dist[y:y + h, x:x + w][box].max()
        vs, us = np.nonzero(box)
        if len(us) < 3:
            round_[i - 1] = True
            continue
        spread = np.linalg.eigvalsh(np.cov(np.vstack([us, vs])) + np.eye(2) / 12.0)
        round_[i - 1] = math.sqrt(spread[1] / spread[0]) <= tracking.RING_BEAD_MAX_ELONGATION
    return centroids[1:][(depth >= tracking.RING_BEAD_MIN_DEPTH * np.median(depth)) & round_]


def test_bead_centres_equal_the_per_core_reference_on_random_occluded_rings():
    """Random rings of 8-19 beads (ellipses, bead radius 3-9 px), most with a bar painted over
    them: the same whole beads, to the last bit, as the one-core-at-a-time reference."""
    rng = np.random.default_rng(3)
    kept = 0
    for _ in range(300):
        mask = np.zeros((200, 260), np.uint8)
        cx, cy, r = rng.uniform(90, 170), rng.uniform(80, 120), rng.uniform(30, 70)
        beads, radius, flat = int(rng.integers(8, 20)), rng.uniform(3, 9), rng.uniform(0.6, 1.0)
        for k in range(beads):
            a = 2 * math.pi * k / beads
            cv2.circle(mask, (int(round(cx + r * math.cos(a))), int(round(cy + flat * r * math.sin(a)))),
                       int(round(radius)), 255, -1)
        if rng.random() < 0.7:
            x0 = int(rng.integers(0, 260))
            cv2.rectangle(mask, (x0, 0), (x0 + int(rng.integers(5, 40)), 200), 0, -1)
        got, want = tracking.bead_centres(mask), _bead_centres_per_core(mask)
        assert got.shape == want.shape and np.array_equal(got, want)
        kept += len(got)
    assert kept > 300 * 4      # the rings were found, not empty on both sides


def test_window_tracker_follows_blobs_with_the_full_image_result():
    """A marker and a bead ring moving over a sequence: every frame's points from the window
    equal the full-image search within 0.05 px (in fact to rounding); the full image is
    searched only at the start, when a blob was lost, and when it jumped out of its window."""
    finders = {"tip": (tracking.TIP_HSV, "sphere"), "target": (tracking.TARGET_HSV, "ring")}
    wt = tracking.WindowTracker(finders)
    frames = []
    for k in range(6):   # slow motion, the ring's beads and the marker partly behind a bar
        ring, _ = bead_ring_image((60.0 + 2.3 * k, 50.0 + 1.1 * k), 20.0, 16, 4.0, size=(160, 120))
        marker = disc_and_bar(110.0 - 1.7 * k, 70.0 + 0.9 * k, 8.0, (140.0, 60.0, 112.0 - 1.7 * k, 66.0, 3.0),
                              size=(160, 120))
        frames.append(np.where(np.all(marker == 255, axis=2)[..., None], ring, marker).astype(np.uint8))
    empty = np.full_like(frames[0], 255)
    jumped = np.ascontiguousarray(frames[0][:, ::-1])   # mirrored: both blobs far from their windows
    sequence = frames + [empty, frames[0], jumped]
    full_searches = []
    for image in sequence:
        before = wt.full_searches
        got = wt.track(image)
        full_searches.append(wt.full_searches - before)
        hsv = tracking.to_hsv(image)
        want = {"tip": tracking.find_sphere_hsv(hsv, tracking.TIP_HSV, tracking.MIN_AREA, image),
                "target": tracking.find_ring_hsv(hsv, tracking.TARGET_HSV)}
        for name in finders:
            assert got[name].found == want[name].found, name
            if want[name].found:
                assert abs(got[name].u - want[name].u) < 0.05 and abs(got[name].v - want[name].v) < 0.05
                assert got[name].area == pytest.approx(want[name].area)
    # start: both in full; moving: windows only; lost: full, nothing; found again: full;
    # jumped: the window test fails, full
    assert full_searches == [2, 0, 0, 0, 0, 0, 2, 2, 2], full_searches
    with pytest.raises(ValueError):
        tracking.WindowTracker({"tip": (tracking.TIP_HSV, "square")})


@pytest.mark.parametrize("threads", [1, 2])
def test_components_are_opencvs_connected_components_with_stats(threads):
    # the labels, boxes, areas and centroids of cv2.connectedComponentsWithStats (8-connected),
    # on sparse blobs, dense noise and masks whose bounding box starts at odd coordinates
    rng = np.random.default_rng(3)
    masks = [np.zeros((48, 64), np.uint8)]
    for p in (0.002, 0.05, 0.3, 0.6):
        masks.append((rng.random((97, 131)) < p).astype(np.uint8) * 255)
    blobs = np.zeros((120, 160), np.uint8)
    for u, v, r in ((31, 17, 5), (33, 29, 3), (90, 61, 12), (141, 103, 7), (7, 111, 2)):
        cv2.circle(blobs, (u, v), r, 255, -1)
    masks += [blobs, blobs[1:, 3:].copy(), blobs[5:99, 1:150]]
    for _ in range(200):   # small discs, the mask's box small (labelled alone) and often at odd rows
        mask = np.zeros((80, 100), np.uint8)   # (OpenCV numbers by 2 x 2 blocks)
        for u, v, r in zip(rng.integers(3, 47, 4), rng.integers(3, 37, 4), rng.integers(1, 4, 4)):
            cv2.circle(mask, (int(u), int(v)), int(r), 255, -1)
        masks.append(mask)
    old = cv2.getNumThreads()
    cv2.setNumThreads(threads)
    try:
        for mask in masks:
            n, labels, stats, centroids = cv2.connectedComponentsWithStats(mask, connectivity=8)
            m, ours, our_stats, our_centroids = tracking.components(mask)
            assert m == n and ours.dtype == np.int32 and np.array_equal(ours, labels)
            assert np.array_equal(our_stats[1:], stats[1:])
            np.testing.assert_allclose(our_centroids[1:], centroids[1:], rtol=0, atol=1e-9)
    finally:
        cv2.setNumThreads(old)


def _circle_image(H, centre, radius, n=360):
    """Points of the image under the homography H of a circle (centre, radius) of the plane."""
    a = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    X = np.column_stack([centre[0] + radius * np.cos(a), centre[1] + radius * np.sin(a), np.ones(n)])
    x = X @ np.asarray(H).T
    return x[:, :2] / x[:, 2:]


def test_the_concentric_conic_centre_is_the_image_of_the_circles_centre_under_a_homography():
    # a strong perspective: the ellipses' own centres are more than a pixel off the centre's image
    H = np.array([[1.2, 0.15, 160.0], [-0.05, 0.9, 120.0], [0.0012, -0.0009, 1.0]])
    truth = H @ [3.0, -2.0, 1.0]
    truth = truth[:2] / truth[2]
    outer, inner = (tracking.fit_conic(_circle_image(H, (3.0, -2.0), r)) for r in (40.0, 25.0))
    assert outer.rms < 1e-3 and inner.rms < 1e-3 and outer.kept == outer.points
    point, ratio, gap = tracking.concentric_centre(outer.conic, inner.conic)
    assert point == pytest.approx(truth, abs=1e-3)
    assert ratio == pytest.approx(25.0 / 40.0, abs=1e-5) and gap < 1e-4
    import cv2
    ellipse = cv2.fitEllipseDirect(_circle_image(H, (3.0, -2.0), 40.0).astype(np.float32))
    assert math.dist(ellipse[0], truth) > 1.0


def test_two_unrelated_ellipses_have_no_concentric_centre():
    a = np.linspace(0.0, 2.0 * np.pi, 200, endpoint=False)
    one = tracking.fit_conic(np.column_stack([100 + 40 * np.cos(a), 100 + 30 * np.sin(a)]))
    other = tracking.fit_conic(np.column_stack([110 + 20 * np.cos(a + 0.3), 95 + 12 * np.sin(a)]))
    found = tracking.concentric_centre(one.conic, other.conic)
    assert found is None or found[2] > 0.3


def test_a_conic_fit_drops_an_occluders_edge():
    a = np.linspace(0.0, 2.0 * np.pi, 300, endpoint=False)
    circle = np.column_stack([50 + 20 * np.cos(a), 60 + 20 * np.sin(a)])
    chord = np.column_stack([np.full(30, 62.0), np.linspace(45, 75, 30)])   # a straight cut
    fit = tracking.fit_conic(np.vstack([circle, chord]))
    assert fit.kept <= 300 + 5 and fit.rms < 0.1
    assert tracking.conic_distance(fit.conic, np.array([[70.0, 60.0]]))[0] == pytest.approx(0.0, abs=0.05)


def test_bead_centres_on_a_line_are_no_ring_and_no_crash():
    """Eight centres on a line: their ellipse is a sliver, the circle through them has no
    finite centre, and bead_ring_centre says no ring instead of raising. On the coffee photo
    through the realistic effects at 640 x 480 that NaN centre stopped lvs bench tracking
    (blob_tracker drops such a frame as "stereo frame rejected: cannot convert float NaN to
    integer"); centres on a line are one way to it."""
    centres = np.array([[10.0 + 5 * k, 20.0 + 2.5 * k] for k in range(8)])
    assert not np.isfinite(tracking.fit_circle(centres)[0])
    assert tracking.bead_ring_centre(centres, ((27.5, 28.75), (40.0, 3.0), 26.565), beads=16) is None
