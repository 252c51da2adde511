"""The offline-fitted table R(j3), C(j3) in YAML: write, validate, interpolate (eq. 7-9)."""
from __future__ import annotations

import dataclasses
import math
import pathlib
import re

import numpy as np
import yaml

FORMAT_VERSION = 1
UNITS = {"angles": "rad", "lengths": "m", "R": "rad/rad", "C": "rad"}
V_ORDER = ["gamma", "theta", "delta"]
# Where a table's R, C come from: "urdf" (`lvs fit`, the offline fit over the URDF's kinematics;
# field urdf_sha256) or "bag" (`lvs fit --from-bag`, the robot's own recorded (V, j) pairs;
# field bag_sha256, the sha256 of the bag's .mcap files). A table without the field is "urdf".
PROVENANCES = ("urdf", "bag")
SHA256_HEX = re.compile(r"^[0-9a-f]{64}$")


class TableError(ValueError):
    """A malformed or mismatched table; the message names the file and the field."""


@dataclasses.dataclass
class LvsTable:
    j3: np.ndarray              # (k,) strictly increasing [rad]
    R: np.ndarray               # (k, 3, 3) [rad/rad]
    C: np.ndarray               # (k, 3) [rad]
    joints: list[str]           # names of j0, j1, j2 in the order of the rows of R
    urdf_sha256: str = ""
    robot: str = ""
    meta: dict = dataclasses.field(default_factory=dict)
    bag_sha256: str = ""        # set: a table fitted from a recorded bag (provenance "bag")

    @property
    def provenance(self) -> str:
        return "bag" if self.bag_sha256 else "urdf"

    @property
    def j3_range(self) -> tuple[float, float]:
        return float(self.j3[0]), float(self.j3[-1])

    def interpolate(self, j3: float, margin: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """R(j3), C(j3) by linear interpolation between grid points. Within `margin` [rad]
        outside the grid the end values are used (a reading of -0.1 deg at j3 = 0 is noise, not
        a reason to stop); further out raises: the table says nothing there."""
        lo, hi = self.j3_range
        if not (math.isfinite(j3) and lo - margin - 1e-9 <= j3 <= hi + margin + 1e-9):
            raise TableError(f"j3 = {j3!r} rad is outside the table's range [{lo}, {hi}]"
                             + (f" by more than {margin} rad" if margin else ""))
        j3 = min(max(j3, lo), hi)
        if len(self.j3) == 1:
            return self.R[0].copy(), self.C[0].copy()
        i = int(np.clip(np.searchsorted(self.j3, j3) - 1, 0, len(self.j3) - 2))
        t = (j3 - self.j3[i]) / (self.j3[i + 1] - self.j3[i])
        t = min(max(t, 0.0), 1.0)
        return ((1 - t) * self.R[i] + t * self.R[i + 1], (1 - t) * self.C[i] + t * self.C[i + 1])


    def derivative(self, j3: float, margin: float = 0.0, direction: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """R'(j3), C'(j3): the derivatives [1/rad of R and C's units] of `interpolate` at j3.
        Linear interpolation makes them constant on each grid interval: (R[i+1] - R[i]) / h.
        At a grid point inside the table the interval is the one j3 is moving into (direction
        > 0: the next one, < 0: the previous one, 0: the interval `interpolate` uses, the
        previous one). Outside the grid (within `margin`, where interpolate holds the end
        values) and for a table of one j3 they are zero; further out raises as interpolate."""
        lo, hi = self.j3_range
        if not (math.isfinite(j3) and lo - margin - 1e-9 <= j3 <= hi + margin + 1e-9):
            raise TableError(f"j3 = {j3!r} rad is outside the table's range [{lo}, {hi}]"
                             + (f" by more than {margin} rad" if margin else ""))
        zero = (np.zeros_like(self.R[0]), np.zeros_like(self.C[0]))
        if len(self.j3) == 1 or j3 < lo or j3 > hi or (j3 == lo and direction < 0) \
                or (j3 == hi and direction > 0):
            return zero
        side = "right" if direction > 0 else "left"
        i = int(np.clip(np.searchsorted(self.j3, j3, side=side) - 1, 0, len(self.j3) - 2))
        h = self.j3[i + 1] - self.j3[i]
        return (self.R[i + 1] - self.R[i]) / h, (self.C[i + 1] - self.C[i]) / h


def save_table(path, table: LvsTable, extra: dict | None = None) -> None:
    doc = {
        "format_version": FORMAT_VERSION,
        "robot": table.robot,
        **({"provenance": "bag", "bag_sha256": table.bag_sha256} if table.bag_sha256
           else {"urdf_sha256": table.urdf_sha256}),
        "units": dict(UNITS),
        "V_order": list(V_ORDER),
        "joints": list(table.joints),
        "j3": [float(v) for v in table.j3],
        "R": [[[float(x) for x in row] for row in R] for R in table.R],
        "C": [[float(x) for x in c] for c in table.C],
    }
    doc.update(table.meta)
    doc.update(extra or {})
    path = pathlib.Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("# Linear approximation j = R(j3) V + C(j3) of the leg's inverse kinematics in\n"
                    "# binocular visual space (Yamamura & Maru eq. 7-9), written by `lvs fit`.\n"
                    + yaml.safe_dump(doc, sort_keys=False, width=120))


def _array(doc, key, shape, where) -> np.ndarray:
    if key not in doc:
        raise TableError(f"{where}: missing field '{key}'")
    try:
        arr = np.array(doc[key], dtype=float)
    except (TypeError, ValueError):
        raise TableError(f"{where}: field '{key}' is not a numeric array") from None
    if arr.shape != shape:
        raise TableError(f"{where}: field '{key}' has shape {arr.shape}, expected {shape}")
    if not np.all(np.isfinite(arr)):
        raise TableError(f"{where}: field '{key}' holds a non-finite number")
    return arr


def load_table(path, urdf_sha256: str | None = None, bag_sha256: str | None = None) -> LvsTable:
    """Read and validate a table. With urdf_sha256, also check that a table fitted on a URDF
    was fitted on that URDF; a table fitted from a bag (provenance: bag) passes that check, as
    it comes from the robot's own measurements, not from any URDF. With bag_sha256, require a
    table fitted from that bag."""
    where = str(path)
    try:
        doc = yaml.safe_load(pathlib.Path(path).read_text())
    except OSError as exc:
        raise TableError(f"{where}: cannot read: {exc.strerror}") from None
    except yaml.YAMLError as exc:
        raise TableError(f"{where}: not valid YAML: {exc}") from None
    if not isinstance(doc, dict):
        raise TableError(f"{where}: expected a mapping at the top level")
    if doc.get("format_version") != FORMAT_VERSION:
        raise TableError(f"{where}: field 'format_version' is {doc.get('format_version')!r}, "
                         f"expected {FORMAT_VERSION}")
    units = doc.get("units")
    if units != UNITS:
        raise TableError(f"{where}: field 'units' is {units!r}, expected {UNITS}")
    if doc.get("V_order") != V_ORDER:
        raise TableError(f"{where}: field 'V_order' must be {V_ORDER}")
    joints = doc.get("joints")
    if not (isinstance(joints, list) and len(joints) == 3 and all(isinstance(j, str) for j in joints)):
        raise TableError(f"{where}: field 'joints' must list the names of j0, j1, j2")
    if "j3" not in doc or not isinstance(doc["j3"], list) or not doc["j3"]:
        raise TableError(f"{where}: field 'j3' must be a non-empty list")
    k = len(doc["j3"])
    j3 = _array(doc, "j3", (k,), where)
    if np.any(np.diff(j3) <= 0):
        raise TableError(f"{where}: field 'j3' must be strictly increasing")
    R = _array(doc, "R", (k, 3, 3), where)
    C = _array(doc, "C", (k, 3), where)
    provenance = doc.get("provenance", "urdf")
    if provenance not in PROVENANCES:
        raise TableError(f"{where}: field 'provenance' is {provenance!r}, expected one of {list(PROVENANCES)}")
    sha = doc.get("urdf_sha256", "")
    bag = doc.get("bag_sha256", "")
    if provenance == "bag":
        if not (isinstance(bag, str) and SHA256_HEX.match(bag)):
            raise TableError(f"{where}: provenance 'bag' needs field 'bag_sha256' (64 hex digits), got {bag!r}")
        if sha:
            raise TableError(f"{where}: provenance 'bag' with a field 'urdf_sha256' as well: fitted from a bag "
                             "or on a URDF, not both")
    elif bag:
        raise TableError(f"{where}: field 'bag_sha256' in a table of provenance 'urdf' (add 'provenance: bag')")
    if urdf_sha256 is not None and provenance == "urdf" and sha != urdf_sha256:
        raise TableError(f"{where}: field 'urdf_sha256' is {sha!r} but the robot's URDF hashes to "
                         f"{urdf_sha256!r}: the table was fitted on another robot; run `lvs fit`")
    if bag_sha256 is not None and provenance != "bag":
        raise TableError(f"{where}: the table was fitted on a URDF (urdf_sha256 {sha!r}), not from the bag "
                         f"{bag_sha256!r}; run `lvs fit --from-bag`")
    if bag_sha256 is not None and bag != bag_sha256:
        raise TableError(f"{where}: field 'bag_sha256' is {bag!r} but the bag hashes to {bag_sha256!r}: "
                         "the table was fitted from another recording; run `lvs fit --from-bag`")
    known = {"format_version", "robot", "urdf_sha256", "bag_sha256", "provenance", "units", "V_order",
             "joints", "j3", "R", "C"}
    return LvsTable(j3=j3, R=R, C=C, joints=joints, urdf_sha256=sha, robot=str(doc.get("robot", "")),
                    meta={k: v for k, v in doc.items() if k not in known}, bag_sha256=bag)


# A table predicts the joint motion j' = R V over the robot's visual space. Over the extent of V
# that the leg's tip spans within its joint limits, the shipped tables predict at most 15.8
# times a joint's URDF range (hoap1 table; 13.4 the paper's); a table that predicts more than
# PLAUSIBLE_SPAN times it (an R a hundred times too large) does not describe this robot.
PLAUSIBLE_SPAN = 100.0
PLAUSIBILITY_GRID = 9       # samples per joint over its URDF range


def implausible(table: LvsTable, model, factor: float = PLAUSIBLE_SPAN) -> str:
    """Why the table's R is implausible for the robot of `model` (a core.kinematics.LegEyeModel),
    "" if it is not: at each j3 of the table, sum_k |R_ik| (extent of V_k) over the tip's
    reachable visual space (its joints on a grid within their URDF limits, the cameras fixating
    the tip) must stay within factor x the URDF range of joint i."""
    import itertools

    from .fit import binocular_of_points
    limits = np.asarray(model.leg_limits, dtype=float)
    span = limits[:, 1] - limits[:, 0]
    grid = np.array(list(itertools.product(*[np.linspace(lo, hi, PLAUSIBILITY_GRID) for lo, hi in limits])))
    for j3, R in zip(table.j3, table.R):
        V = binocular_of_points(model, model.tip_positions(grid, float(j3)))
        V = V[np.all(np.isfinite(V), axis=1)]
        if len(V) == 0:
            continue
        predicted = np.abs(R) @ (V.max(axis=0) - V.min(axis=0))
        ratio = predicted / span
        i = int(np.argmax(ratio))
        if ratio[i] > factor:
            return (f"R at j3 = {j3:.3f} rad predicts {predicted[i]:.1f} rad of {table.joints[i]} over the "
                    f"robot's visual space, {ratio[i]:.0f} x its URDF range of {span[i]:.2f} rad (at most "
                    f"{factor:g} x): the table does not describe this robot")
    return ""
