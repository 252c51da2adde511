"""Colour-blob centroids by image moments (paper section 4.1: the stereo images are binarised
by colour and the centres of gravity give the image points of the tip marker and the target).

No ROS import. Images are HxWx3 uint8; pixel coordinates u right, v down, the centre of the
top-left pixel at (0, 0) (sensor_msgs/CameraInfo convention), which is also OpenCV's moment
convention, so the centroid m10/m00, m01/m00 needs no offset.

HSV is OpenCV's 8-bit HSV: H in 0..179 (degrees / 2), S and V in 0..255. A range whose hue
bounds are reversed (h_low > h_high) wraps through 0, which red needs: it is thresholded as
the two ranges [h_low, 179] and [0, h_high].

The binary threshold picks the blob (the largest 8-connected component; min_area applies to
its pixel count). Its centroid and area are then the moments of a coverage weight: 1 inside,
the unmixed fraction of blob colour on the one-pixel border band (see coverage()). On an
anti-aliased or blurred edge this takes the centroid error from ~0.1-0.2 px (binary) to
~0.01 px; on a sharp rendering such as PyBullet's TinyRenderer it is the binary centroid.
"""
from __future__ import annotations

import dataclasses
import math
from typing import Sequence

import cv2
import numpy as np


# OpenCV's 8-bit HSV, each (lowest, highest) inclusive: h 0..179 (degrees / 2), s and v 0..255.
# The one statement of these bounds: HsvRange checks them, blob_tracker's schema declares its
# HSV parameters' element ranges from them (ros/schemas.py).
HSV_LIMITS = ((0, 179), (0, 255), (0, 255))
HSV_TEXT = "OpenCV HSV (" + ", ".join(f"{n} {lo}..{hi}" for n, (lo, hi) in zip("hsv", HSV_LIMITS)) + ")"


@dataclasses.dataclass(frozen=True)
class HsvRange:
    """An inclusive OpenCV HSV box, low = (h, s, v), high = (h, s, v); h_low > h_high wraps."""
    low: tuple[int, int, int]
    high: tuple[int, int, int]

    def __post_init__(self):
        for name in ("low", "high"):
            value = tuple(int(v) for v in getattr(self, name))
            if len(value) != 3:
                raise ValueError(f"HSV {name} must be 3 integers (h, s, v), got {value}")
            if not all(lo <= x <= hi for x, (lo, hi) in zip(value, HSV_LIMITS)):
                raise ValueError(f"HSV {name} {value} is outside {HSV_TEXT}")
            object.__setattr__(self, name, value)
        if self.low[1] > self.high[1] or self.low[2] > self.high[2]:
            raise ValueError(f"HSV range {self.low}..{self.high}: s and v need low <= high")

    @property
    def wraps(self) -> bool:
        return self.low[0] > self.high[0]

    def boxes(self) -> list[tuple[tuple[int, int, int], tuple[int, int, int]]]:
        """The one or two non-wrapping (low, high) boxes of this range."""
        if not self.wraps:
            return [(self.low, self.high)]
        (h_lowest, h_highest) = HSV_LIMITS[0]
        return [(self.low, (h_highest, self.high[1], self.high[2])),
                ((h_lowest, self.low[1], self.low[2]), self.high)]

    @classmethod
    def from_lists(cls, low: Sequence[int], high: Sequence[int]) -> "HsvRange":
        return cls(tuple(low), tuple(high))


# Default thresholds for the PyBullet scene (light from behind the camera, ambient 0.65) and
# for real, well-lit saturated markers. The URDF's yellow (1.0, 0.9, 0.0) has H = 27, the
# red target (1, 0, 0) H = 0; the robot's grey/white/dark materials have S <= 80, its blue
# (0.2, 0.3, 0.8) H = 112, the background is white (S = 0).
TIP_HSV = (HsvRange((20, 150, 100), (35, 255, 255)),)      # yellow: 40..70 deg
TARGET_HSV = (HsvRange((170, 150, 80), (10, 255, 255)),)   # red: 340..20 deg, wraps
MIN_AREA = 6.0  # [px^2]


@dataclasses.dataclass(frozen=True)
class Blob:
    """A colour blob: centroid (u, v) [px] and area [px^2]; NaN and 0 when not found."""
    found: bool
    u: float
    v: float
    area: float

    @classmethod
    def not_found(cls) -> "Blob":
        return cls(False, math.nan, math.nan, 0.0)


def to_hsv(image: np.ndarray, encoding: str = "rgb8") -> np.ndarray:
    """OpenCV 8-bit HSV of an HxWx3 uint8 image in 'rgb8' or 'bgr8'."""
    image = np.asarray(image)
    if image.dtype != np.uint8 or image.ndim != 3 or image.shape[2] != 3 or image.size == 0:
        raise ValueError(f"expected a non-empty HxWx3 uint8 image, got {image.dtype} {image.shape}")
    codes = {"rgb8": cv2.COLOR_RGB2HSV, "bgr8": cv2.COLOR_BGR2HSV}
    if encoding not in codes:
        raise ValueError(f"unsupported encoding {encoding!r} (rgb8 or bgr8)")
    return cv2.cvtColor(image, codes[encoding])


def threshold(hsv: np.ndarray, ranges: Sequence[HsvRange]) -> np.ndarray:
    """uint8 mask (255 inside) of the pixels in any of the ranges."""
    mask = None
    for r in ranges:
        for low, high in r.boxes():
            inside = cv2.inRange(hsv, np.array(low, np.uint8), np.array(high, np.uint8))
            mask = inside if mask is None else cv2.bitwise_or(mask, inside, dst=mask)
    return np.zeros(hsv.shape[:2], dtype=np.uint8) if mask is None else mask


def components(mask: np.ndarray):
    """cv2.connectedComponentsWithStats(mask, connectivity=8) of a uint8 mask: (n, labels
    (int32, the mask's shape), stats, centroids) with the same labels and, for every
    component (label >= 1), the same stats (x, y, w, h, area) and centroids (to rounding:
    OpenCV sums them over the box below); the background's row 0 is not computed (zeros).
    Two things make it cheaper: it is the block-based algorithm (CCL_BBDT) with statistics,
    which gives the default algorithm's labels without the default's costly statistics pass
    (docs/bench.md section 13); and when the mask's bounding box is small, the labelling runs
    on that box only, its corner rounded down to even coordinates so that OpenCV's 2 x 2
    block scan numbers the components in the same order as on the whole mask."""
    H, W = mask.shape[:2]
    x, y, w, h = cv2.boundingRect(mask)
    if w == 0:
        return 1, np.zeros((H, W), np.int32), np.zeros((1, 5), np.int32), np.zeros((1, 2))
    if 4 * w * h > H * W:   # a box over a quarter of the mask: copying its labels back costs more
        n, labels, stats, centroids = cv2.connectedComponentsWithStatsWithAlgorithm(mask, 8, cv2.CV_32S, cv2.CCL_BBDT)
        stats[0], centroids[0] = 0, 0.0
        return n, labels, stats, centroids
    x0, y0 = x & ~1, y & ~1
    n, sub, stats, centroids = cv2.connectedComponentsWithStatsWithAlgorithm(
        mask[y0:y + h, x0:x + w], 8, cv2.CV_32S, cv2.CCL_BBDT)
    labels = np.zeros((H, W), np.int32)
    labels[y0:y + h, x0:x + w] = sub
    stats[0] = 0
    stats[1:, 0] += x0
    stats[1:, 1] += y0
    centroids[0] = 0.0
    centroids[1:] += (x0, y0)
    return n, labels, stats, centroids


def largest_component(mask: np.ndarray):
    """(component mask, bounding box x, y, w, h) of the largest 8-connected component of a
    binary mask, or None when the mask is empty. The labels only (cv2.connectedComponents):
    OpenCV's statistics of every component cost five times the labelling; the areas are a
    bincount and the one box needed is the component's."""
    binary = mask if mask.dtype == np.uint8 else (mask > 0).astype(np.uint8)   # non-zero: inside
    n, labels = cv2.connectedComponents(binary, connectivity=8, ltype=cv2.CV_32S)
    if n <= 1:  # label 0 is the background
        return None
    # one component (a marker alone in its window: the common case) needs no counting
    best = 1 if n == 2 else int(np.argmax(np.bincount(labels[binary != 0], minlength=n)[1:])) + 1
    component = labels == best
    x, y, w, h = cv2.boundingRect(component.view(np.uint8))
    return component, (x, y, w, h)


def _moments_blob(weight: np.ndarray, origin) -> Blob:
    """Centroid m10/m00, m01/m00 and area m00 of a (weighted) mask whose top-left pixel is at
    origin (u, v)."""
    m = cv2.moments(weight.astype(np.float64), binaryImage=False)
    if m["m00"] <= 0:
        return Blob.not_found()
    return Blob(True, origin[0] + m["m10"] / m["m00"], origin[1] + m["m01"] / m["m00"], float(m["m00"]))


def coverage(image: np.ndarray, component: np.ndarray, max_residual: float = 0.25) -> np.ndarray:
    """Sub-pixel weight in [0, 1] of each pixel for the blob `component` (bool mask) of image.

    Inside the component's interior (its 3x3 erosion) 1, far outside 0. Pixels on the border
    band (3x3 dilation minus erosion) are mixed pixels of an anti-aliased or blurred edge:
    their colour P is unmixed between the local blob colour F (mean of the interior within
    5x5) and the local background B (mean of the pixels at least 2 px outside the blob within
    7x7), a = (P - B).(F - B) / |F - B|^2. A pixel too far from the segment B-F (another object,
    noise: residual above max_residual |F - B|) or without both references keeps its binary
    value. For a sharp (aliased) rendering the band pixels are pure F or B and this is the
    binary centroid again."""
    mask = component.astype(np.uint8)
    inner = cv2.erode(mask, np.ones((3, 3), np.uint8), borderType=cv2.BORDER_CONSTANT, borderValue=0)
    band = (cv2.dilate(mask, np.ones((3, 3), np.uint8)) > 0) & (inner == 0)
    far = (cv2.dilate(mask, np.ones((5, 5), np.uint8)) == 0).astype(np.float32)
    img = image.astype(np.float32)

    def local_mean(weight: np.ndarray, size: int):
        total = cv2.boxFilter(img * weight[..., None], -1, (size, size), normalize=False,
                              borderType=cv2.BORDER_CONSTANT)
        count = cv2.boxFilter(weight, -1, (size, size), normalize=False, borderType=cv2.BORDER_CONSTANT)
        return total, count

    weight = inner.astype(np.float64)
    weight[band] = component[band]
    f_sum, f_count = local_mean(inner.astype(np.float32), 5)
    b_sum, b_count = local_mean(far, 7)
    sel = band & (f_count > 0.5) & (b_count > 0.5)
    if not sel.any():
        return weight
    F = f_sum[sel] / f_count[sel][:, None]
    B = b_sum[sel] / b_count[sel][:, None]
    P = img[sel]
    d = F - B
    dd = np.einsum("ij,ij->i", d, d)
    usable = dd > 1e-6 * 255.0 ** 2
    a = np.einsum("ij,ij->i", P - B, d) / np.where(usable, dd, 1.0)
    residual = np.linalg.norm(P - B - a[:, None] * d, axis=1)
    usable &= residual <= max_residual * np.sqrt(np.where(usable, dd, 1.0))
    values = weight[sel]
    values[usable] = np.clip(a[usable], 0.0, 1.0)
    weight[sel] = values
    return weight


def find_blob_hsv(hsv: np.ndarray, ranges: Sequence[HsvRange], min_area: float = MIN_AREA,
                  image: np.ndarray | None = None) -> Blob:
    """The largest blob of the HSV image in the ranges; with `image` (the colour image the HSV
    came from) its centroid and area are refined to sub-pixel by the border coverage."""
    found = largest_component(threshold(hsv, ranges))
    if found is None:
        return Blob.not_found()
    return _component_blob(found, min_area, image)


def _component_blob(found, min_area: float, image: np.ndarray | None) -> Blob:
    """find_blob_hsv's Blob of a largest_component result."""
    component, (x, y, w, h) = found
    if component[y:y + h, x:x + w].sum() < min_area:
        return Blob.not_found()
    if image is None:
        return _moments_blob(component[y:y + h, x:x + w], (x, y))
    # The region of interest: the blob's box and a margin for the band and the references.
    x0, y0 = max(x - 5, 0), max(y - 5, 0)
    x1, y1 = min(x + w + 5, component.shape[1]), min(y + h + 5, component.shape[0])
    weight = coverage(image[y0:y1, x0:x1], component[y0:y1, x0:x1])
    return _moments_blob(weight, (x0, y0))


def boundary_points(component: np.ndarray) -> np.ndarray:
    """The binary boundary of a bool mask as its cracks: the midpoints (N x 2, u, v [px], mask
    coordinates) of the pixel edges between a pixel inside and a 4-neighbour outside (the
    mask's border counts as outside). On a digitised disc these lie on the true circle to
    +-0.5 px without the inward bias of the boundary pixels' centres."""
    c = np.asarray(component)
    m = np.zeros((c.shape[0] + 2, c.shape[1] + 2), dtype=np.int8)
    m[1:-1, 1:-1] = c
    v, u = np.nonzero(m[:, 1:] != m[:, :-1])   # between padded columns u and u + 1
    v2, u2 = np.nonzero(m[1:, :] != m[:-1, :])   # between padded rows v and v + 1
    points = np.empty((len(u) + len(u2), 2))
    points[:len(u), 0], points[:len(u), 1] = u - 0.5, v - 1.0
    points[len(u):, 0], points[len(u):, 1] = u2 - 1.0, v2 - 0.5
    return points


def fit_circle(points: np.ndarray) -> tuple[float, float, float]:
    """Least-squares circle (u, v, radius) [px] through points (N x 2, N >= 3), the algebraic
    (Kasa) fit: minimises sum (|p - c|^2 - R^2)^2, linear in (c, R^2 - |c|^2)."""
    p = np.asarray(points, dtype=np.float64)
    mean = p.sum(axis=0) / len(p)   # np.mean's sum and division, without its overhead
    q = p - mean   # centred for conditioning: the normal equations' (u, v) block decouples
    x, y = q[:, 0], q[:, 1]
    r = x * x + y * y
    suu, svv, suv = x @ x, y @ y, x @ y
    det = suu * svv - suv * suv
    if not det > 0:
        return math.nan, math.nan, math.nan
    bu, bv = 0.5 * (x @ r), 0.5 * (y @ r)
    cu, cv = (svv * bu - suv * bv) / det, (suu * bv - suv * bu) / det
    r2 = cu * cu + cv * cv + r.sum() / len(r)
    return float(mean[0] + cu), float(mean[1] + cv), float(math.sqrt(max(r2, 0.0)))


# A sphere's boundary hidden by something in front of it lies inside the sphere's image disc:
# crack points more than SPHERE_INNER_TOL [px] inside the fitted circle are taken as occluded.
SPHERE_INNER_TOL = 1.0
SPHERE_MIN_FREE_ARC = math.radians(150.0)   # free contour needed to fit the circle
SPHERE_MIN_OCCLUDED = 3                      # occluded crack points before the fit is used


@dataclasses.dataclass(frozen=True)
class CircleFit:
    """The circle of a partly hidden disc: centre (u, v) and radius [px], the boundary points'
    count, how many of them are free (on the circle) and the angle [rad] the free ones span."""
    u: float
    v: float
    radius: float
    points: int
    free: int
    free_arc: float


def _circular_gaps(angles: np.ndarray) -> np.ndarray:
    """The steps between sorted angles [rad] round the circle, the last one back to the
    first: np.diff(angles, append=angles[0] + 2 pi), the same floats, without its overhead."""
    gaps = np.empty_like(angles)
    np.subtract(angles[1:], angles[:-1], out=gaps[:-1])
    gaps[-1] = angles[0] + 2.0 * math.pi - angles[-1]
    return gaps


def free_circle(points: np.ndarray, inner_tol: float = SPHERE_INNER_TOL,
                iterations: int = 8) -> CircleFit | None:
    """The circle of a disc from its boundary points when an occluder in front of it has cut
    a part away: the occluded boundary lies inside the disc, the free one on its circle. Fit
    (fit_circle) to all points, drop those more than inner_tol inside, refit to the rest, until
    the kept set stops changing. None with fewer than 5 points or no circle."""
    if len(points) < 5:
        return None
    keep = np.ones(len(points), dtype=bool)
    u, v, R = fit_circle(points)
    for _ in range(iterations):
        if not math.isfinite(R):
            return None
        new = np.hypot(points[:, 0] - u, points[:, 1] - v) - R >= -inner_tol
        if new.sum() < 5 or np.array_equal(new, keep):
            break
        keep = new
        u, v, R = fit_circle(points[keep])
    gaps = _circular_gaps(np.sort(np.arctan2(points[keep, 1] - v, points[keep, 0] - u)))
    return CircleFit(u, v, R, len(points), int(keep.sum()), float(2.0 * math.pi - gaps.max()))


def find_sphere_hsv(hsv: np.ndarray, ranges: Sequence[HsvRange], min_area: float = MIN_AREA,
                    image: np.ndarray | None = None, inner_tol: float = SPHERE_INNER_TOL,
                    min_free_arc: float = SPHERE_MIN_FREE_ARC) -> Blob:
    """The image centre of a spherical marker that something in front of it may partly hide
    (the leg's shank hides the tip marker): the circle through the free part of the blob's
    contour (free_circle), not the centroid of the visible pixels, which moves away from the
    hidden part.

    The blob is find_blob_hsv's. When fewer than SPHERE_MIN_OCCLUDED boundary points lie more
    than inner_tol [px] inside the circle the marker is taken as whole and the (sub-pixel)
    centroid of find_blob_hsv is returned unchanged; so it is when the circle does not hold the
    visible blob, and when the free contour spans less than min_free_arc [rad] (too little of
    the circle left to fit). area is the visible blob's: find_blob_hsv's, or its pixel count when the
    circle is used."""
    return _sphere_blob(largest_component(threshold(hsv, ranges)), min_area, image, inner_tol, min_free_arc)


def _sphere_blob(found, min_area: float, image: np.ndarray | None, inner_tol: float = SPHERE_INNER_TOL,
                 min_free_arc: float = SPHERE_MIN_FREE_ARC) -> Blob:
    """find_sphere_hsv's Blob of a largest_component result (None: no blob)."""
    if found is None:
        return Blob.not_found()
    component, (x, y, w, h) = found
    area = float(np.count_nonzero(component[y:y + h, x:x + w]))
    if area < min_area:
        return Blob.not_found()
    fit = _component_circle(found, inner_tol)
    # A marker too hidden for the circle falls back to the centroid, which stays biased
    # (docs/tracking.md: a graph sweep at j3 = 0 converged 53 mm off on such a sliver).
    if occluded_circle(fit, area, inner_tol, min_free_arc):
        return Blob(True, fit.u, fit.v, area)
    return _component_blob(found, min_area, image)


def occluded_circle(fit: CircleFit | None, area: float, inner_tol: float = SPHERE_INNER_TOL,
                    min_free_arc: float = SPHERE_MIN_FREE_ARC) -> bool:
    """_sphere_blob takes a blob's free contour circle (fit) as its centre: enough boundary
    inside the circle (occluded), enough of the circle free, and the visible part (area
    [px]) within the circle (an occluder only takes pixels away)."""
    return fit is not None and fit.points - fit.free >= SPHERE_MIN_OCCLUDED \
        and fit.free_arc >= min_free_arc and math.pi * (fit.radius + inner_tol) ** 2 >= area


def sphere_fit(hsv: np.ndarray, ranges: Sequence[HsvRange],
               inner_tol: float = SPHERE_INNER_TOL) -> CircleFit | None:
    """free_circle of the largest blob's boundary in image coordinates, None without a blob."""
    found = largest_component(threshold(hsv, ranges))
    return None if found is None else _component_circle(found, inner_tol)


def _component_circle(found, inner_tol: float) -> CircleFit | None:
    component, (x, y, w, h) = found
    points = boundary_points(component[y:y + h, x:x + w])
    fit = free_circle(points, inner_tol)
    if fit is None:
        return None
    return dataclasses.replace(fit, u=fit.u + x, v=fit.v + y)


RING_MIN_BEADS = 6        # bead centres needed for the bead fit of find_ring_hsv
RING_BEAD_CORE = 0.6      # a bead's core: the pixels at least this fraction of the deepest
RING_BEAD_MIN_DEPTH = 0.8  # a core whose depth (a bead's inscribed radius) is below this
                           # fraction of the median is a bead cut by something in front of it
RING_BEAD_MAX_ELONGATION = 1.6  # a core longer than this times its width holds beads that
                                # did not split


def _median(values: np.ndarray) -> float:
    """np.median of a small 1-D array without NaN, the same float (the mean of the middle two
    for an even count), at a twentieth of its cost on the ~16 values a ring gives."""
    s = np.sort(values)
    h = len(s) // 2
    return float(s[h]) if len(s) % 2 else float((s[h - 1] + s[h]) / 2.0)


def bead_centres(mask: np.ndarray) -> np.ndarray:
    """Centres (N x 2, u, v [px]) of the whole beads of a ring of touching beads: the mask's
    cores (distance to the background at least RING_BEAD_CORE of its maximum) split the beads
    at their narrow joints. A core is dropped when its depth (the largest distance to the
    background in it: the bead's radius in the image) is under RING_BEAD_MIN_DEPTH of the
    median (a bead that something in front of it cuts), or when it is elongated (the ratio of
    its principal spreads over RING_BEAD_MAX_ELONGATION: beads that did not split). Depth and
    shape, not area: beads nearer the camera are larger, and a core's area grows with the
    square of the difference between its depth and the threshold. Empty when there are no
    cores."""
    binary = mask if mask.dtype == np.uint8 else (mask > 0).astype(np.uint8)   # non-zero: inside
    dist = cv2.distanceTransform(binary, cv2.DIST_L2, 5)
    top = float(dist.max())
    if top <= 0:
        return np.zeros((0, 2))
    cores = (dist >= RING_BEAD_CORE * top).astype(np.uint8)
    # the labels only: OpenCV's statistics cost five times the labelling, and the centroids
    # (the pixels' mean, exact integer sums over the count, as OpenCV's) are computed below
    n, labels = cv2.connectedComponents(cores, connectivity=8)
    if n <= 1:
        return np.zeros((0, 2))
    # per core, at once: its centroid, its depth (largest distance) and its pixels'
    # covariance (np.cov's, with N - 1) plus the pixel size 1/12, whose principal spreads
    # give the elongation
    us, vs = cv2.findNonZero(cores).reshape(-1, 2).T    # far cheaper than np.nonzero
    lab = labels[vs, us]
    d = dist[vs, us]
    depth = np.zeros(n, dtype=d.dtype)      # d's own dtype: np.maximum.at is 20x slower on a cast
    np.maximum.at(depth, lab, d)            # each core's largest distance
    depth = depth.astype(float)
    count = np.bincount(lab, minlength=n)[1:].astype(float)
    def total(x):
        return np.bincount(lab, weights=x, minlength=n)[1:]
    mu, mv = total(us) / count, total(vs) / count
    ddof = np.maximum(count - 1.0, 1.0)
    cuu = (total(us * us.astype(float)) - count * mu * mu) / ddof + 1.0 / 12.0
    cvv = (total(vs * vs.astype(float)) - count * mv * mv) / ddof + 1.0 / 12.0
    cuv = (total(us * vs.astype(float)) - count * mu * mv) / ddof
    half, root = 0.5 * (cuu + cvv), np.sqrt((0.5 * (cuu - cvv)) ** 2 + cuv ** 2)
    with np.errstate(divide="ignore", invalid="ignore"):
        elongation = np.sqrt((half + root) / (half - root))
    round_ = (count < 3) | (elongation <= RING_BEAD_MAX_ELONGATION)
    depth = depth[1:]
    whole = (depth >= RING_BEAD_MIN_DEPTH * _median(depth)) & round_
    return np.column_stack([mu, mv])[whole]


def _homography(src: np.ndarray, dst: np.ndarray) -> np.ndarray:
    """3x3 H (DLT, least squares) with dst ~ H src for N >= 4 point pairs (N x 2 each).
    Not cv2.findHomography: the bead-influence test refits from these same rows, N at once."""
    A = dlt_rows(src, dst)
    # the right singular vector of the smallest singular value: eigenvector of A^T A
    return np.linalg.eigh(A.T @ A)[1][:, 0].reshape(3, 3)


def dlt_rows(src: np.ndarray, dst: np.ndarray) -> np.ndarray:
    """The (2N x 9) DLT system A h = 0 of _homography: row i is pair i's u, row N + i its v."""
    n = len(src)
    A = np.zeros((2 * n, 9))
    A[:n, 0:2] = -src
    A[:n, 2] = -1.0
    A[n:, 3:5] = -src
    A[n:, 5] = -1.0
    A[:n, 6:8] = dst[:, :1] * src
    A[:n, 8] = dst[:, 0]
    A[n:, 6:8] = dst[:, 1:] * src
    A[n:, 8] = dst[:, 1]
    return A


def _affine(src: np.ndarray, dst: np.ndarray) -> np.ndarray:
    """3x3 affine H (least squares) with dst = H src for N >= 3 point pairs (N x 2 each).
    Not cv2.estimateAffine2D: that one samples (RANSAC); outliers are the caller's residual loop."""
    A = np.column_stack([src, np.ones(len(src))])
    M = np.linalg.lstsq(A, dst, rcond=None)[0]   # 3 x 2
    return np.vstack([M.T, [0.0, 0.0, 1.0]])


def _apply(H: np.ndarray, p: np.ndarray) -> np.ndarray:
    q = p @ H[:2, :2].T + H[:2, 2]
    return q / (p @ H[2, :2] + H[2, 2])[:, None]


def bead_ring_centre(centres: np.ndarray, ellipse, max_rms: float = 0.5, max_outliers: int = 3,
                     labels: bool = False, beads: int = 0):
    """The image of a bead ring's centre, from the centres of the beads seen.

    Under perspective the centre of the ellipse the ring projects to is not the image of the
    ring's centre (off by ~f (R/d)^2 tan(tilt): up to ~0.8 px for the simulation's ring at
    0.3 m), and an ellipse fitted to part of the ring is poorly determined. The beads are N
    equally spaced points of a circle: taken in their order round the ellipse (ellipse:
    cv2.fitEllipse's ((u, v), axes, angle [deg]) of them), each bead's index follows from the
    angle to the one before (a hidden bead leaves a double step), the points cos, sin
    (2 pi k / N) of the unit circle map to them by a homography H, and the image of the centre
    is H (0, 0). The labels' start and direction do not matter (a rotation or reflection about
    the centre keeps it). N is the value near 2 pi / (median step) whose homography fits best.
    While the rms residual is above max_rms [px] the bead farthest from its fit is dropped (a
    cut bead that passed bead_centres' test), at most max_outliers times. beads > 0: the
    ring's known bead count, N itself (a bead that clutter pulls can make a wrong N fit best);
    a centre that does not fit the steps of N (clutter between two beads) is then labelled by
    its angle and left to the residual loop.

    Returns ((u, v), rms [px], beads used) or None when fewer than 6 beads, no consistent
    labels, or the rms stays above max_rms; with labels, also the fit's beads: their indices
    into centres, their points on the unit circle and whether the map is affine (partial)."""
    c = np.asarray(centres, dtype=np.float64)
    (eu, ev), (da, db), angle = ellipse
    if len(c) < 6 or not (da > 0 and db > 0):
        return None
    t = math.radians(angle)
    rot = np.array([[math.cos(t), math.sin(t)], [-math.sin(t), math.cos(t)]])
    local = (c - (eu, ev)) @ rot.T / (0.5 * np.array([da, db]))
    theta = np.sort(np.arctan2(local[:, 1], local[:, 0]))
    if _circular_gaps(theta).max() > math.pi / 2.0:
        # An ellipse fitted to less than 3/4 of the ring is poorly determined and so are the
        # angles round it; a ring that faces the cameras, as the simulation's, is near a circle.
        cu, cv, _ = fit_circle(c)
        if not (math.isfinite(cu) and math.isfinite(cv)):
            return None     # the centres on a line: no circle through them, no ring
        local = c - (cu, cv)
    order = np.argsort(np.arctan2(local[:, 1], local[:, 0]))
    theta = np.arctan2(local[order, 1], local[order, 0])
    scale = 0.25 * (da + db)
    dst = (c[order] - (eu, ev)) / scale   # conditioned image points
    for _ in range(max_outliers + 1):
        if len(dst) < 6:
            return None
        gaps = _circular_gaps(theta)
        n0 = int(round(2.0 * math.pi / _median(gaps)))
        best = None
        # Beads over less than 5/8 of the ring (a gap over 135 deg) leave the homography's
        # perspective terms free to trade against its centre: an affine map (no perspective
        # term) instead. With the ring all round, the homography's fit tells N; over a part
        # of it an affine map fits a wrong N almost as well, so N is then the median step's.
        partial = gaps.max() > 0.75 * math.pi
        for n in ([beads] if beads > 0 else [n0] if partial else range(max(len(dst), n0 - 2), n0 + 3)):
            steps = np.maximum(1, np.rint(gaps * n / (2.0 * math.pi))).astype(int)
            if steps.sum() == n:
                k = np.concatenate([[0], np.cumsum(steps[:-1])])
            elif beads > 0:
                # a spurious centre between two beads: each label from its angle to the first
                # (two may share one; the residual loop below drops the worse)
                k = np.rint(((theta - theta[0]) % (2.0 * math.pi)) * n / (2.0 * math.pi)).astype(int) % n
            else:
                continue
            src = np.column_stack([np.cos(2.0 * math.pi * k / n), np.sin(2.0 * math.pi * k / n)])
            H = _affine(src, dst) if partial else _homography(src, dst)
            residual = np.linalg.norm(_apply(H, src) - dst, axis=1) * scale
            rms = math.sqrt(float((residual ** 2).sum()) / len(residual))
            if best is None or rms < best[1]:
                best = (H, rms, residual, src)
        if best is None:
            return None
        if best[1] <= max_rms:
            centre = _apply(best[0], np.zeros((1, 2)))[0] * scale + (eu, ev)
            out = (float(centre[0]), float(centre[1])), best[1], len(dst)
            return out + (order, best[3], partial) if labels else out
        worst = int(np.argmax(best[2]))
        dst, theta, order = np.delete(dst, worst, axis=0), np.delete(theta, worst), np.delete(order, worst)
    return None


def ellipse_conic(ellipse) -> np.ndarray:
    """The 3x3 symmetric conic C (x^T C x = 0 for x = (u, v, 1) on it) of cv2.fitEllipse's
    ((u, v), (width, height), angle [deg]), scaled so that C[2, 2] - c^T Q c = -1 (inside < 0)."""
    (cu, cv), (w, h), angle = ellipse
    t = math.radians(angle)
    R = np.array([[math.cos(t), -math.sin(t)], [math.sin(t), math.cos(t)]])
    Q = R @ np.diag([4.0 / (w * w), 4.0 / (h * h)]) @ R.T
    c = np.array([cu, cv], dtype=np.float64)
    C = np.empty((3, 3))
    C[:2, :2] = Q
    C[:2, 2] = C[2, :2] = -Q @ c
    C[2, 2] = c @ Q @ c - 1.0
    return C


def conic_distance(C: np.ndarray, points: np.ndarray) -> np.ndarray:
    """The Sampson distance [px] of each point (N x 2) from conic C: x^T C x over the length
    of its gradient, the geometric distance to first order (signed: negative inside)."""
    x = np.column_stack([points, np.ones(len(points))])
    Cx = x @ C
    return np.einsum("ij,ij->i", Cx, x) / np.maximum(2.0 * np.hypot(Cx[:, 0], Cx[:, 1]), 1e-12)


@dataclasses.dataclass(frozen=True)
class ConicFit:
    """An ellipse fitted to edge points: its conic C, the rms Sampson distance [px] of the
    points kept, how many of them were kept of how many, and the largest angle [rad] about its
    centre without a kept point."""
    conic: np.ndarray
    rms: float
    kept: int
    points: int
    gap: float


def fit_conic(points: np.ndarray, max_distance: float = 1.5, iterations: int = 3) -> ConicFit | None:
    """The ellipse (cv2.fitEllipseDirect, Fitzgibbon's least squares) through edge points
    (N x 2 [px]) with the points farther than max_distance [px] from it (an occluder's edge,
    clutter) dropped and the fit redone, at most `iterations` times. None with fewer than 8
    points (kept) or no ellipse."""
    p = np.asarray(points, dtype=np.float64)
    keep = np.ones(len(p), bool)
    for it in range(iterations + 1):
        if keep.sum() < 8:
            return None
        ellipse = cv2.fitEllipseDirect(p[keep].astype(np.float32))
        (cu, cv), (w, h), _ = ellipse
        if not (math.isfinite(cu + cv + w + h) and w > 0 and h > 0):
            return None
        C = ellipse_conic(ellipse)
        d = conic_distance(C, p)
        new = np.abs(d) <= max_distance * (2.0 if it == 0 else 1.0)
        if np.array_equal(new, keep):
            break
        keep = new
    if keep.sum() < 8:
        return None
    kept = p[keep]
    gaps = _circular_gaps(np.sort(np.arctan2(kept[:, 1] - ellipse[0][1], kept[:, 0] - ellipse[0][0])))
    rms = math.sqrt(float(np.mean(d[keep] ** 2)))
    return ConicFit(C, rms, int(keep.sum()), len(p), float(gaps.max()))


def concentric_centre(outer: np.ndarray, inner: np.ndarray):
    """((u, v), radius ratio, eigen-gap) of the image of the common centre of two concentric
    circles from their images, the conics outer and inner (3x3).

    For circles of radii r1, r2 about one point of a plane, in coordinates on it with that
    point at the origin, C1 = diag(1, 1, -r1^2) and C2 = diag(1, 1, -r2^2): inv(C1) C2 =
    diag(1, 1, (r2 / r1)^2), whose distinct eigenvalue's eigenvector (0, 0, 1) is the centre.
    An image is x = H X for a homography H, and its conics are H^-T C H^-1: inv(C1') C2' =
    H inv(C1) C2 H^-1, the same eigenvalues and the eigenvectors H e. So the eigenvector of
    the distinct eigenvalue is the image of the centre under any perspective, whatever the
    radii; the ratio of the distinct eigenvalue to the double one is (r2 / r1)^2 (its root is
    returned), and the eigen-gap, |difference of the two closest eigenvalues| over the
    distance of the third from their mean, is 0 for images of concentric circles (the
    quality test: two unrelated ellipses have no double eigenvalue). None when the
    eigenvalues are not real and positive-ratioed or the centre is at infinity."""
    M = np.linalg.solve(outer, inner)
    w, V = np.linalg.eig(M)
    if np.abs(w.imag).max() > 1e-9 * np.abs(w).max():
        return None   # complex: the conics of concentric circles have three real eigenvalues
    w, V = w.real, V.real
    pairs = [(abs(w[i] - w[j]), i, j) for i, j in ((0, 1), (0, 2), (1, 2))]
    diff, i, j = min(pairs)
    k = 3 - i - j
    double = 0.5 * (w[i] + w[j])
    spread = abs(w[k] - double)
    if spread == 0.0 or double == 0.0 or w[k] / double <= 0.0:
        return None
    e = V[:, k]
    if abs(e[2]) < 1e-12 * np.abs(e).max():
        return None
    return (float(e[0] / e[2]), float(e[1] / e[2])), math.sqrt(w[k] / double), diff / spread


def find_ring_hsv(hsv: np.ndarray, ranges: Sequence[HsvRange], min_area: float = MIN_AREA,
                  beads: bool = True) -> Blob:
    """The centre of a ring-shaped target, the centre of a least-squares ellipse
    (cv2.fitEllipse). A ring seen from any side projects to an ellipse.

    A ring of beads (the simulation's target): the ellipse through the centres of the beads
    that are whole (bead_centres, at least RING_MIN_BEADS): a bead hidden by the leg passing
    in front drops out and the others still lie on the ellipse. Otherwise (a continuous ring,
    or too few beads, or beads False) the ellipse fitted to every pixel in the ranges. area is
    the pixel count."""
    mask = threshold(hsv, ranges)
    return _ring_blob(mask, cv2.findNonZero(mask), min_area, beads)


def _ring_blob(mask: np.ndarray, points, min_area: float = MIN_AREA, beads: bool = True) -> Blob:
    """find_ring_hsv's Blob of a threshold mask and its cv2.findNonZero points (None: empty)."""
    if points is None or len(points) < max(min_area, 5):
        return Blob.not_found()
    centres = np.zeros((0, 2))
    if beads:
        x, y, w, h = cv2.boundingRect(points)
        centres = bead_centres(mask[y:y + h, x:x + w])
    if len(centres) >= RING_MIN_BEADS and len(centres) * 4 < len(points):
        centres = centres + (x, y)
        ellipse = cv2.fitEllipse(centres.astype(np.float32))
        (u, v), (a, b), _ = ellipse
        found = bead_ring_centre(centres, ellipse) if math.isfinite(u + v + a + b) else None
        if found is not None:
            u, v = found[0]
    else:
        (u, v), (a, b), _ = cv2.fitEllipse(points)
    if not (math.isfinite(u) and math.isfinite(v) and a > 0 and b > 0):
        return Blob.not_found()
    return Blob(True, float(u), float(v), float(len(points)))


def ring_bead_blob(mask: np.ndarray, min_area: float = MIN_AREA) -> Blob | None:
    """find_ring_hsv's bead-ring centre of a threshold mask holding one ring's pixels, or None
    when they are no ring of beads (fewer than RING_MIN_BEADS whole beads, or no bead
    homography within its rms): the shape test of a ring target among other red things."""
    found = ring_bead_fit(mask, min_area)
    return None if found is None else found[0]


def mask_bead_centres(mask: np.ndarray) -> np.ndarray:
    """bead_centres of a mask's pixels, cut to their box, in mask coordinates (N x 2)."""
    points = cv2.findNonZero(mask)
    if points is None:
        return np.zeros((0, 2))
    x, y, w, h = cv2.boundingRect(points)
    return bead_centres(mask[y:y + h, x:x + w]) + (x, y)


def ring_bead_fit(mask: np.ndarray, min_area: float = MIN_AREA, beads: int = 0, centres: np.ndarray | None = None):
    """ring_bead_blob's Blob and the bead centres (N x 2, mask coordinates) it was fitted
    to, or None; beads: the ring's known bead count (0: any, bead_ring_centre); centres: the
    mask's mask_bead_centres when the caller has them."""
    points = cv2.findNonZero(mask)
    if points is None or len(points) < max(min_area, 5):
        return None
    if centres is None:
        centres = mask_bead_centres(mask)
    if len(centres) < RING_MIN_BEADS or len(centres) * 4 >= len(points):
        return None
    ellipse = cv2.fitEllipse(centres.astype(np.float32))
    if not math.isfinite(sum(ellipse[0]) + sum(ellipse[1])):
        return None
    found = bead_ring_centre(centres, ellipse, beads=beads)
    if found is None:
        return None
    return Blob(True, float(found[0][0]), float(found[0][1]), float(len(points))), centres


def find_ring(image_rgb: np.ndarray, ranges: Sequence[HsvRange], min_area: float = MIN_AREA,
              encoding: str = "rgb8") -> Blob:
    """find_ring_hsv on an rgb8 or bgr8 image."""
    return find_ring_hsv(to_hsv(image_rgb, encoding), ranges, min_area)


def find_blob(image_rgb: np.ndarray, ranges: Sequence[HsvRange], min_area: float = MIN_AREA,
              encoding: str = "rgb8", subpixel: bool = True) -> Blob:
    """The largest blob of an image whose pixels are in the HSV ranges (see the module doc):
    the binary threshold picks the blob and min_area applies to its pixel count; with subpixel
    its border pixels are weighted by their coverage (see coverage())."""
    return find_blob_hsv(to_hsv(image_rgb, encoding), ranges, min_area,
                         image_rgb if subpixel else None)


def find_blobs(image: np.ndarray, ranges: dict[str, Sequence[HsvRange]],
               min_area: float = MIN_AREA, encoding: str = "rgb8",
               subpixel: bool = True) -> dict[str, Blob]:
    """Several colours in one image with one HSV conversion: name -> Blob."""
    hsv = to_hsv(image, encoding)
    return {name: find_blob_hsv(hsv, r, min_area, image if subpixel else None)
            for name, r in ranges.items()}


def feature_finders(param) -> dict:
    """WindowTracker's finders for the tip marker and the target from blob_tracker's
    parameters: param(name) gives the parameter `name` (tip_hsv_low, tip_hsv_high, tip_model,
    and the same for target). name -> ((HsvRange,), kind)."""
    def ranges(feature):
        return (HsvRange.from_lists(param(f"{feature}_hsv_low"), param(f"{feature}_hsv_high")),)
    return {feature: (ranges(feature), param(f"{feature}_model")) for feature in ("tip", "target")}


class WindowTracker:
    """Tracking in a window, as ViSP's dot trackers follow a blob: each named
    feature is searched in a region of interest about its last box (its pixels' bounding box
    grown by `margin` x its size plus `pad` px on every side); only that window is converted
    to HSV. The full image is searched when the feature was lost (or never found), or when
    the window test fails: the blob found touches the window's edge (it may extend past it,
    or a larger blob may lie outside), or its area changed by more than `max_area_change`
    (x or /). A window result equals the full image's whenever the feature's pixels and the
    5 px the sub-pixel refinement reads about them lie inside the window and no larger blob
    of that colour lies outside it.

    finders: name -> (ranges, kind) with kind 'sphere', 'blob' or 'ring' (find_sphere_hsv,
    find_blob_hsv with the image, find_ring_hsv). State is the last box per name; one
    WindowTracker per camera."""

    def __init__(self, finders: dict, min_area: float = MIN_AREA, margin: float = 0.25,
                 pad: int = 12, max_area_change: float = 2.0):
        for name, (_, kind) in finders.items():
            if kind not in ("sphere", "blob", "ring"):
                raise ValueError(f"{name}: kind must be 'sphere', 'blob' or 'ring', got {kind!r}")
        self.finders = dict(finders)
        self.min_area = float(min_area)
        self.margin, self.pad = float(margin), int(pad)
        self.max_area_change = float(max_area_change)
        self.boxes: dict[str, tuple[int, int, int, int] | None] = {n: None for n in finders}
        self.areas: dict[str, float] = {n: 0.0 for n in finders}
        self.full_searches = 0   # how often the full image was searched (lost or window test)

    def reset(self) -> None:
        for name in self.boxes:
            self.boxes[name] = None

    def _find(self, kind, hsv, ranges, image):
        """The finder of `kind` (find_sphere_hsv, find_blob_hsv with the image, find_ring_hsv)
        and the bounding box (x, y, w, h) of what it used, from one threshold: every pixel in
        the ranges for a ring, the largest component otherwise; None when there is none."""
        mask = threshold(hsv, ranges)
        if kind == "ring":
            points = cv2.findNonZero(mask)
            return _ring_blob(mask, points, self.min_area), \
                (None if points is None else cv2.boundingRect(points))
        found = largest_component(mask)
        box = None if found is None else found[1]
        if kind == "sphere":
            return _sphere_blob(found, self.min_area, image), box
        return (Blob.not_found() if found is None else _component_blob(found, self.min_area, image)), box

    def track(self, image: np.ndarray, encoding: str = "rgb8") -> dict[str, Blob]:
        """name -> Blob in full-image pixel coordinates."""
        image = np.asarray(image)
        H, W = image.shape[:2]
        full_hsv = None
        out = {}
        for name, (ranges, kind) in self.finders.items():
            blob = None
            box = self.boxes[name]
            if box is not None:
                x, y, w, h = box
                mx, my = int(self.margin * w) + self.pad, int(self.margin * h) + self.pad
                x0, y0 = max(x - mx, 0), max(y - my, 0)
                x1, y1 = min(x + w + mx, W), min(y + h + my, H)
                window = image[y0:y1, x0:x1]
                hsv = to_hsv(window, encoding)
                found, inner = self._find(kind, hsv, ranges, window)
                if found.found and inner is not None:
                    bx, by, bw, bh = inner
                    # the window test: the colour's pixels clear of the window's edges (by
                    # the 5 px the refinement reads) where the window is not the image's edge
                    clear = (bx >= 6 or x0 == 0) and (by >= 6 or y0 == 0) and \
                        (bx + bw <= x1 - x0 - 6 or x1 == W) and (by + bh <= y1 - y0 - 6 or y1 == H)
                    ratio = found.area / self.areas[name] if self.areas[name] > 0 else 1.0
                    if clear and 1.0 / self.max_area_change <= ratio <= self.max_area_change:
                        blob = Blob(True, found.u + x0, found.v + y0, found.area)
                        self.boxes[name] = (bx + x0, by + y0, bw, bh)
            if blob is None:
                self.full_searches += 1
                if full_hsv is None:
                    full_hsv = to_hsv(image, encoding)
                blob, box = self._find(kind, full_hsv, ranges, image)
                self.boxes[name] = box if blob.found else None
            self.areas[name] = blob.area
            out[name] = blob
        return out
