"""A stereo tracker for cluttered scenes: every blob of the feature's colour is a candidate, a
candidate must look like the feature (shape models), the two eyes must agree (stereo
consistency), and a feature that stays ambiguous is reported lost with the reason, never
guessed. No ROS import.

The image points themselves are core.tracking's (find_sphere_hsv's circle or sub-pixel
centroid, find_ring_hsv's bead homography), computed on the chosen candidate alone: on a
clean scene, where the one candidate is the largest blob, they are the same floats as
core.tracking.WindowTracker's.

How a feature is decided, per stereo frame:

1. Candidates. In each image, the connected blobs of the feature's HSV ranges: in the window
   about the feature's last box while it is tracked, else in its region of interest (the
   whole image by default). A ring's beads are grouped first (the mask dilated by
   `ring_join` px), so that one candidate is one group of beads.
2. Shape. A sphere (tip marker): solid (area over its convex hull's >= `min_solidity`),
   compact (area over the circle of its box's longer side >= `min_fill`: a disc 1, a disc
   half hidden by the shank 0.5) and not elongated (box sides' ratio >= `min_aspect`), or
   partly hidden with most of its contour on one circle (hidden_sphere); its size within
   `sphere_radius`. A ring
   (target): the bead fit of core.tracking.bead_ring_centre holds (>= RING_MIN_BEADS whole
   beads on one circle's homography, rms <= 0.5 px, `ring_beads` beads round it: the
   target's known count), no one bead moves its centre by more than `max_bead_influence` px
   (steady_ring: such a bead is dropped and the fit redone), and other things of its colour do not
   touch the beads (ring_clutter: its pixels off the band about the beads' ellipse are at most
   RING_MAX_CLUTTER of them, and the fit redone without them moves by <= `max_ring_shift`
   px: fur joined to the beads pulls their centres; pixels spread beyond the beads' box:
   the fit on their band alone, when it agrees, _band_ring). A group that is no ring as a
   whole may hold several (two rings whose beads join, a ring with beads hidden by the
   marker or joined to a ball): the rings of the known bead count among its bead centres,
   each of >= SPLIT_MIN_BEADS beads under the same bead-homography rules (_split_ring), one
   candidate each; none when bead centres of a possible other ring are left over (the
   target hidden in part beside a decoy). With `pieced_rings` that rest is searched for a
   second ring too, and the groups that give no ring are searched together for one ring of
   their beads (_pieced_ring: a ring the shank cuts in parts). A ring whose beads merged (blur, JPEG)
   may instead be found by its outline when `ring_outline` is on (off by default: a band of
   pixels round a circle with an empty hole): its point is the image of the ring's centre
   from the ellipses of the band's outer and inner edges (ring_conic_centre: concentric
   circles, exact under perspective, refused when the two ellipses are not concentric within
   `max_conic_gap`), taken only when the other eye's ring is an outline too, of about its
   radius (`max_outline_ratio`), and reported coarse (below). A blob: solid and compact as a
   sphere.
   A candidate that fails is not the feature.
3. Stereo. A left and a right candidate are the same point only when their rows agree within
   `row_tolerance` px (the eyes share the tilt joint: the rows of one point differ by the
   perspective of the two pans only; with the frame's cameras known, track's rows, the right
   point's distance from the left one's epipolar line instead) and their sizes within
   `max_area_ratio` (x or /: areas, or for two rings fitted to their beads the squares of
   their bead radii, which clutter joined to a ring's pixels does not change).
   A prior (the tip's image point from the joint angles and the URDF, track's priors) drops
   the candidates farther than its radius from it; a reach check (track's reach,
   core.reach: a target must be a point the leg can reach) drops the consistent pairs whose
   point, triangulated with the frame's cameras, is beyond the leg's reach.
4. Decision. One consistent pair: found, confidence 1. None: lost ("no <shape> in view" or
   "not in both images"). Several: while the feature was tracked, the pair nearest to the
   last image points is taken when every other one is farther than `min_separation` px from
   it and from the last points; otherwise lost, "ambiguous: N candidates". A feature found
   in one image only is lost in both (a one-eyed point has no V), unless it is the tip with
   `tip_predict`, found in both images within PREDICT_FRAMES frames: its hidden image's point
   is then its prior plus its offset from the prior then (inside that image: hidden, not out
   of view), with confidence COARSE_CONFIDENCE.

A still target's points may be the mean of its last `target_average` confident finds from
the same view (a find off that mean by more than `target_average_radius` px restarts it).

Confidence: 1 for a unique consistent pair, 0 when lost; the window's confidence decays
(x `confidence_decay` per frame) while the chosen pair has a rival within
2 `min_separation`. A ring found by its outlines is at most OUTLINE_CONFIDENCE, detail
"coarse: ring outline": the point triangulated from two outlines' centres is still more than
a millimetre off the ring's centre in the median (bead fits: under 0.75 mm; docs/tracking.md),
too coarse for the servo to end converged on.
"""
from __future__ import annotations

import collections
import dataclasses
import functools
import itertools
import math
from typing import Sequence

import cv2
import numpy as np

from . import tracking
from .tracking import Blob, HsvRange

SIDES = ("left", "right")
TARGET_RING_BEADS = 16   # the beads of the ring target (the simulation builds its ring with these)


@dataclasses.dataclass(frozen=True)
class StereoTrackerConfig:
    """The decision's thresholds (see the module doc); the defaults are blob_tracker's."""
    min_area: float = tracking.MIN_AREA
    min_solidity: float = 0.85
    min_fill: float = 0.4
    min_aspect: float = 0.4
    row_tolerance: float = 4.0          # [px]
    max_area_ratio: float = 2.5
    min_separation: float = 20.0        # [px]
    ring_join: int = 2                  # [px]
    margin: float = 0.5                 # window: box grown by margin x its size + pad [px]
    pad: int = 12
    confidence_decay: float = 0.5
    # image radius / image width of a whole tip marker (sphere) and of the target (ring)
    sphere_radius: tuple[float, float] = (0.015, 0.12)
    ring_radius: tuple[float, float] = (0.03, 0.25)
    # a ring fit redone without its pixels off the beads' ellipse (ring_clutter) may move by
    # at most this [px]; more: other things of its colour pull the beads' centres
    max_ring_shift: float = 0.5
    # no one bead of a ring fit may move its centre by more than this when the fit is redone
    # without it [px] (steady_ring: a bead merged with clutter is dropped and the fit redone)
    max_bead_influence: float = 0.5
    # the ring target's bead count: its bead fit takes that N only (0: the N that fits best;
    # a bead pulled by clutter can make a wrong N fit within the rms, the centre px off)
    ring_beads: int = TARGET_RING_BEADS
    # a ring whose beads merged may be found by its outline (ring_outline), from both eyes
    # only, their radii within max_outline_ratio (x or /); off: its point is over a mm off in
    # 3-D (the median), so it is reported with confidence OUTLINE_CONFIDENCE
    ring_outline: bool = False
    max_outline_ratio: float = 1.1
    # the target does not jump: once found with confidence 1, a later find farther than this
    # [px] (in either eye) from its last confident position is not taken (lost, the reason
    # says how far), until reset() or a confident find near it again; the cameras' moves are
    # followed through track's `view` (0: off)
    target_max_jump: float = 0.0
    # an outline's point is the image of the ring's centre from the ellipses of its band's two
    # edges (ring_conic_centre), taken when their eigen-gap is at most this (0: concentric)
    max_conic_gap: float = 0.2
    # a ring group that gives no ring is searched again on its pixels whose chroma (smoothed)
    # is at least this fraction of the largest within a bead's reach (bead_contrast_mask):
    # the camera's blur and chroma subsampling fill the gaps between beads with their colour,
    # not with their strength (0: off)
    bead_contrast: float = 0.0
    # a still target hidden in one eye (the leg in front of its beads there) is held: with
    # target_max_jump's anchor seen from this very view, when the other eye finds it within
    # TARGET_HOLD_RADIUS of its anchored point, the hidden eye's point is its anchored one
    # (detail HOLD_DETAIL); the target does not move, the cameras have not (False: lost)
    target_hold: bool = False
    # a marker too hidden for cut_sphere's test (most of it behind the shank) may still be found
    # coarse (coarse_sphere: a shorter free arc of the prior's size), and so may one touching
    # another blob of its colour (merged_sphere), reported with confidence COARSE_CONFIDENCE:
    # the servo moves on it but never ends a run converged on it (False: lost)
    coarse_tip: bool = False
    # with the tip's prior: a marker found in one image only (the shank or the ring's beads in
    # front of it in the other) is predicted in the hidden one, while both were found within
    # the last PREDICT_FRAMES frames and the seen image's find is off the prior as it was then
    # (within PREDICT_TOLERANCE): the hidden image's point is its prior plus its offset then,
    # with confidence COARSE_CONFIDENCE and detail PREDICTED_DETAIL (False: lost)
    tip_predict: bool = False
    # a ring cut in parts by something in front of it (the shank across its beads), each part
    # no ring on its own, is found from its parts' beads together (_pieced_ring: the known
    # bead count's homography on at least PIECED_MIN_BEADS of them; detail PIECED_DETAIL)
    pieced_rings: bool = False
    # a still target's image points are the mean of its last this many confident finds (1:
    # each find's own), seen from the frame's view; a find farther than target_average_radius
    # [px] from that mean in either eye starts the mean afresh (the target moved, or the view)
    target_average: int = 1
    target_average_radius: float = 1.0


@dataclasses.dataclass(frozen=True)
class Candidate:
    """One blob that passed the shape test: its image point (Blob) and its box (x, y, w, h);
    outline: the radius [px] of a ring found by its outline (ring_outline), 0 otherwise; cut:
    a marker that passed cut_sphere's test only (the prior's looser one); coarse: one that
    passed coarse_sphere's only (its area the fitted disc's), or a marker's circle in a blob
    it shares with another of its colour (merged: merged_sphere's, coarse too), or a ring
    hidden in part beside another in one group (_split_ring's rest); beads: the bead
    centres a ring's bead fit kept (0: not found by its beads) and radius their median distance
    from its point [px] (the stereo test's size of a ring: its pixel count holds whatever of
    its colour touches it); pieced: a ring found from the beads of several groups (_pieced_ring)."""
    blob: Blob
    box: tuple[int, int, int, int]
    outline: float = 0.0
    cut: bool = False
    beads: int = 0
    coarse: bool = False
    merged: bool = False
    pieced: bool = False
    radius: float = 0.0


@dataclasses.dataclass(frozen=True)
class StereoFeature:
    """A feature's decision in one stereo frame: the left and right Blobs (both found or both
    not), the confidence per image in [0, 1], and why it is lost or unsure ('' when fine)."""
    left: Blob
    right: Blob
    confidence: tuple[float, float]
    detail: str

    @property
    def found(self) -> bool:
        return self.left.found and self.right.found

    @classmethod
    def lost(cls, detail: str) -> "StereoFeature":
        return cls(Blob.not_found(), Blob.not_found(), (0.0, 0.0), detail)


def _solidity(component: np.ndarray) -> float:
    contours, _ = cv2.findContours(component.view(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
    if not contours:
        return 0.0
    hull = cv2.contourArea(cv2.convexHull(np.vstack(contours)))
    area = float(np.count_nonzero(component))
    # the contour runs through the boundary pixels' centres: half a pixel inside the blob
    return area / max(hull + 0.5 * cv2.arcLength(cv2.convexHull(np.vstack(contours)), True) + 1.0, 1.0)


def sized(box, width: int, radius: tuple[float, float]) -> bool:
    """A box's half longer side within radius (fractions of the image width)."""
    r = 0.5 * max(box[2], box[3])
    return radius[0] * width <= r <= radius[1] * width


def compact(component: np.ndarray, box, config: StereoTrackerConfig) -> bool:
    """The sphere's (and a blob's) shape test of a bool component mask cut to its box."""
    _, _, w, h = box
    area = float(np.count_nonzero(component))
    if area < config.min_area:
        return False
    if min(w, h) < config.min_aspect * max(w, h):
        return False
    if area < config.min_fill * math.pi * (0.5 * max(w, h)) ** 2:
        return False
    return _solidity(component) >= config.min_solidity


def hidden_sphere(found, width: int, config: StereoTrackerConfig) -> bool:
    """A blob that fails the compact test but is a sphere partly hidden by something in front
    of it: most of its boundary (>= 60 % of the points, over >= SPHERE_MIN_FREE_ARC) on one
    circle of a marker's size (core.tracking.free_circle)."""
    fit = tracking._component_circle(found, tracking.SPHERE_INNER_TOL)
    if fit is None or not math.isfinite(fit.radius):
        return False
    r = fit.radius / width
    return fit.free >= 0.6 * fit.points and fit.free_arc >= tracking.SPHERE_MIN_FREE_ARC and \
        config.sphere_radius[0] <= r <= config.sphere_radius[1]


WHOLE_SHARE = 0.7   # of the prior's expected disc: a blob of the marker's colour with less is a part of it
CUT_SIZE_TOLERANCE = 0.25   # a cut marker's circle: its radius within this fraction of the prior's
CUT_MIN_FREE = 0.4          # of its boundary points on that circle (hidden_sphere: 0.6)
CUT_MIN_VISIBLE = 0.3       # its visible pixels over the expected disc's area
CUT_MAX_HOLE = 0.02         # pixels enclosed by the blob but not of it, over its pixels
CUT_DETAIL = "partly hidden: the circle of its free contour"


def cut_sphere(found, prior, fit=None) -> bool:
    """A blob of the marker's colour that fails the sphere's shape tests (compact,
    hidden_sphere) but is the marker cut by something in front of it (a ring's beads and the
    shank together), given the tip prior of its image, (u, v) [px], the search radius [px] and
    the image radius [px] the URDF's marker has at the prior's distance: the circle through
    the free part of its boundary (core.tracking.free_circle) lies within the search radius
    of (u, v), its radius within CUT_SIZE_TOLERANCE of the expected one, at least
    CUT_MIN_FREE of the boundary and SPHERE_MIN_FREE_ARC of the circle free and at least
    SPHERE_MIN_OCCLUDED points hidden (so that its centre is that circle's, as
    core.tracking's sphere finder takes it, not the centroid of what is left), and its
    pixels a part of that disc: within it, at least CUT_MIN_VISIBLE of its area, with no hole
    (what hides a disc cuts it from its rim: a ring of the marker's colour is no cut marker)."""
    return _partial_disc(found, prior, (CUT_MIN_FREE, tracking.SPHERE_MIN_FREE_ARC, CUT_MIN_VISIBLE), fit) is not None


def _partial_disc(found, prior, limits, fit=None) -> tracking.CircleFit | None:
    """The free contour's circle (fit: the component's, computed when None) of a blob that is
    the marker partly hidden, by cut_sphere's or coarse_sphere's limits (least share of the
    boundary free, least free arc [rad], least visible share of the expected disc), or None."""
    (pu, pv), search, expected = prior
    min_free, min_arc, min_visible = limits
    fit = tracking._component_circle(found, tracking.SPHERE_INNER_TOL) if fit is None else fit
    if fit is None or not math.isfinite(fit.radius) or not expected > 0:
        return None
    component, (x, y, w, h) = found
    area = float(np.count_nonzero(component))
    disc = math.pi * (fit.radius + tracking.SPHERE_INNER_TOL) ** 2
    if not (math.hypot(fit.u - pu, fit.v - pv) <= search and
            abs(fit.radius / expected - 1.0) <= CUT_SIZE_TOLERANCE and
            fit.free >= min_free * fit.points and fit.free_arc >= min_arc and
            fit.points - fit.free >= tracking.SPHERE_MIN_OCCLUDED and
            min_visible * math.pi * expected ** 2 <= area <= disc and 0.5 * max(w, h) <= fit.radius + 1.5):
        return None
    return fit if _no_hole(found, area) else None


def _no_hole(found, area: float) -> bool:
    """At most CUT_MAX_HOLE x area pixels enclosed by the component but not of it."""
    component, (x, y, w, h) = found
    box = component[y:y + h, x:x + w].view(np.uint8)
    contours, _ = cv2.findContours(box, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    filled = cv2.drawContours(np.zeros_like(box), contours, -1, 1, thickness=cv2.FILLED)
    return np.count_nonzero(filled) - np.count_nonzero(box) <= CUT_MAX_HOLE * area


COARSE_MIN_ARC = math.radians(90.0)   # coarse_sphere: the free contour's span (cut_sphere: 150 deg)
COARSE_MIN_FREE = 0.3       # of its boundary points on the circle (fewer: the fit took a cut edge)
COARSE_MIN_VISIBLE = 0.05   # its visible pixels over the expected disc's area
COARSE_CONFIDENCE = 0.5     # the confidence of a marker found so
COARSE_DETAIL = "coarse: the marker mostly hidden, the circle of a short free contour"


def coarse_sphere(found, prior, fit=None) -> tracking.CircleFit | None:
    """The circle of a marker too hidden for cut_sphere's test (the shank in front of most of
    it), or None: its free contour (core.tracking.free_circle) spans at least COARSE_MIN_ARC
    and holds COARSE_MIN_FREE of the boundary, its radius within CUT_SIZE_TOLERANCE of the
    prior's expected one and its centre within the search radius, the visible pixels (at
    least COARSE_MIN_VISIBLE of the expected disc) inside the circle, without a hole. The
    centre of so short an arc is coarse (pixels off): a point to move on, not to converge on."""
    return _partial_disc(found, prior, (COARSE_MIN_FREE, COARSE_MIN_ARC, COARSE_MIN_VISIBLE), fit)


MERGED_SLACK = 1.5      # [px] beyond CUT_SIZE_TOLERANCE x the expected radius: a blob reaching farther spills
MERGED_BAND = 0.1       # merged_sphere: boundary points within this fraction of the radius of its circle
MERGED_DETAIL = "coarse: touching another blob of its colour, the circle of its own contour"


def spills(found, centre, expected: float) -> bool:
    """A blob of the marker's colour reaching farther from its centre (u, v) [px, found's
    coordinates] than a marker of the expected image radius [px] can (CUT_SIZE_TOLERANCE,
    MERGED_SLACK): something of its colour touches it (a decoy ball behind it), and its point
    is pulled toward that."""
    component, (x, y, w, h) = found
    points = tracking.boundary_points(component[y:y + h, x:x + w])
    reach = np.hypot(points[:, 0] + x - centre[0], points[:, 1] + y - centre[1]).max()
    return bool(reach > (1.0 + CUT_SIZE_TOLERANCE) * expected + MERGED_SLACK)


def merged_sphere(found, prior) -> tracking.CircleFit | None:
    """The marker's circle in a blob where it touches another of its colour (spills), or None:
    started at the blob's deepest point within the search radius of the prior (the distance
    transform's maximum: a disc's centre, the other blob only widens it elsewhere) with the
    expected radius, the circle fitted to the boundary points within MERGED_BAND of it,
    refitted on those of the new circle until they stop changing; its radius within
    CUT_SIZE_TOLERANCE of the expected one, its centre within the search radius, its points
    spanning SPHERE_MIN_FREE_ARC. Coarse: where the two meet, the points are not the marker's."""
    (pu, pv), search, expected = prior
    component, (x, y, w, h) = found
    box = component[y:y + h, x:x + w].view(np.uint8)
    depth = cv2.distanceTransform(np.pad(box, 1), cv2.DIST_L2, 5)[1:-1, 1:-1]   # outside the box is background
    vv, uu = np.mgrid[0:h, 0:w]
    depth[np.hypot(uu + x - pu, vv + y - pv) > search] = 0.0
    v0, u0 = np.unravel_index(int(np.argmax(depth)), depth.shape)
    if not abs(float(depth[v0, u0]) / expected - 1.0) <= CUT_SIZE_TOLERANCE:
        return None
    points = tracking.boundary_points(box) + (x, y)
    u, v, radius = float(u0 + x), float(v0 + y), float(expected)
    keep = None
    for _ in range(8):
        near = np.abs(np.hypot(points[:, 0] - u, points[:, 1] - v) - radius) <= MERGED_BAND * radius
        if near.sum() < 5 or (keep is not None and np.array_equal(near, keep)):
            break
        keep = near
        u, v, radius = tracking.fit_circle(points[keep])
        if not math.isfinite(radius):
            return None
    if keep is None or keep.sum() < 5:
        return None
    gaps = tracking._circular_gaps(np.sort(np.arctan2(points[keep, 1] - v, points[keep, 0] - u)))
    arc = 2.0 * math.pi - float(gaps.max())
    if not (abs(radius / expected - 1.0) <= CUT_SIZE_TOLERANCE and math.hypot(u - pu, v - pv) <= search and
            arc >= tracking.SPHERE_MIN_FREE_ARC):
        return None
    return tracking.CircleFit(u, v, radius, len(points), int(keep.sum()), arc)


def _bead_like(stats: np.ndarray, config: StereoTrackerConfig, width: int) -> np.ndarray:
    """Which components (rows of OpenCV's stats) may be one bead: small and compact."""
    w, h, area = stats[:, 2], stats[:, 3], stats[:, 4]
    longer, shorter = np.maximum(w, h), np.minimum(w, h)
    return (area >= 3) & (longer <= config.ring_radius[1] * width) & (shorter >= 0.5 * longer) & (area >= 0.5 * w * h)


def _bead_groups(mask: np.ndarray, config: StereoTrackerConfig, width: int) -> list[np.ndarray]:
    """Masks (the mask's shape) of groups of separate bead-like blobs (small, compact) linked
    to neighbours of about their size within four of their sizes: a ring whose beads touch
    other red things only through gaps the dilation closes."""
    n, labels, stats, centroids = tracking.components(mask)
    beads = (np.nonzero(_bead_like(stats[1:], config, width))[0] + 1).tolist()
    if len(beads) < tracking.RING_MIN_BEADS:
        return []
    c = centroids[beads]
    size = np.maximum(stats[beads, 2], stats[beads, 3]).astype(float)
    d = np.hypot(c[:, None, 0] - c[None, :, 0], c[:, None, 1] - c[None, :, 1])
    # neighbours of about one size (a bead beside a red ball is not linked through the ball)
    small, large = np.minimum(size[:, None], size[None, :]), np.maximum(size[:, None], size[None, :])
    link = (d <= 4.0 * small) & (large <= 2.0 * small)
    group = -np.ones(len(beads), int)
    for i in range(len(beads)):   # single linkage
        if group[i] >= 0:
            continue
        group[i], todo = i, [i]
        while todo:
            j = todo.pop()
            for k in np.nonzero(link[j] & (group < 0))[0]:
                group[k] = i
                todo.append(k)
    out = []
    for g in set(group.tolist()):
        members = [beads[i] for i in np.nonzero(group == g)[0]]
        if len(members) >= tracking.RING_MIN_BEADS:
            lut = np.zeros(n, np.uint8)   # a table lookup: np.isin sorts the labels
            lut[members] = 255
            out.append(lut[labels])
    return out


RING_BAND = 1.5   # bead radii (+1 px) about the beads' ellipse where a clean ring's pixels lie


def ring_band(sub: np.ndarray, centres: np.ndarray) -> np.ndarray:
    """The uint8 mask (sub's shape) of the band RING_BAND bead radii (+1 px) about the
    ellipse through a ring's bead centres (the bead radius: the median distance to the
    background at the centres): where a ring's own pixels lie, whole or cut."""
    dist = cv2.distanceTransform((sub > 0).astype(np.uint8), cv2.DIST_L2, 5)
    ij = np.rint(centres).astype(int)
    radius = float(np.median(dist[ij[:, 1].clip(0, sub.shape[0] - 1), ij[:, 0].clip(0, sub.shape[1] - 1)]))
    (cu, cv), (a, b), angle = cv2.fitEllipse(centres.astype(np.float32))
    band = np.zeros(sub.shape, np.uint8)
    s = 16   # cv2.ellipse's sub-pixel shift of 4 bits
    cv2.ellipse(band, (int(round(cu * s)), int(round(cv * s))), (int(round(a * s / 2)), int(round(b * s / 2))),
                angle, 0, 360, 255, thickness=int(round(2 * (RING_BAND * radius + 1))), shift=4)
    return band


def ring_clutter(sub: np.ndarray, centres: np.ndarray, blob: Blob, min_area: float,
                 max_shift: float = 0.5, beads: int = 0, max_influence: float = math.inf) -> str:
    """Why a ring fit is not to be trusted because other things of its colour touch its
    beads ('' when it is): its pixels off ring_band (fur, a patch) are more than
    RING_MAX_CLUTTER of them, or the fit redone without them (and steady_ring's with
    max_influence) moves the centre by more than max_shift px (they pull the beads'
    centres). beads: the ring's known bead count (0: any)."""
    band = ring_band(sub, centres)
    total = np.count_nonzero(sub)
    off = np.count_nonzero((sub > 0) & (band == 0))
    if off == 0:
        return ""
    if off > RING_MAX_CLUTTER * total:
        return "clutter"
    again = tracking.ring_bead_fit(sub & band, min_area, beads)
    if again is not None and math.isfinite(max_influence):
        again = steady_ring(again[1], max_influence, beads)
        again = None if again is None else (Blob(True, *again[0], 0.0), again[1])
    if again is None or math.hypot(again[0].u - blob.u, again[0].v - blob.v) > max_shift:
        return "shift"
    return ""


RING_MAX_CLUTTER = 0.25
RING_MAX_DROPS = 2   # beads steady_ring may drop before it refuses the ring


def bead_influence(centres: np.ndarray, found) -> np.ndarray:
    """Per bead of a bead fit (core.tracking.bead_ring_centre's with labels, of centres), how
    far [px] the ring's centre moves when the fit is redone without that bead, its labels
    kept: a clean ring's beads each move it by hundredths of a pixel; a bead whose centre
    something of the ring's colour pulls moves it by as much as its pull."""
    (u, v), _, _, order, src, partial = found
    scale = max(float(np.ptp(centres[order], axis=0).max()) / 2.0, 1.0)
    dst = (centres[order] - (u, v)) / scale   # conditioned as bead_ring_centre's
    origin = np.zeros((1, 2))
    if partial:
        base = tracking._apply(tracking._affine(src, dst), origin)[0]
        keep = ~np.eye(len(order), dtype=bool)
        return np.array([np.linalg.norm(tracking._apply(tracking._affine(src[k], dst[k]), origin)[0] - base) * scale
                         for k in keep])
    # the homographies without one bead at once: A^T A less that bead's two rows
    A = tracking.dlt_rows(src, dst)
    n = len(src)
    rows = np.stack([A[:n], A[n:]], axis=1)                     # (n, 2, 9)
    M = A.T @ A
    H = np.linalg.eigh(np.concatenate([M[None], M[None] - np.einsum("nri,nrj->nij", rows, rows)]))[1][:, :, 0]
    centre = H[:, [2, 5]] / H[:, 8:9]                           # H (0, 0) of each
    return np.linalg.norm(centre[1:] - centre[0], axis=1) * scale


def steady_ring(centres: np.ndarray, max_influence: float, beads: int = 0):
    """((u, v), the bead centres kept) of a ring's bead fit in which no bead moves the centre
    by more than max_influence px (bead_influence): while one does, the most influential
    bead is dropped (a bead merged with fur or a patch of the ring's colour) and the fit is
    redone on the others, at most RING_MAX_DROPS times. None when the fit fails, fewer than
    RING_MIN_BEADS beads remain, or a bead still pulls it."""
    c = np.asarray(centres, dtype=np.float64)
    for _ in range(RING_MAX_DROPS + 1):
        if len(c) < tracking.RING_MIN_BEADS:
            return None
        found = tracking.bead_ring_centre(c, cv2.fitEllipse(c.astype(np.float32)), labels=True, beads=beads)
        if found is None:
            return None
        shifts = bead_influence(c, found)
        worst = int(np.argmax(shifts))
        if shifts[worst] <= max_influence:
            return found[0], c
        c = np.delete(c, found[3][worst], axis=0)
    return None


# Rings in one group of beads (_split_ring, ring_of_beads): two rings that touch (their beads join), or a
# ring with beads hidden by something in front of it or joined to another red thing
SPLIT_MIN_BEADS = 12       # whole beads of the known count a ring found in a group must keep
SPLIT_CIRCLE = 0.15        # a centre this far (x the circle's radius) off a triple's circle is on it
SPLIT_ELLIPSE = 0.25       # a centre this far (x the bead spacing) off the refined ellipse is on it
SPLIT_SPACING = 0.25       # the circle's bead spacing (2 R sin(pi / N)) within this of its beads'
SPLIT_MAX_RINGS = 3
SPLIT_GUESSES = 8          # circles of the most centres whose ellipse ring_of_beads tries
SPLIT_MAX_REST = 3         # bead centres of a group on no ring found in it: more may be another
                           # ring hidden in part (the target behind the leg, beside a decoy ring)


@functools.lru_cache(maxsize=64)
def _triples(n: int) -> np.ndarray:
    """The (3, T) indices of every triple i < j < k of n points."""
    out = np.array(list(itertools.combinations(range(n), 3)), dtype=np.intp).reshape(-1, 3).T
    out.flags.writeable = False
    return out


def _circumcircles(p: np.ndarray, apart: np.ndarray):
    """(centres (T x 2), radii (T,)) of the circles through every triple of the points p
    (N x 2) whose three pairs are `apart` (N x N bool), the collinear ones left out."""
    i, j, k = _triples(len(p))
    keep = apart[i, j] & apart[j, k] & apart[i, k]
    a, b, c = p[i[keep]], p[j[keep]], p[k[keep]]
    d = 2.0 * (a[:, 0] * (b[:, 1] - c[:, 1]) + b[:, 0] * (c[:, 1] - a[:, 1]) + c[:, 0] * (a[:, 1] - b[:, 1]))
    ok = np.abs(d) > 1e-9
    a, b, c, d = a[ok], b[ok], c[ok], d[ok]
    sa, sb, sc = (a ** 2).sum(1), (b ** 2).sum(1), (c ** 2).sum(1)
    u = (sa * (b[:, 1] - c[:, 1]) + sb * (c[:, 1] - a[:, 1]) + sc * (a[:, 1] - b[:, 1])) / d
    v = (sa * (c[:, 0] - b[:, 0]) + sb * (a[:, 0] - c[:, 0]) + sc * (b[:, 0] - a[:, 0])) / d
    return np.column_stack([u, v]), np.hypot(a[:, 0] - u, a[:, 1] - v)


def ring_of_beads(centres: np.ndarray, beads: int, max_influence: float, min_beads: int = SPLIT_MIN_BEADS):
    """A ring of `beads` beads among bead centres (N x 2 [px]) of more than one ring (two
    rings whose beads join) or of a ring and other things: ((u, v), the centres kept, the
    indices of the centres on its ellipse), a steady_ring fit of at least min_beads of the
    centres; None when there is none.

    The circle through every triple of centres whose bead spacing (2 R sin(pi / beads)) is
    that of its centres within SPLIT_SPACING, with the most centres within SPLIT_CIRCLE x R of
    it, is a ring's first guess; the ellipse (cv2.fitEllipse) of those centres, refitted on
    the centres within SPLIT_ELLIPSE x the spacing of it, its beads; their labels and centre
    are the bead homography's (steady_ring with the known count: the rms, the bead influence).
    A ring of another count (a 17-bead labelling) fails the bead homography of `beads` as it
    does on its own."""
    p = np.asarray(centres, dtype=np.float64)
    if beads <= 0 or len(p) < min_beads:
        return None
    gap = np.hypot(p[:, None, 0] - p[None, :, 0], p[:, None, 1] - p[None, :, 1])
    np.fill_diagonal(gap, np.inf)
    nearest = gap.min(axis=1)
    typical = float(np.median(nearest))
    # the circles through triples of beads that are no neighbours (a circle through three
    # neighbours is poorly determined) and within a ring's diameter (spacing / sin(pi / N))
    # of each other; those whose bead spacing is far from the centres' typical one hold no ring
    centre, radius = _circumcircles(p, (gap >= 1.5 * typical) & (gap <= 1.5 * typical / math.sin(math.pi / beads)))
    spacing = 2.0 * radius * math.sin(math.pi / beads)
    sane = (spacing >= 0.7 * typical) & (spacing <= 1.5 * typical)
    centre, radius = centre[sane], radius[sane]
    if len(radius) == 0:
        return None
    off = np.abs(np.hypot(p[None, :, 0] - centre[:, :1], p[None, :, 1] - centre[:, 1:]) - radius[:, None])
    on = off <= SPLIT_CIRCLE * radius[:, None]
    count = on.sum(axis=1)
    many = np.nonzero(count >= min_beads)[0]
    if len(many) == 0:
        return None
    # each circle's median nearest-neighbour distance of its centres (np.nanmedian's, at a
    # tenth of its cost): the off-circle ones sorted last as inf
    ranked = np.sort(np.where(on[many], nearest[None, :], np.inf), axis=1)
    n = count[many]
    rows = np.arange(len(many))
    median = 0.5 * (ranked[rows, (n - 1) // 2] + ranked[rows, n // 2])
    spacing = 2.0 * radius[many] * math.sin(math.pi / beads)
    good = np.abs(spacing - median) <= SPLIT_SPACING * median
    if not good.any():
        return None
    order = many[good][np.argsort(-count[many[good]], kind="stable")]
    median = dict(zip(many[good].tolist(), median[good].tolist()))
    tried = set()
    for t in order[:SPLIT_GUESSES]:
        members = np.nonzero(on[t])[0]
        key = tuple(members)
        if key in tried:
            continue
        tried.add(key)
        for _ in range(4):
            if len(members) < min_beads:
                break
            ellipse = cv2.fitEllipse(p[members].astype(np.float32))
            d = np.abs(tracking.conic_distance(tracking.ellipse_conic(ellipse), p))
            again = np.nonzero(d <= SPLIT_ELLIPSE * median[t])[0]
            if np.array_equal(again, members):
                break
            members = again
        if len(members) < min_beads:
            continue
        steady = steady_ring(p[members], max_influence, beads)
        if steady is not None and len(steady[1]) >= min_beads:
            return steady[0], steady[1], members
    return None


RING_BOX_SLACK = 1.4   # a ring's pixels span at most this times its bead centres' extent


def _clean_ring(sub: np.ndarray, config: StereoTrackerConfig, centres: np.ndarray | None = None):
    """(Blob, the mask's pixels it holds) of ring_bead_fit, kept only when its pixels lie about its beads: the box of the
    pixels at most RING_BOX_SLACK x the bead centres' (a ring's beads are a fifth of its
    diameter). Pixels beyond are another red thing joined to the ring: the fit is redone on
    the pixels within that box of the beads, and refused when they still spread beyond it
    (other red things among the beads move the fitted centre). centres: sub's
    core.tracking.mask_bead_centres when the caller has them."""
    for k in range(2):
        # the caller's centres are the first mask's only
        found = tracking.ring_bead_fit(sub, config.min_area, config.ring_beads, centres if k == 0 else None)
        if found is None:
            return None
        blob, centres = found
        lo, hi = centres.min(axis=0), centres.max(axis=0)
        grow = 0.5 * (RING_BOX_SLACK - 1.0) * (hi - lo)
        bx, by, bw, bh = cv2.boundingRect(cv2.findNonZero(sub))
        if bx >= lo[0] - grow[0] - 1 and by >= lo[1] - grow[1] - 1 and \
                bx + bw <= hi[0] + grow[0] + 2 and by + bh <= hi[1] + grow[1] + 2:
            steady = steady_ring(centres, config.max_bead_influence, config.ring_beads)
            if steady is None:
                return None
            blob = Blob(True, steady[0][0], steady[0][1], blob.area)
            if ring_clutter(sub, steady[1], blob, config.min_area, config.max_ring_shift, config.ring_beads,
                            config.max_bead_influence):
                return None
            return blob, sub, steady[1]
        x0, y0 = (np.floor(lo - grow)).astype(int).clip(0)
        x1, y1 = np.ceil(hi + grow).astype(int) + 1
        inner = np.zeros_like(sub)
        inner[y0:y1, x0:x1] = sub[y0:y1, x0:x1]
        sub = inner
    return _band_ring(sub, config)


def _band_ring(sub: np.ndarray, config: StereoTrackerConfig):
    """_clean_ring's last resort for a ring with other things of its colour along it (fur
    across the beads, within their box): the fit on its pixels within ring_band alone, taken
    when the fit on all of them agrees within max_ring_shift px."""
    found = tracking.ring_bead_fit(sub, config.min_area, config.ring_beads)
    if found is None:
        return None
    steady = steady_ring(found[1], config.max_bead_influence, config.ring_beads)
    if steady is None:
        return None
    inner = sub & ring_band(sub, steady[1])
    again = tracking.ring_bead_fit(inner, config.min_area, config.ring_beads)
    if again is None:
        return None
    again = steady_ring(again[1], config.max_bead_influence, config.ring_beads)
    if again is None or math.dist(again[0], steady[0]) > config.max_ring_shift:
        return None
    return Blob(True, again[0][0], again[0][1], float(np.count_nonzero(inner))), inner, again[1]


def _split_ring(sub: np.ndarray, config: StereoTrackerConfig, centres: np.ndarray | None = None) -> list:
    """[(Blob, the mask's pixels it holds, its bead centres, rest), ...] of the rings in a group that _clean_ring
    refused (rings touching rings, beads hidden or joined to other red things): the ring of
    its bead centres (ring_of_beads), then the next among the centres left, or among the bead
    centres of the pixels left off its ring_band (a smaller ring's beads, whose cores a
    larger ring's set the threshold of), at most SPLIT_MAX_RINGS. Each is checked as
    _band_ring checks a ring: its pixels within ring_band of its beads alone (another
    ring's, a ball's left out) fitted again must agree within max_ring_shift px. None at all
    ([]) when a ring fails that check or when more than SPLIT_MAX_REST bead centres are left
    on no ring: the rest may be the target's ring, hidden in part, beside a decoy's whole one.
    centres: sub's core.tracking.mask_bead_centres when the caller has them."""
    out, mask = [], sub
    pools = [tracking.mask_bead_centres(sub) if centres is None else centres]
    least = SPLIT_MIN_BEADS
    while True:
        found = None
        if len(out) < SPLIT_MAX_RINGS:
            for pool in pools:
                found = ring_of_beads(pool, config.ring_beads, config.max_bead_influence, least)
                if found is not None:
                    break
        if found is None and out and least > tracking.RING_MIN_BEADS and config.pieced_rings and \
                max(len(pool) for pool in pools) > SPLIT_MAX_REST:
            least = tracking.RING_MIN_BEADS     # the rest: another ring, hidden in part, found too
            continue
        if found is None:
            return out if max(len(pool) for pool in pools) <= SPLIT_MAX_REST else []
        uv, kept, members = found
        band = ring_band(mask, kept)
        inner = mask & band
        rest = least < SPLIT_MIN_BEADS      # the other ring's band holds this one's cut beads: no refit
        again = None if rest else tracking.ring_bead_fit(inner, config.min_area, config.ring_beads)
        again = None if again is None else steady_ring(again[1], config.max_bead_influence, config.ring_beads)
        if not rest and (again is None or math.dist(again[0], uv) > config.max_ring_shift):
            return []
        out.append((Blob(True, uv[0], uv[1], float(np.count_nonzero(inner))), inner, kept, rest))
        mask = mask & ~band
        pools = [np.delete(pool, members, axis=0), tracking.mask_bead_centres(mask)]


OUTLINE_MAX_GAP = 0.6 * math.pi    # [rad] the largest arc of the ring an outline may miss
OUTLINE_MAX_BAND = 0.25            # the band's half width (95 % of its pixels) over its radius
OUTLINE_HOLE = 0.6                 # no pixel within this x its radius of the centre
OUTLINE_CLUTTER = 0.3              # pixels farther than this x its radius from the circle: clutter
OUTLINE_CONFIDENCE = 0.5           # the largest confidence of a ring found by its outlines
OUTLINE_DETAIL = "coarse: ring outline"


def ring_outline(sub: np.ndarray, width: int, config: StereoTrackerConfig):
    """(u, v, radius, band) [px, sub's coordinates; band: sub without the pixels off the
    ring's band] of a ring whose beads merged (blur, JPEG: no bead homography holds), from its
    outline: the circle fitted to its pixels (core.tracking.fit_circle), refitted without the
    pixels farther than OUTLINE_CLUTTER x its radius from it (other things of its colour joined
    to the ring: at most RING_MAX_CLUTTER of them), kept only when the rest form a ring's band
    about it (95 % within OUTLINE_MAX_BAND x the radius of the circle), round it (no gap over
    OUTLINE_MAX_GAP), with its hole empty (no pixel at all within OUTLINE_HOLE x the radius of
    the centre) and of a ring's size; None otherwise. Under perspective the circle's centre is not
    the image of the ring's centre (up to ~0.8 px for the simulation's ring,
    core.tracking.bead_ring_centre): the candidate's point is ring_conic_centre's, which
    starts from this circle."""
    points = cv2.findNonZero(sub)
    if points is None or len(points) < 4 * config.min_area:
        return None
    p = points.reshape(-1, 2).astype(np.float64)
    keep = np.ones(len(p), bool)
    for _ in range(8):
        cu, cv, radius = tracking.fit_circle(p[keep])
        if not math.isfinite(radius):
            return None
        near = np.abs(np.hypot(p[:, 0] - cu, p[:, 1] - cv) - radius) <= OUTLINE_CLUTTER * radius
        if np.array_equal(near, keep) or near.sum() < 4 * config.min_area:
            break
        keep = near
    if not keep.all():
        cu, cv, radius = tracking.fit_circle(p[keep])
    if keep.sum() < (1.0 - RING_MAX_CLUTTER) * len(p) or not \
            (math.isfinite(radius) and config.ring_radius[0] * width <= radius <= config.ring_radius[1] * width):
        return None
    q = p[keep]
    d = np.hypot(q[:, 0] - cu, q[:, 1] - cv)
    # the hole holds no pixel of the colour at all (a disc is no ring, clutter or not)
    if np.hypot(p[:, 0] - cu, p[:, 1] - cv).min() < OUTLINE_HOLE * radius or \
            np.percentile(np.abs(d - radius), 95) > OUTLINE_MAX_BAND * radius:
        return None
    gaps = tracking._circular_gaps(np.sort(np.arctan2(q[:, 1] - cv, q[:, 0] - cu)))
    if gaps.max() > OUTLINE_MAX_GAP:
        return None
    band = sub
    if not keep.all():
        band = np.zeros_like(sub)
        band[q[:, 1].astype(int), q[:, 0].astype(int)] = 255
    return cu, cv, radius, band


# The concentric-conic centre of a ring found by its outline (ring_conic_centre)
CONIC_MAX_RMS = 0.8           # [px] rms distance of each edge's kept points from its ellipse
CONIC_MIN_KEPT = 0.6          # the fraction of each edge's points its ellipse must keep
CONIC_MAX_OFF = 0.1           # the centre's distance from the outline circle's over its radius
CONIC_MARGIN = 8              # [px] of colour about the mask read for its edges
CONIC_RATIO = (0.5, 0.9)      # inner over outer edge radius in the ring's plane (the band)
CONIC_CLOSING = 2.0           # the grey closing's disk radius over the band's half width
CONIC_MAX_RADIAL = 0.5        # an edge point whose contour runs more radially than this
                              # (|cos| of tangent to radius) is an occluder's edge


def ring_edges(rgb: np.ndarray, mask: np.ndarray, centre, radius: float):
    """(outer, inner) sub-pixel edge points (N x 2 each, mask coordinates) of a ring's band:
    the 0.5 contour of core.tracking.coverage (each border pixel's unmixed fraction of the
    ring's colour against its local background, so that a dark or a light background shifts
    no edge) closed by a bead-sized disk (grey closing: the dips between beads filled, the band's
    envelopes), its points split by their distance from centre about radius (the
    outline's circle); points where the contour runs across the band (an occluder's edge)
    are left out. None when there are no points."""
    from skimage import measure   # scikit-image (pinned); imported only with ring_outline on
    pad = 2
    m = np.pad((mask > 0).view(np.uint8), pad)
    img = np.pad(rgb, ((pad, pad), (pad, pad), (0, 0)), mode="edge")
    size = 2 * int(math.ceil(CONIC_CLOSING * cv2.distanceTransform(m, cv2.DIST_L2, 5).max())) + 1
    disk = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (size, size))
    weight = cv2.morphologyEx(tracking.coverage(img, m > 0).astype(np.float32), cv2.MORPH_CLOSE, disk)
    c = np.asarray(centre, dtype=np.float64) + pad
    outer, inner = [], []
    for contour in measure.find_contours(weight, 0.5):
        p = contour[:, ::-1]
        if len(p) < 3:
            continue
        tangent = np.gradient(p, axis=0)
        radial = p - c
        r = np.hypot(radial[:, 0], radial[:, 1])
        cos = np.abs(np.einsum("ij,ij->i", tangent, radial)) / np.maximum(np.hypot(tangent[:, 0], tangent[:, 1]) * r, 1e-9)
        along = cos <= CONIC_MAX_RADIAL
        outer.append(p[along & (r > radius)])
        inner.append(p[along & (r <= radius)])
    if not outer:
        return None
    return np.concatenate(outer) - pad, np.concatenate(inner) - pad


def ring_conic_centre(rgb: np.ndarray, mask: np.ndarray, centre, radius: float,
                      max_gap: float = 0.2):
    """((u, v) [px, mask coordinates], '') of the image of a ring's centre from the ellipses of
    its band's outer and inner edges (ring_edges; core.tracking.fit_conic,
    concentric_centre): exact under perspective, where the outline circle's centre is not.
    (None, why) when an edge has too few points, its ellipse leaves more than 1 -
    CONIC_MIN_KEPT of them or a gap over OUTLINE_MAX_GAP or fits them worse than
    CONIC_MAX_RMS, or the two ellipses are no images of concentric circles of a ring's
    band (eigen-gap over max_gap, radius ratio outside CONIC_RATIO), or the centre lies
    farther than CONIC_MAX_OFF x radius from the outline circle's centre."""
    edges = ring_edges(rgb, mask, centre, radius)
    if edges is None:
        return None, "no edges"
    fits = [tracking.fit_conic(e) for e in edges]
    for name, fit in zip(("outer", "inner"), fits):
        if fit is None:
            return None, f"no {name} ellipse"
        if fit.kept < CONIC_MIN_KEPT * fit.points or fit.gap > OUTLINE_MAX_GAP or fit.rms > CONIC_MAX_RMS:
            return None, f"{name} edge off its ellipse"
    found = tracking.concentric_centre(fits[0].conic, fits[1].conic)
    if found is None:
        return None, "no concentric centre"
    point, ratio, gap = found
    if gap > max_gap or not CONIC_RATIO[0] <= ratio <= CONIC_RATIO[1]:
        return None, "not concentric"
    if math.dist(point, centre) > CONIC_MAX_OFF * radius:
        return None, "centre off the outline"
    return point, ""


def _peeled(sub: np.ndarray, width: int):
    """sub without what is thicker than a bead (beads touching a ball, a patch of the ring's
    colour): its pixels farther than 3, 5, 8 px (at 320 px width) from the background, grown
    back by as much, taken away; one mask per thickness, while there is such a core."""
    dist = cv2.distanceTransform((sub > 0).astype(np.uint8), cv2.DIST_L2, 5)
    for thick in (3.0, 5.0, 8.0):
        thick *= width / 320.0
        core = (dist > thick).view(np.uint8)
        if not core.any():
            return
        size = 2 * int(math.ceil(thick)) + 3
        yield sub & ~cv2.dilate(core * 255, cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (size, size)))


BEAD_CONTRAST_REACH = 3.0   # [px at 320 px width] the neighbourhood of bead_contrast_mask
BEAD_CONTRAST_SMOOTH = 1.0  # [px at 320 px width] its chroma's Gaussian sigma
CONTRAST_MIN_SHARE = 0.625  # of a ring's beads (ring_beads, else TARGET_RING_BEADS) its fit on the contrast mask keeps


def bead_contrast_mask(sub: np.ndarray, chroma: np.ndarray, fraction: float, width: int) -> np.ndarray:
    """sub (uint8) less its pixels whose chroma (max - min of the channels, sub's shape),
    smoothed, is under `fraction` of the largest within BEAD_CONTRAST_REACH: a bead's colour
    is strongest at its middle and the background shows between beads, so beads that the
    mask joined part again (their gaps hold the ring's hue, smeared in by the lens's blur and
    the compression's halved chroma, but not its strength)."""
    scale = width / 320.0
    smooth = cv2.GaussianBlur(chroma, (0, 0), BEAD_CONTRAST_SMOOTH * scale)
    reach = max(1, int(round(BEAD_CONTRAST_REACH * scale)))
    peak = cv2.dilate(smooth, cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * reach + 1,) * 2))
    return sub & (smooth >= fraction * peak).view(np.uint8) * 255


def _contrast_candidates(sub: np.ndarray, hsv: np.ndarray, origin, config: StereoTrackerConfig, width: int,
                         image: np.ndarray, local=(0, 0)) -> list[Candidate]:
    """The rings of a group's mask (sub, at local in hsv and image, origin in the full image)
    searched again on its bead_contrast_mask, each fitted to at least CONTRAST_MIN_SHARE of
    its beads (a part of a ring, the rest hidden or merged with a decoy ring across it, fits
    within the rms and pixels off), its area the pixels of sub within its box (as the other
    eye's plain mask counts them)."""
    lx, ly = local
    h, w = sub.shape
    s = hsv[ly:ly + h, lx:lx + w].astype(np.float32)
    sharp = bead_contrast_mask(sub, s[..., 1] * s[..., 2] / 255.0, config.bead_contrast, width)
    least = math.ceil(CONTRAST_MIN_SHARE * (config.ring_beads or TARGET_RING_BEADS))
    found = [f for f in _ring_search(sharp, hsv, image, config, origin, width, local, contrast=False)
             if f.beads >= least]
    if not found and config.ring_beads > 0:
        # beads the contrast mask parted are its components: their centroids, one ring of them
        n, _, stats, centroids = tracking.components(sharp)
        ring = ring_of_beads(centroids[1:][_bead_like(stats[1:], config, width)], config.ring_beads,
                             config.max_bead_influence)
        if ring is not None and len(ring[1]) >= least:
            (u, v), kept, _ = ring
            lo, hi = np.floor(kept.min(axis=0)).astype(int), np.ceil(kept.max(axis=0)).astype(int)
            pad = int(math.ceil(0.5 * np.median(stats[1:, 2])))
            (x0, y0), (x1, y1) = (lo - pad).clip(0), hi + pad + 1
            found = [Candidate(Blob(True, u + origin[0], v + origin[1], 0.0),
                               (x0 + origin[0], y0 + origin[1], x1 - x0, y1 - y0), beads=len(kept),
                               radius=bead_radius(kept, (u, v)))]
    out = []
    for f in found:
        bx, by, bw, bh = f.box
        x0, y0 = bx - origin[0], by - origin[1]
        area = float(np.count_nonzero(sub[max(y0, 0):y0 + bh, max(x0, 0):x0 + bw]))
        out.append(dataclasses.replace(f, blob=Blob(True, f.blob.u, f.blob.v, area)))
    return out


def _ring_candidates(sub: np.ndarray, origin, config: StereoTrackerConfig, width: int,
                     image: np.ndarray, local=(0, 0), centres: np.ndarray | None = None) -> list[Candidate]:
    """The ring candidates of a mask holding one group's pixels (origin: its top-left in the
    full image; local: in image, the colour crop searched; centres: sub's
    core.tracking.mask_bead_centres when the caller has them): the group as one ring
    (_ring_candidate) or, when it is none, the rings split from it (_split_ring)."""
    centres = tracking.mask_bead_centres(sub) if centres is None else centres
    # the peeled masks and their bead centres, computed once, when needed
    peels = functools.cache(lambda: [(m, tracking.mask_bead_centres(m)) for m in _peeled(sub, width)])
    one = _ring_candidate(sub, origin, config, width, image, local, centres, peels)
    if one is not None and not one.outline and \
            (not config.pieced_rings or len(centres) - one.beads <= SPLIT_MAX_REST):
        return [one]    # (pieced_rings: a ring of a peeled mask, many beads left, is split too)
    x, y = origin
    out = []
    split = []
    for mask, mask_centres in ([(sub, centres), *peels()] if config.ring_beads > 0 else []):
        split = _split_ring(mask, config, mask_centres)
        if split:
            break
    for blob, mask, kept, rest in split:
        bx, by, bw, bh = cv2.boundingRect(cv2.findNonZero(mask))
        if sized((bx, by, bw, bh), width, config.ring_radius):
            out.append(Candidate(Blob(True, blob.u + x, blob.v + y, blob.area), (bx + x, by + y, bw, bh),
                                 beads=len(kept), coarse=rest and len(kept) < PIECED_MIN_BEADS,
                                 radius=bead_radius(kept, (blob.u, blob.v))))
    if one is not None and (not out or config.pieced_rings and
                            all(math.hypot(one.blob.u - c.blob.u, one.blob.v - c.blob.v) > 1.0 for c in out)):
        out.append(one)
    return out


def _ring_candidate(sub: np.ndarray, origin, config: StereoTrackerConfig, width: int,
                    image: np.ndarray, local=(0, 0), centres: np.ndarray | None = None,
                    peels=None) -> Candidate | None:
    """The ring candidate of a mask holding one group's pixels as one ring (origin: its
    top-left in the full image; local: in image, the colour crop searched; centres: sub's
    core.tracking.mask_bead_centres, peels: a callable giving its _peeled masks, (mask, its
    centres) each, when the caller has them)."""
    found = _clean_ring(sub, config, centres)
    if found is None:
        for peeled, peeled_centres in (peels() if peels is not None else ((m, None) for m in _peeled(sub, width))):
            found = _clean_ring(peeled, config, peeled_centres)
            if found is not None:
                break
    x, y = origin
    if found is None:
        outline = ring_outline(sub, width, config) if config.ring_outline else None
        if outline is None:
            return None
        # the image of the ring's centre from its band's edges, in the colour about the mask
        lx, ly = local
        x0, y0 = max(lx - CONIC_MARGIN, 0), max(ly - CONIC_MARGIN, 0)
        x1, y1 = min(lx + sub.shape[1] + CONIC_MARGIN, image.shape[1]), min(ly + sub.shape[0] + CONIC_MARGIN, image.shape[0])
        mask = np.zeros((y1 - y0, x1 - x0), np.uint8)
        mask[ly - y0:ly - y0 + sub.shape[0], lx - x0:lx - x0 + sub.shape[1]] = outline[3]
        dx, dy = lx - x0, ly - y0
        point, _ = ring_conic_centre(image[y0:y1, x0:x1], mask, (outline[0] + dx, outline[1] + dy), outline[2],
                                     config.max_conic_gap)
        if point is None:
            return None
        bx, by, bw, bh = cv2.boundingRect(cv2.findNonZero(sub))
        return Candidate(Blob(True, point[0] - dx + x, point[1] - dy + y, float(np.count_nonzero(sub))),
                         (bx + x, by + y, bw, bh), outline[2])
    blob, sub, kept = found
    bx, by, bw, bh = cv2.boundingRect(cv2.findNonZero(sub))
    if not sized((bx, by, bw, bh), width, config.ring_radius):
        return None
    return Candidate(Blob(True, blob.u + x, blob.v + y, blob.area), (bx + x, by + y, bw, bh), beads=len(kept),
                     radius=bead_radius(kept, (blob.u, blob.v)))


def candidates(kind: str, hsv: np.ndarray, image: np.ndarray, ranges: Sequence[HsvRange],
               config: StereoTrackerConfig, origin=(0, 0), width: int | None = None,
               cut=None) -> list[Candidate]:
    """The blobs of the ranges in hsv (a crop of the image at origin (u, v)) that pass the
    shape test of kind ('sphere', 'blob', 'ring'), in full-image coordinates; width: the
    full image's width [px] (the size tests' scale; default the crop's). cut: a sphere's
    prior ((u, v), search radius, expected image radius) [px, full image]: a blob that fails
    the shape tests may still pass cut_sphere's (Candidate.cut) or, with config.coarse_tip,
    coarse_sphere's (Candidate.coarse); so must a blob that passes them holding less than
    WHOLE_SHARE of the expected disc (a part of the marker: its centroid, or its circle of a
    short contour, pixels off; whole markers hold 0.84-1.04 of it, docs/tracking.md)."""
    mask = tracking.threshold(hsv, ranges)
    ox, oy = origin
    width = width or hsv.shape[1]
    out = []
    if kind == "ring":
        return _ring_search(mask, hsv, image, config, origin, width, contrast=config.bead_contrast > 0)
    n, labels, stats, _ = tracking.components(mask)
    for k in range(1, n):
        x, y, w, h, area = stats[k]
        if area < config.min_area:
            continue
        if not sized((x, y, w, h), width, config.sphere_radius) and kind == "sphere":
            continue
        # the component about its box only, with the 5 px the sub-pixel refinement reads
        # (a full-image mask per component costs the image's size for every blob of a photo)
        x0, y0 = max(int(x) - 6, 0), max(int(y) - 6, 0)
        x1, y1 = min(int(x + w) + 6, mask.shape[1]), min(int(y + h) + 6, mask.shape[0])
        component = labels[y0:y1, x0:x1] == k
        found = (component, (int(x) - x0, int(y) - y0, int(w), int(h)))
        is_cut = False
        # the sphere's prior in the component's coordinates
        prior = None if kind != "sphere" or cut is None else \
            ((cut[0][0] - x0 - ox, cut[0][1] - y0 - oy), cut[1], cut[2])
        if not compact(component[y - y0:y - y0 + h, x - x0:x - x0 + w], (x, y, w, h), config) and \
                not (kind == "sphere" and hidden_sphere(found, width, config)) or \
                prior is not None and area < WHOLE_SHARE * math.pi * cut[2] ** 2:
            if prior is None:
                continue
            circle = tracking._component_circle(found, tracking.SPHERE_INNER_TOL)
            if not cut_sphere(found, prior, circle):
                fit = coarse_sphere(found, prior, circle) if config.coarse_tip else None
                if fit is not None:     # its point the circle's, its area the disc's (the stereo test)
                    out.append(Candidate(Blob(True, fit.u + x0 + ox, fit.v + y0 + oy, math.pi * fit.radius ** 2),
                                         (int(x) + ox, int(y) + oy, int(w), int(h)), coarse=True))
                continue
            is_cut = True
        crop = image[y0:y1, x0:x1]
        blob = tracking._sphere_blob(found, config.min_area, crop) if kind == "sphere" else \
            tracking._component_blob(found, config.min_area, crop)
        if blob.found and prior is not None and not is_cut:
            # with the marker's expected size: a blob larger than it is the marker and more
            if spills(found, (blob.u, blob.v), cut[2]):
                fit = merged_sphere(found, prior) if config.coarse_tip else None
                if fit is not None:
                    out.append(Candidate(Blob(True, fit.u + x0 + ox, fit.v + y0 + oy, math.pi * fit.radius ** 2),
                                         (int(x) + ox, int(y) + oy, int(w), int(h)), coarse=True, merged=True))
                continue
        if blob.found:
            out.append(Candidate(Blob(True, blob.u + x0 + ox, blob.v + y0 + oy, blob.area),
                                 (int(x) + ox, int(y) + oy, int(w), int(h)), cut=is_cut))
    return out


def _ring_search(mask: np.ndarray, hsv: np.ndarray, image: np.ndarray, config: StereoTrackerConfig, origin,
                 width: int, local=(0, 0), contrast: bool = False) -> list[Candidate]:
    """candidates' rings of a threshold mask (at local in hsv and image, whose top-left is at
    origin in the full image): its ring-sized components (grown by ring_join) and its bead
    groups; contrast: a component that gives none, or one too large for a ring (the ring's
    beads joined to a red cup behind it), is searched again on its bead_contrast_mask
    (_contrast_candidates)."""
    ox, oy = origin
    lx, ly = local
    out = []

    def add(found):
        out.extend(f for f in found if all(math.hypot(f.blob.u - c.blob.u, f.blob.v - c.blob.v) > 1.0 for c in out))

    grown = mask if config.ring_join <= 0 else \
        cv2.dilate(mask, np.ones((2 * config.ring_join + 1,) * 2, np.uint8))
    n, labels, stats, _ = tracking.components(grown)
    pieces = []     # (bead centres in mask coordinates, label) of the groups that gave no ring
    for k in range(1, n):
        x, y, w, h, area = stats[k]
        box = (x, y, w - 2 * config.ring_join, h - 2 * config.ring_join)
        if area < config.min_area:
            continue    # too small for a bead
        large = not sized(box, width, (0.0, config.ring_radius[1]))
        if large and not contrast:
            continue    # too large for a ring
        sub = mask[y:y + h, x:x + w] & (labels[y:y + h, x:x + w] == k).view(np.uint8) * 255
        if large:   # a ring's beads may touch a large thing of its colour: parted on their chroma
            add(_contrast_candidates(sub, hsv, (x + ox, y + oy), config, width, image, (x + lx, y + ly)))
            continue
        if not sized(box, width, config.ring_radius):
            if config.pieced_rings:     # a part of a ring (a few beads): a piece only
                pieces.append((tracking.mask_bead_centres(sub) + (x, y), k))
            continue
        centres = tracking.mask_bead_centres(sub)
        found = _ring_candidates(sub, (x + ox, y + oy), config, width, image, (x + lx, y + ly), centres)
        if not found and contrast:
            found = _contrast_candidates(sub, hsv, (x + ox, y + oy), config, width, image, (x + lx, y + ly))
        if not found and config.pieced_rings:
            pieces.append((centres + (x, y), k))
        add(found)
    for sub in _bead_groups(mask, config, width):
        add(_ring_candidates(sub, (ox, oy), config, width, image, local))
    if pieces:
        add(_pieced_ring(mask, labels, pieces, config, width, origin))
    return out


PIECED_MIN_BEADS = 10   # whole beads of the known count a ring pieced from its parts must keep
PIECED_DETAIL = "partly hidden: pieced from the parts of its ring"
RING_PART_DETAIL = "coarse: a ring hidden in part, beside another in one group of its colour"


def _pieced_ring(mask: np.ndarray, labels: np.ndarray, pieces: list, config: StereoTrackerConfig, width: int,
                 origin) -> list[Candidate]:
    """[the Candidate] of a ring cut in parts by something in front of it (the shank across
    the target's beads), from the bead centres of the groups (mask coordinates, the labels of
    mask's grown components) that gave no ring on their own: the ring of the known bead count
    among them (ring_of_beads, at least PIECED_MIN_BEADS beads, from two groups or more),
    checked as _split_ring checks a ring (its groups' pixels within ring_band fitted again
    agree within max_ring_shift px); [] when there is none."""
    if config.ring_beads <= 0 or sum(len(c) for c, _ in pieces) < PIECED_MIN_BEADS:
        return []
    centres = np.concatenate([c for c, _ in pieces])
    owner = np.concatenate([np.full(len(c), k) for c, k in pieces])
    found = ring_of_beads(centres, config.ring_beads, config.max_bead_influence, PIECED_MIN_BEADS)
    if found is None:
        return []
    uv, kept, members = found
    parts = np.unique(owner[members])
    if len(parts) < 2:
        return []   # one group's ring is that group's own search's to find
    lut = np.zeros(labels.max() + 1, np.uint8)
    lut[parts] = 255
    sub = mask & lut[labels]
    inner = sub & ring_band(sub, kept)
    again = tracking.ring_bead_fit(inner, config.min_area, config.ring_beads)
    again = None if again is None else steady_ring(again[1], config.max_bead_influence, config.ring_beads)
    if again is None or math.dist(again[0], uv) > config.max_ring_shift:
        return []
    bx, by, bw, bh = cv2.boundingRect(cv2.findNonZero(inner))
    if not sized((bx, by, bw, bh), width, config.ring_radius):
        return []
    ox, oy = origin
    return [Candidate(Blob(True, uv[0] + ox, uv[1] + oy, float(np.count_nonzero(inner))),
                      (bx + ox, by + oy, bw, bh), beads=len(kept), pieced=True, radius=bead_radius(kept, uv))]


def bead_radius(kept: np.ndarray, uv) -> float:
    """[px] the median distance of a ring's bead centres from its point (same coordinates)."""
    return float(np.median(np.hypot(kept[:, 0] - uv[0], kept[:, 1] - uv[1])))


def consistent(a: Candidate, b: Candidate, config: StereoTrackerConfig, rows=None) -> bool:
    """The stereo test: rows within row_tolerance (rows: a callable giving the pair's row
    distance [px] from its image points, the epipolar one; None: |v_L - v_R|), sizes within
    max_area_ratio (areas; two rings fitted to their beads: the squared ratio of their bead
    radii); a ring found by its outline pairs only with one found so in the other eye, radii
    within max_outline_ratio."""
    gap = abs(a.blob.v - b.blob.v) if rows is None else rows(((a.blob.u, a.blob.v), (b.blob.u, b.blob.v)))
    if not gap <= config.row_tolerance:
        return False
    if (a.outline > 0) != (b.outline > 0):
        return False
    if a.outline > 0 and not 1.0 / config.max_outline_ratio <= a.outline / b.outline <= config.max_outline_ratio:
        return False
    if a.radius > 0 and b.radius > 0:
        ratio = (a.radius / b.radius) ** 2
    else:
        ratio = a.blob.area / b.blob.area if b.blob.area > 0 else math.inf
    return 1.0 / config.max_area_ratio <= ratio <= config.max_area_ratio


class StereoTracker:
    """Tracks the named features in stereo frames (see the module doc).

    finders: name -> (ranges, kind) as core.tracking.feature_finders gives them; rois: name ->
    (x, y, w, h) [px] where the feature is searched when it is not tracked (None or absent:
    the whole image; at start-up on a cluttered scene a region of interest tells the tracker
    where to look instead of letting it guess)."""

    def __init__(self, finders: dict, config: StereoTrackerConfig | None = None,
                 rois: dict | None = None, reproject=None):
        for name, (_, kind) in finders.items():
            if kind not in ("sphere", "blob", "ring"):
                raise ValueError(f"{name}: kind must be 'sphere', 'blob' or 'ring', got {kind!r}")
        self.finders = dict(finders)
        self.config = config or StereoTrackerConfig()
        self.rois = {n: (rois or {}).get(n) for n in finders}
        self.last: dict[str, tuple[Candidate, Candidate] | None] = {n: None for n in finders}
        self.confidence: dict[str, float] = {n: 0.0 for n in finders}
        self.full_searches = 0   # searches outside a window (not tracked, or the window failed)
        # the target's last confident image points and the view (track's `view`) they were
        # seen from; reproject(points, view_then, view_now) -> the points now, or None (see track)
        self.anchor: tuple | None = None
        self.anchor_seen = False   # the anchor as seen from its view, not reprojected to it
        self.reproject = reproject
        self._view = None
        # per feature with a prior: (frames since, each image's last find off its prior [px])
        self._offsets: dict[str, tuple[int, np.ndarray]] = {}
        self._recent: tuple | None = None   # (view, the target's last confident finds [2 x 2 px])

    def reset(self, windows_only: bool = False) -> None:
        """Forget where the features were: the windows and (unless windows_only) the target's
        last confident position (target_max_jump's anchor): a target moved on purpose."""
        for name in self.last:
            self.last[name] = None
        self._offsets.clear()
        if not windows_only:
            self.anchor = None
            self._recent = None

    def windows(self, name: str) -> list[tuple[int, int, int, int]] | None:
        """The (x0, y0, x1, y1) windows (left, right) of a tracked feature, None when not tracked."""
        last = self.last[name]
        if last is None:
            return None
        out = []
        for c in last:
            x, y, w, h = c.box
            mx = int(self.config.margin * w) + self.config.pad
            my = int(self.config.margin * h) + self.config.pad
            out.append((x - mx, y - my, x + w + mx, y + h + my))
        return out

    def track(self, left: np.ndarray, right: np.ndarray, encoding: str = "rgb8",
              priors: dict | None = None, view=None, reach: dict | None = None,
              rows=None) -> dict[str, StereoFeature]:
        """name -> StereoFeature of one stereo frame (HxWx3 uint8 images). priors: name ->
        (((u_L, v_L), (u_R, v_R)), radius [px][, (r_L, r_R) [px]]): where a model puts the
        feature (the tip from the joint angles and the URDF); candidates farther than radius
        from it are not the feature. Only a prior: the point itself is still the image's. With
        the feature's expected image radius in each eye (a sphere: the URDF's marker at the
        prior's distance) a sphere cut by something in front of it may pass cut_sphere's
        looser test within the radius (detail CUT_DETAIL); the stereo test still holds.

        view: the cameras' angles of this frame (a tuple of floats; None: not known). The
        target's last confident position (target_max_jump) is kept with the view it was seen
        from; a frame from another view moves it by reproject(points, view_then, view_now)
        (None, or no reproject: the position is forgotten and the next confident find is
        the new one), so that a rule for still cameras does not stop cameras that move.

        reach: name -> check(((u_L, v_L), (u_R, v_R))) -> '' or why the stereo pair of image
        points is not the feature (core.reach.reach_check: its point beyond the leg's reach).
        A pair that fails is no candidate: dropped before the uniqueness decision, so a
        feature is never taken (nor target_max_jump anchored) on it; none left: lost, why.

        rows: a callable taking a pair's image points ((u_L, v_L), (u_R, v_R)) [px] that gives
        their row distance [px] for the stereo test (core.reach.epipolar_distance with the
        frame's cameras: the right point's distance from the left one's epipolar line); None:
        the difference of their rows."""
        images = (np.asarray(left), np.asarray(right))
        reach = reach or {}
        full_hsv: list[np.ndarray | None] = [None, None]
        priors = priors or {}
        self._follow_view(view)

        def search(i, name, region):
            ranges, kind = self.finders[name]
            image = images[i]
            H, W = image.shape[:2]
            prior = priors.get(name) if kind == "sphere" else None
            cut = None if prior is None or len(prior) < 3 else (prior[0][i], prior[1], prior[2][i])
            if region is None:
                if full_hsv[i] is None:
                    full_hsv[i] = tracking.to_hsv(image, encoding)
                return candidates(kind, full_hsv[i], image, ranges, self.config, cut=cut)
            x0, y0, x1, y1 = max(region[0], 0), max(region[1], 0), min(region[2], W), min(region[3], H)
            if x1 - x0 < 1 or y1 - y0 < 1:
                return []
            crop = image[y0:y1, x0:x1]
            return candidates(kind, tracking.to_hsv(crop, encoding), crop, ranges, self.config, (x0, y0), W, cut)

        def near_prior(name, found):
            if name not in priors:
                return found
            points, radius = priors[name][:2]
            return [[c for c in cs if math.hypot(c.blob.u - p[0], c.blob.v - p[1]) <= radius]
                    for cs, p in zip(found, points)]

        jumped: list[float] = []   # [px] how far the target's candidates dropped by target_max_jump were

        def near_anchor(name, found):
            """The target's candidates within target_max_jump of its last confident position."""
            if name != "target" or self.anchor is None or not self.config.target_max_jump > 0:
                return found
            kept = []
            for cs, p in zip(found, self.anchor[0]):
                d = [math.hypot(c.blob.u - p[0], c.blob.v - p[1]) for c in cs]
                kept.append([c for c, x in zip(cs, d) if x <= self.config.target_max_jump])
                jumped.extend(x for x in d if x > self.config.target_max_jump)
            return kept

        def candidates_in(name, regions):
            return near_anchor(name, near_prior(name, [search(i, name, regions[i]) for i in range(2)]))

        out = {}
        for name in self.finders:
            windows = self.windows(name)
            result = None
            if windows is not None:
                result = self._decide(name, candidates_in(name, windows), reach.get(name), rows)
                if not result.found and not result.detail.startswith("ambiguous"):
                    result = None   # gone from its window: look where it is searched from scratch
            if result is None:
                self.full_searches += 1
                roi = self.rois.get(name)
                region = None if roi is None else (roi[0], roi[1], roi[0] + roi[2], roi[1] + roi[3])
                jumped.clear()
                found = candidates_in(name, (region, region))
                result = self._decide(name, found, reach.get(name), rows)
                if not result.found and name == "target" and not result.detail.startswith("ambiguous"):
                    result = self._hold(found, images[0].shape[1]) or result
                if not result.found and name in priors and self.config.tip_predict:
                    result = self._predicted(name, found, priors[name], images[0].shape[:2]) or result
                if not result.found and name in priors and "in view" in result.detail:
                    result = StereoFeature.lost(f"{result.detail.replace(' in view', '')} within "
                                                f"{priors[name][1]:g} px of where the joint angles put it")
                if not result.found and jumped:
                    why = (f"a {self.finders[name][1]} {min(jumped):.0f} px from the target's last position "
                           f"(target_max_jump {self.config.target_max_jump:g} px)")
                    # nothing left near it: that is the reason; else one more
                    result = StereoFeature.lost(why if result.detail.startswith("no ") else f"{result.detail}; {why}")
            if name in priors:
                self._offset_seen(name, result, priors[name][0])
            out[name] = result
        return out

    def _offset_seen(self, name: str, result: StereoFeature, points) -> None:
        """Keeps each image's offset from the prior of a feature found in both with confidence 1."""
        if result.found and min(result.confidence) >= 1.0:
            self._offsets[name] = (0, np.array([[b.u - p[0], b.v - p[1]] for b, p in zip((result.left, result.right), points)]))
        elif name in self._offsets:
            since, offsets = self._offsets[name]
            self._offsets[name] = (since + 1, offsets)

    def _predicted(self, name: str, found: list[list[Candidate]], prior, shape) -> StereoFeature | None:
        """The feature predicted in the image where it is hidden (config.tip_predict), or None:
        found in both images with confidence 1 within PREDICT_FRAMES frames, now one candidate
        in one image only, off its prior by the offset of then within PREDICT_TOLERANCE, and
        the predicted point inside the other image (shape: (height, width)): hidden there, not
        out of its view."""
        if name not in self._offsets or self._offsets[name][0] >= PREDICT_FRAMES:
            return None
        seen = [i for i in (0, 1) if found[i]]
        if len(seen) != 1 or len(found[seen[0]]) != 1:
            return None
        i, offsets = seen[0], self._offsets[name][1]
        c, points = found[i][0], prior[0]
        drift = math.hypot(c.blob.u - points[i][0] - offsets[i][0], c.blob.v - points[i][1] - offsets[i][1])
        if drift > PREDICT_TOLERANCE * shape[1] / 320.0:
            return None
        u, v = np.asarray(points[1 - i], float) + offsets[1 - i]
        if not (0.0 <= u < shape[1] and 0.0 <= v < shape[0]):
            return None
        hidden = Blob(True, float(u), float(v), c.blob.area)
        blobs = (c.blob, hidden) if i == 0 else (hidden, c.blob)
        self.last[name] = None
        return StereoFeature(blobs[0], blobs[1], (COARSE_CONFIDENCE, COARSE_CONFIDENCE),
                             f"{PREDICTED_DETAIL} {SIDES[1 - i]} image")

    def _decide(self, name: str, found: list[list[Candidate]], check=None, rows=None) -> StereoFeature:
        cfg = self.config
        kind = self.finders[name][1]
        left, right = found
        if not left and not right:
            self.last[name] = None
            return StereoFeature.lost(f"no {kind} of its colour and shape in view")
        if not left or not right:
            self.last[name] = None
            return StereoFeature.lost(f"a {kind} in the {'left' if left else 'right'} image only")
        pairs = [(a, b) for a in left for b in right if consistent(a, b, cfg, rows)]
        if not pairs:
            self.last[name] = None
            return StereoFeature.lost(f"the {kind}s of the two images disagree (rows or sizes)")
        if check is not None:
            why = [check(((a.blob.u, a.blob.v), (b.blob.u, b.blob.v))) for a, b in pairs]
            if all(why):
                self.last[name] = None
                return StereoFeature.lost(why[0])
            pairs = [p for p, w in zip(pairs, why) if not w]
        last = self.last[name]
        if len(pairs) == 1 and last is None:
            return self._take(name, pairs[0], 1.0)

        def distance(p, q):
            return max(math.hypot(p[0].blob.u - q[0].blob.u, p[0].blob.v - q[0].blob.v),
                       math.hypot(p[1].blob.u - q[1].blob.u, p[1].blob.v - q[1].blob.v))
        if last is None:
            distinct = _distinct(pairs, distance, cfg.min_separation)
            if len(distinct) == 1:
                return self._take(name, distinct[0], 1.0)
            self.last[name] = None
            count = max(len({id(p[0]) for p in distinct}), len({id(p[1]) for p in distinct}))
            return StereoFeature.lost(f"ambiguous: {count} {kind}s match in both images")
        pairs.sort(key=lambda p: distance(p, last))
        best = pairs[0]
        rivals = [p for p in pairs[1:] if distance(p, best) > cfg.min_separation]
        if rivals and distance(rivals[0], last) <= cfg.min_separation + distance(best, last):
            self.last[name] = None
            return StereoFeature.lost(f"ambiguous: {len(rivals) + 1} {kind}s near its last position")
        near = rivals and distance(rivals[0], best) < 2.0 * cfg.min_separation
        confidence = self.confidence[name] * cfg.confidence_decay if near else 1.0
        detail = "a rival nearby" if near else ""
        return self._take(name, best, confidence, detail)

    def _hold(self, found: list[list[Candidate]], width: int) -> StereoFeature | None:
        """The target held (config.target_hold) from found, its candidates near the anchor in
        each eye, or None: one eye finds it within TARGET_HOLD_RADIUS of its anchored point,
        the other nowhere near it, and the anchor was seen from the view of this frame."""
        if not self.config.target_hold or self.anchor is None or not self.anchor_seen or self._view is None:
            return None
        radius = TARGET_HOLD_RADIUS * width / 320.0
        near = [[c for c in cs if math.hypot(c.blob.u - p[0], c.blob.v - p[1]) <= radius]
                for cs, p in zip(found, self.anchor[0])]
        seen = [i for i in (0, 1) if near[i]]
        if len(seen) != 1 or found[1 - seen[0]] or len(near[seen[0]]) != 1:
            return None
        i = seen[0]
        (u, v), found_blob = self.anchor[0][1 - i], near[i][0].blob
        held = Blob(True, float(u), float(v), found_blob.area)
        blobs = (found_blob, held) if i == 0 else (held, found_blob)
        self.last["target"] = None
        return StereoFeature(blobs[0], blobs[1], (1.0, 1.0), f"{HOLD_DETAIL} in the {SIDES[1 - i]} image")

    def _take(self, name, pair, confidence, detail="") -> StereoFeature:
        if pair[0].outline > 0:
            confidence = min(confidence, OUTLINE_CONFIDENCE)
            detail = f"{OUTLINE_DETAIL}, {detail}" if detail else OUTLINE_DETAIL
        if pair[0].cut or pair[1].cut:
            detail = f"{CUT_DETAIL}, {detail}" if detail else CUT_DETAIL
        if pair[0].pieced or pair[1].pieced:
            detail = f"{PIECED_DETAIL}, {detail}" if detail else PIECED_DETAIL
        if pair[0].coarse or pair[1].coarse:
            confidence = min(confidence, COARSE_CONFIDENCE)
            why = MERGED_DETAIL if pair[0].merged or pair[1].merged else \
                RING_PART_DETAIL if self.finders[name][1] == "ring" else COARSE_DETAIL
            detail = f"{why}, {detail}" if detail else why
        blobs = (pair[0].blob, pair[1].blob)
        if name == "target" and confidence >= 1.0:
            blobs = self._averaged(blobs)
            if self.config.target_max_jump > 0:
                self.anchor = (tuple((b.u, b.v) for b in blobs), self._view)
                self.anchor_seen = True
        self.last[name] = pair
        self.confidence[name] = confidence
        return StereoFeature(blobs[0], blobs[1], (confidence, confidence), detail)

    def _averaged(self, blobs: tuple[Blob, Blob]) -> tuple[Blob, Blob]:
        """The target's confident find blobs as the mean of its last config.target_average
        ones from this view (the find itself when that is 1), restarted by a find farther than
        target_average_radius px from the mean in either eye or from another view."""
        n = self.config.target_average
        if n <= 1:
            return blobs
        points = np.array([[b.u, b.v] for b in blobs])
        recent = self._recent
        if recent is not None and (not _same_view(recent[0], self._view) or np.max(np.hypot(
                *(np.mean(recent[1], axis=0) - points).T)) > self.config.target_average_radius):
            recent = None
        if recent is None:
            recent = self._recent = (self._view, collections.deque(maxlen=n))
        recent[1].append(points)
        mean = np.mean(recent[1], axis=0)
        return tuple(Blob(True, float(u), float(v), b.area) for (u, v), b in zip(mean, blobs))

    def _follow_view(self, view) -> None:
        """The target's anchor seen from `view`: unchanged when the view is the anchor's (or
        either is not known), reprojected when it moved, forgotten when it cannot be."""
        self._view = view
        if self.anchor is None or view is None or self.anchor[1] is None or _same_view(self.anchor[1], view):
            return
        then = self.anchor[1]
        points = self.reproject(self.anchor[0], then, view) if self.reproject is not None else None
        self.anchor = None if points is None else (tuple(tuple(p) for p in points), view)
        self.anchor_seen = False


VIEW_TOLERANCE = 1e-4   # [rad] camera angles this close are one view (0.03 px at f = 300 px)
TARGET_HOLD_RADIUS = 1.0   # [px at 320 px width] target_hold: the seeing eye's find about its anchor
HOLD_DETAIL = "held: its last confident position, hidden"
PREDICT_FRAMES = 30        # tip_predict: frames since the feature was last found in both images
PREDICT_TOLERANCE = 2.0    # [px at 320 px width] tip_predict: the seen image's drift off its offset
PREDICTED_DETAIL = "coarse: predicted from the joint angles and its last offset, hidden in the"


def _same_view(a, b) -> bool:
    """Two views (track's `view`) within VIEW_TOLERANCE of each other, or both not known."""
    if a is None or b is None:
        return a is None and b is None
    return len(a) == len(b) and max((abs(x - y) for x, y in zip(a, b)), default=0.0) <= VIEW_TOLERANCE


def _distinct(pairs, distance, separation):
    """The pairs with near-duplicates (within separation of one kept) merged, first kept."""
    kept = []
    for p in pairs:
        if all(distance(p, q) > separation for q in kept):
            kept.append(p)
    return kept
