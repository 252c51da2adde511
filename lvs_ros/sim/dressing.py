"""What a StereoScene shows besides the robot and the target: a photograph on a wall behind the
workspace, an optional floor texture, distractor objects (decoys) and the lighting.

No ROS import. SceneDressing() (all defaults) is today's scene: a white world, no decoys, the
light from behind each camera with ambient 0.65 and diffuse 0.35; a StereoScene given it
renders the same image, bit for bit, as one given none (test/sim/test_dressing.py).

Images are named by one string in every interface (ROS parameter, CLI, YAML):
  ""              none (the white world)
  skimage:NAME    a photo scikit-image ships: skimage.data.NAME()
  PATH            any file cv2.imread reads

Distractors are a preset name (`none`, `default`), a YAML file, or inline YAML (a string that
starts with '['): a list of {shape: sphere|ring|box|patch, rgba: [r, g, b, a] (0..1), size: m,
xyz: [x, y, z] m in base_link, motion: {axis: [x, y, z], amplitude: m, period: s}} (motion
optional). size is a sphere's radius, a ring's radius (beads as the target ring's), a box's
edge, a patch's (a thin disc facing the cameras) radius. The `default` preset is computed from
the robot (distractor_preset): a yellow ball of the tip marker's size, a red bead ring and a red
patch of the target ring's size, in both cameras' view at the fixation of Table 2's region
centre, each outside the region (core.fit.spherical_region) so that a correct tracker can servo.
"""
from __future__ import annotations

import dataclasses
import math
import pathlib

import cv2
import numpy as np
import yaml

SHAPES = ("sphere", "ring", "box", "patch")
DISTRACTOR_PRESETS = ("none", "default")
# The colour photographs scikit-image 0.26 ships in its wheel (no download), as skimage:NAME
COLOUR_PHOTOS = ("astronaut", "chelsea", "coffee", "hubble_deep_field", "immunohistochemistry",
                 "retina", "rocket")
YELLOW = (1.0, 1.0, 0.0, 1.0)
RED = (1.0, 0.0, 0.0, 1.0)


class DressingError(ValueError):
    """A background, floor or distractor value that cannot be used; the message names it."""


def load_image(value: str) -> np.ndarray:
    """HxWx3 uint8 RGB of an image value ("skimage:NAME" or a file path); DressingError when
    the file is unreadable or NAME is not a photo scikit-image ships."""
    value = str(value).strip()
    if value.startswith("skimage:"):
        name = value[len("skimage:"):]
        import skimage.data
        loader = getattr(skimage.data, name, None)
        if name.startswith("_") or not callable(loader):
            raise DressingError(f"{value!r}: skimage.data has no image {name!r}")
        try:
            image = np.asarray(loader())
        except Exception as exc:       # a data set needing a download, or not an image
            raise DressingError(f"{value!r}: skimage.data.{name}() failed: {exc}") from None
        if image.ndim not in (2, 3) or image.size == 0 or (image.ndim == 3 and image.shape[2] not in (3, 4)):
            raise DressingError(f"{value!r}: skimage.data.{name}() is not a 2-D image "
                                f"(shape {image.shape})")
        if image.dtype != np.uint8:
            lo, hi = float(image.min()), float(image.max())
            image = np.uint8(np.round(255.0 * (image - lo) / (hi - lo or 1.0)))
    else:
        bgr = cv2.imread(value, cv2.IMREAD_COLOR) if value else None
        if bgr is None:
            raise DressingError(f"cannot read the image file {value!r}")
        image = cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)
    if image.ndim == 2:
        image = np.stack([image] * 3, axis=-1)
    return np.ascontiguousarray(image[:, :, :3])


@dataclasses.dataclass(frozen=True)
class Motion:
    """A sinusoidal oscillation: offset(t) = amplitude sin(2 pi t / period) along axis."""
    axis: tuple[float, float, float]
    amplitude: float   # [m]
    period: float      # [s]

    def offset(self, t: float) -> np.ndarray:
        axis = np.asarray(self.axis, dtype=float)
        return axis / np.linalg.norm(axis) * self.amplitude * math.sin(2.0 * math.pi * t / self.period)


@dataclasses.dataclass(frozen=True)
class Distractor:
    """One decoy object (see the module docstring for the meaning of size per shape)."""
    shape: str
    rgba: tuple[float, float, float, float]
    size: float                         # [m]
    xyz: tuple[float, float, float]     # [m] base_link
    motion: Motion | None = None

    def position(self, t: float = 0.0) -> np.ndarray:
        """Centre [m] in base_link at sim time t [s]."""
        xyz = np.asarray(self.xyz, dtype=float)
        return xyz if self.motion is None else xyz + self.motion.offset(t)


@dataclasses.dataclass(frozen=True)
class Lighting:
    """PyBullet's light. direction (towards the light, base_link) all zero: from behind each
    camera (each eye gets its own, so every surface it sees is lit). drift = (direction
    amplitude [rad] of a turn about base_link z, intensity amplitude [fraction] of ambient and
    diffuse, period [s]): a slow sinusoid over sim time; all zero: none. The defaults are the
    scene's light before these parameters existed."""
    direction: tuple[float, float, float] = (0.0, 0.0, 0.0)
    color: tuple[float, float, float] = (1.0, 1.0, 1.0)
    ambient: float = 0.65
    diffuse: float = 0.35
    specular: float = 0.0
    drift: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def at(self, t: float, camera_z) -> dict:
        """getCameraImage's light keywords at sim time t [s] for a camera whose optical z axis
        (base_link) is camera_z."""
        direction = np.asarray(self.direction, dtype=float)
        if not direction.any():
            direction = -np.asarray(camera_z, dtype=float)
        ambient, diffuse = self.ambient, self.diffuse
        turn, intensity, period = self.drift
        if period > 0 and (turn or intensity):
            s = math.sin(2.0 * math.pi * t / period)
            c, n = math.cos(turn * s), math.sin(turn * s)
            direction = np.array([c * direction[0] - n * direction[1],
                                  n * direction[0] + c * direction[1], direction[2]])
            ambient, diffuse = ambient * (1.0 + intensity * s), diffuse * (1.0 + intensity * s)
        return dict(lightDirection=direction.tolist(), lightColor=list(self.color),
                    lightAmbientCoeff=ambient, lightDiffuseCoeff=diffuse,
                    lightSpecularCoeff=self.specular)


@dataclasses.dataclass(frozen=True)
class SceneDressing:
    """Everything a StereoScene shows besides the robot and the target (module docstring).

    background / floor: image values ("" none). background_distance [m]: the wall's distance
    from the head (the eyes' midpoint) along the mean optical axis at the fixation of Table 2's
    region centre; it faces the cameras there and is sized to fill both views with margin for
    the gaze. The floor is horizontal, below all the leg can reach. distractors: Distractor
    objects or a value for parse_distractors (resolved by the scene, which knows the robot)."""
    background: str = ""
    background_distance: float = 0.8
    floor: str = ""
    distractors: tuple[Distractor, ...] | str = ()
    lighting: Lighting = Lighting()

    def __post_init__(self):
        if not (math.isfinite(self.background_distance) and self.background_distance > 0):
            raise DressingError(f"background_distance must be > 0 m, got {self.background_distance!r}")


def _floats(value, n: int, what: str) -> tuple[float, ...]:
    try:
        out = tuple(float(x) for x in value)
    except (TypeError, ValueError):
        out = ()
    if len(out) != n or not all(math.isfinite(x) for x in out):
        raise DressingError(f"{what} must be {n} finite numbers, got {value!r}")
    return out


def distractor_from_dict(entry, where: str = "distractor") -> Distractor:
    """One Distractor from its YAML mapping; DressingError naming `where` and the fault."""
    if not isinstance(entry, dict):
        raise DressingError(f"{where}: a mapping with shape, rgba, size, xyz expected, got {entry!r}")
    unknown = set(entry) - {"shape", "rgba", "size", "xyz", "motion"}
    if unknown:
        raise DressingError(f"{where}: unknown keys {sorted(unknown)}")
    shape = entry.get("shape")
    if shape not in SHAPES:
        raise DressingError(f"{where}: shape must be one of {', '.join(SHAPES)}, got {shape!r}")
    rgba = _floats(entry.get("rgba", (1.0, 0.0, 0.0, 1.0)), 4, f"{where}: rgba")
    if not all(0.0 <= x <= 1.0 for x in rgba):
        raise DressingError(f"{where}: rgba values are 0..1, got {rgba}")
    size = _floats([entry.get("size")], 1, f"{where}: size")[0]
    if size <= 0:
        raise DressingError(f"{where}: size must be > 0 m, got {size}")
    xyz = _floats(entry.get("xyz"), 3, f"{where}: xyz")
    motion = entry.get("motion")
    if motion is not None:
        if not isinstance(motion, dict) or set(motion) - {"axis", "amplitude", "period"}:
            raise DressingError(f"{where}: motion is {{axis, amplitude, period}}, got {motion!r}")
        axis = _floats(motion.get("axis"), 3, f"{where}: motion axis")
        amplitude = _floats([motion.get("amplitude")], 1, f"{where}: motion amplitude")[0]
        period = _floats([motion.get("period")], 1, f"{where}: motion period")[0]
        if not any(axis) or amplitude < 0 or period <= 0:
            raise DressingError(f"{where}: motion needs a non-zero axis, amplitude >= 0 m and "
                                f"period > 0 s, got {motion!r}")
        motion = Motion(axis, amplitude, period)
    return Distractor(shape, rgba, size, xyz, motion)


def parse_distractors(value, preset=None) -> tuple[Distractor, ...]:
    """Distractors of a value: a tuple of Distractor (as is), a preset name, inline YAML
    (starts with '[') or a YAML file path. preset(name) gives a named preset's objects (the
    scene passes distractor_preset bound to its robot); DressingError for anything else."""
    if isinstance(value, (tuple, list)) and all(isinstance(d, Distractor) for d in value):
        return tuple(value)
    text = str(value).strip()
    if text in ("", "none"):
        return ()
    if text in DISTRACTOR_PRESETS:
        if preset is None:
            raise DressingError(f"distractor preset {text!r} needs the robot (a StereoScene resolves it)")
        return tuple(preset(text))
    if text.startswith("["):
        where, source = "inline distractors", text
    else:
        path = pathlib.Path(text)
        if path.suffix not in (".yaml", ".yml") or not path.is_file():
            raise DressingError(f"distractors {text!r}: not a preset ({', '.join(DISTRACTOR_PRESETS)}) "
                                "nor a readable .yaml file")
        where, source = str(path), path.read_text()
    try:
        entries = yaml.safe_load(source)
    except yaml.YAMLError as exc:
        raise DressingError(f"{where}: not YAML: {exc}") from None
    if entries is None:
        return ()
    if not isinstance(entries, list):
        raise DressingError(f"{where}: a list of distractors expected, got {type(entries).__name__}")
    return tuple(distractor_from_dict(e, f"{where}[{i}]") for i, e in enumerate(entries))


def distractors_yaml(distractors) -> str:
    """Inline YAML of Distractor objects (one line, starting with '['): the value that sets
    them as pybullet.distractors at run time, e.g. to put a decoy next to the target."""
    entries = []
    for d in distractors:
        entry = {"shape": d.shape, "rgba": [float(v) for v in d.rgba], "size": float(d.size),
                 "xyz": [float(v) for v in d.xyz]}
        if d.motion is not None:
            entry["motion"] = {"axis": [float(v) for v in d.motion.axis],
                               "amplitude": float(d.motion.amplitude), "period": float(d.motion.period)}
        entries.append(entry)
    return yaml.safe_dump(entries, default_flow_style=True, width=10 ** 6).strip()


# Where the `default` decoys sit: (normalised image x, y of the cyclopean view at the fixation
# of the region centre, range from the eyes' midpoint as a multiple of the centre's, the
# smallest: a decoy nearer than CLEARANCE x its size to the region goes farther along its ray).
# Checked in both views at the fixations of lvs demo's three runs too (test_dressing.py).
DEFAULT_LAYOUT = (("ball", (-0.32, -0.25), 1.35),
                  ("ring", (0.42, -0.32), 1.35),
                  ("patch", (-0.3, 0.05), 1.35))
CLEARANCE = 1.5


def region_points(model, counts=(11, 15, 12)) -> np.ndarray:
    """(n, 3) [m] base_link points sampling Table 2's region of `model` (core.fit.spherical_region)
    on a grid of counts over r, phi, psi."""
    from ..core.fit import spherical_region
    region = spherical_region(model)
    axes = [np.linspace(*region[k], n) for k, n in zip(("r", "phi_deg", "psi_deg"), counts)]
    return np.array([model.spherical_to_cartesian(r, np.radians(a), np.radians(b))
                     for r in axes[0] for a in axes[1] for b in axes[2]])


def distractor_preset(name: str, model, marker_radius: float, target_radius: float) -> tuple[Distractor, ...]:
    """The objects of a distractor preset for the LegEyeModel `model` (module docstring)."""
    if name == "none":
        return ()
    if name != "default":
        raise DressingError(f"no distractor preset {name!r} (one of {', '.join(DISTRACTOR_PRESETS)})")
    from ..core.fit import region_centre
    centre = region_centre(model)
    frame = head_frame(model, centre)
    depth = float(np.linalg.norm(centre - frame[:3, 3]))
    region = region_points(model)
    kinds = {"ball": ("sphere", YELLOW, marker_radius), "ring": ("ring", RED, target_radius),
             "patch": ("patch", RED, target_radius)}
    out = []
    for kind, (x, y), scale in DEFAULT_LAYOUT:
        ray = frame[:3, :3] @ np.array([x, y, 1.0])
        shape, rgba, size = kinds[kind]
        for k in range(100):
            point = frame[:3, 3] + ray / np.linalg.norm(ray) * depth * (scale + 0.05 * k)
            if np.min(np.linalg.norm(region - point, axis=1)) >= CLEARANCE * size:
                break
        out.append(Distractor(shape, rgba, float(size), tuple(float(v) for v in point)))
    return tuple(out)


def head_frame(model, point) -> np.ndarray:
    """4x4 pose of the cyclopean camera of `model` fixating `point` (base_link): origin at the
    eyes' midpoint, axes the normalised means of the two optical frames' (x right, y down, z
    forward)."""
    q = model.camera_angles(*model.fixation_angles(point))
    poses = [model.camera_pose(side, q) for side in ("left", "right")]
    z = poses[0][:3, 2] + poses[1][:3, 2]
    z /= np.linalg.norm(z)
    x = poses[0][:3, 0] + poses[1][:3, 0]
    x -= (x @ z) * z
    x /= np.linalg.norm(x)
    T = np.eye(4)
    T[:3, :3] = np.column_stack([x, np.cross(z, x), z])
    T[:3, 3] = (poses[0][:3, 3] + poses[1][:3, 3]) / 2.0
    return T
