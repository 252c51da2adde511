"""A small URDF reader: joints, their origins, axes and limits. The URDF is the one source of
geometry; everything that needs a length or an axis reads it through this module."""
from __future__ import annotations

import dataclasses
import hashlib
import pathlib
import xml.etree.ElementTree as ET

import numpy as np

PACKAGE = "lvs_ros"


class UrdfError(ValueError):
    """The URDF is missing, unreadable or lacks what the model needs."""


def rpy_matrix(rpy) -> np.ndarray:
    """Rotation matrix of URDF roll-pitch-yaw (fixed axes x, y, z: R = Rz(y) Ry(p) Rx(r))."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    return np.array([
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ])


def axis_angle_matrix(axis, angle: float) -> np.ndarray:
    """Rodrigues' rotation about a unit axis."""
    x, y, z = axis
    c, s = np.cos(angle), np.sin(angle)
    C = 1.0 - c
    return np.array([
        [c + x * x * C, x * y * C - z * s, x * z * C + y * s],
        [y * x * C + z * s, c + y * y * C, y * z * C - x * s],
        [z * x * C - y * s, z * y * C + x * s, c + z * z * C],
    ])


def homogeneous(rotation: np.ndarray, translation) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = rotation
    T[:3, 3] = translation
    return T


@dataclasses.dataclass(frozen=True)
class Joint:
    name: str
    type: str
    parent: str
    child: str
    origin: np.ndarray          # 4x4 transform parent -> joint frame at zero angle
    axis: np.ndarray            # unit axis in the joint frame
    lower: float = -np.inf      # [rad]
    upper: float = np.inf       # [rad]
    velocity: float = np.inf    # [rad/s]

    @property
    def movable(self) -> bool:
        return self.type in ("revolute", "continuous")

    def transform(self, angle: float) -> np.ndarray:
        """Parent link -> child link for this joint angle [rad]."""
        if not self.movable:
            return self.origin
        return self.origin @ homogeneous(axis_angle_matrix(self.axis, angle), (0.0, 0.0, 0.0))


def _floats(text: str | None, n: int, default) -> np.ndarray:
    if text is None:
        return np.array(default, dtype=float)
    values = [float(v) for v in text.split()]
    if len(values) != n:
        raise UrdfError(f"expected {n} numbers, got {text!r}")
    return np.array(values)


@dataclasses.dataclass(frozen=True)
class Visual:
    """One <visual> of a link: what the cameras see of it (and PyBullet renders)."""
    link: str
    origin: np.ndarray          # 4x4 transform link -> geometry frame
    shape: str                  # "box", "sphere", "cylinder" (along its z axis) or "mesh"
    size: tuple                 # box: full (x, y, z) [m]; sphere: (radius,); cylinder: (radius, length)


_SHAPES = {"box": ("size", 3), "sphere": ("radius", 1), "cylinder": (("radius", "length"), 2)}


def _visual(link: str, el) -> Visual:
    origin_el = el.find("origin")
    xyz = _floats(origin_el.get("xyz") if origin_el is not None else None, 3, (0, 0, 0))
    rpy = _floats(origin_el.get("rpy") if origin_el is not None else None, 3, (0, 0, 0))
    geometry = el.find("geometry")
    shape = geometry[0] if geometry is not None and len(geometry) else None
    if shape is None:
        raise UrdfError(f"visual of link {link!r} has no geometry")
    if shape.tag == "mesh":
        size = ()
    elif shape.tag in _SHAPES:
        attrs, n = _SHAPES[shape.tag]
        if isinstance(attrs, tuple):
            size = tuple(float(shape.get(a)) for a in attrs)
        else:
            size = tuple(_floats(shape.get(attrs), n, None))
        if len(size) != n or not all(v > 0 for v in size):
            raise UrdfError(f"visual of link {link!r}: {shape.tag} sizes must be positive, got {size}")
    else:
        raise UrdfError(f"visual of link {link!r}: unknown geometry {shape.tag!r}")
    return Visual(link=link, origin=homogeneous(rpy_matrix(rpy), xyz), shape=shape.tag, size=size)


@dataclasses.dataclass
class RobotModel:
    """Joints of a URDF, indexed by name and by child link, and the links' visuals."""
    name: str
    path: pathlib.Path
    sha256: str
    joints: dict[str, Joint]
    massless_links: tuple = ()      # links with no <inertial>: frames, as ROS tools take them
    visuals: tuple = ()             # Visual of every link, in file order

    @classmethod
    def from_file(cls, path) -> "RobotModel":
        path = pathlib.Path(path)
        try:
            data = path.read_bytes()
            root = ET.fromstring(data)
        except (OSError, ET.ParseError) as exc:
            raise UrdfError(f"{path}: cannot read URDF: {exc}") from exc
        joints: dict[str, Joint] = {}
        for el in root.findall("joint"):
            try:
                origin_el = el.find("origin")
                xyz = _floats(origin_el.get("xyz") if origin_el is not None else None, 3, (0, 0, 0))
                rpy = _floats(origin_el.get("rpy") if origin_el is not None else None, 3, (0, 0, 0))
                axis_el = el.find("axis")
                axis = _floats(axis_el.get("xyz") if axis_el is not None else None, 3, (1, 0, 0))
                limit = el.find("limit")
                lower = float(limit.get("lower", "-inf")) if limit is not None else -np.inf
                upper = float(limit.get("upper", "inf")) if limit is not None else np.inf
                velocity = float(limit.get("velocity", "inf")) if limit is not None else np.inf
                joint = Joint(
                    name=el.get("name"), type=el.get("type"),
                    parent=el.find("parent").get("link"), child=el.find("child").get("link"),
                    origin=homogeneous(rpy_matrix(rpy), xyz), axis=axis / np.linalg.norm(axis),
                    lower=lower, upper=upper, velocity=velocity)
            except (AttributeError, TypeError, ValueError) as exc:
                raise UrdfError(f"{path}: joint {el.get('name')!r} is malformed: {exc}") from exc
            joints[joint.name] = joint
        massless = tuple(el.get("name") for el in root.findall("link") if el.find("inertial") is None)
        try:
            visuals = tuple(_visual(link.get("name"), v) for link in root.findall("link")
                            for v in link.findall("visual"))
        except (TypeError, ValueError) as exc:
            raise UrdfError(f"{path}: {exc}") from exc
        return cls(name=root.get("name", ""), path=path,
                   sha256=hashlib.sha256(data).hexdigest(), joints=joints, massless_links=massless,
                   visuals=visuals)

    def joint(self, name: str) -> Joint:
        try:
            return self.joints[name]
        except KeyError:
            raise UrdfError(f"{self.path}: no joint named {name!r}") from None

    def chain(self, base_link: str, tip_link: str) -> list[Joint]:
        """Joints from base_link down to tip_link, in order."""
        by_child = {j.child: j for j in self.joints.values()}
        out: list[Joint] = []
        link = tip_link
        while link != base_link:
            if link not in by_child:
                raise UrdfError(f"{self.path}: link {tip_link!r} does not descend from {base_link!r}")
            joint = by_child[link]
            out.append(joint)
            link = joint.parent
        return out[::-1]


def share_dir() -> pathlib.Path:
    """The package's data directory: the installed share/lvs_ros, else the source tree."""
    try:
        from ament_index_python.packages import get_package_share_directory
        return pathlib.Path(get_package_share_directory(PACKAGE))
    except Exception:  # not installed through colcon: running from the source tree
        return pathlib.Path(__file__).resolve().parents[2]


def urdf_path(preset: str) -> pathlib.Path:
    """urdf/<preset>.urdf; a path to a .urdf file is returned as it is."""
    if preset.endswith(".urdf"):
        return pathlib.Path(preset)
    path = share_dir() / "urdf" / f"{preset}.urdf"
    if not path.exists():
        raise UrdfError(f"no URDF for robot preset {preset!r} (looked for {path})")
    return path


def load_robot(preset: str) -> RobotModel:
    return RobotModel.from_file(urdf_path(preset))
