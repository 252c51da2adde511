"""A PyBullet scene of the leg-eye robot and a red target, rendered by the two head cameras.

No ROS import. The robot is the URDF (the one source of geometry) loaded with a fixed base at
the world origin, so world coordinates are base_link coordinates. The camera poses come from
our own URDF forward kinematics (core.kinematics.LegEyeModel.camera_pose), not from PyBullet:
getLinkState reports a link's *inertial* frame unless asked for worldLinkFramePosition, and
several links of our URDFs have non-zero inertial origins. The rendered robot is posed by
PyBullet from the same URDF; test/sim/test_scene.py checks that PyBullet's link frames equal
our FK and that the rendered marker and target centroids are where core.camera.project puts
them, to sub-pixel.

Rendering is PyBullet's software TinyRenderer (no display, deterministic), with a light from
behind each camera and a high ambient term so that the marker and the target keep saturated,
near-uniform colours for HSV thresholding.

A SceneDressing (sim/dressing.py) adds a photograph on a wall behind the workspace, a floor,
decoys and other light; its defaults are today's white scene. The offline use, without ROS:

    with StereoScene(urdf_path("hoap1"), K, dressing=SceneDressing(
            background="skimage:astronaut", distractors="default")) as scene:
        left, right = scene.render(q, t=0.5)      # t [s]: sim time (decoy motion, light drift)
    effects = camera_effects.CameraEffects("realistic", seed=1)
    left = effects.apply(left, "left", 0.5)
"""
from __future__ import annotations

import contextlib
import os
import pathlib
import sys
import tempfile

import cv2
import numpy as np
import pybullet as p

from ..core.camera import Intrinsics
from ..core.stereo_tracking import TARGET_RING_BEADS
from ..core.fit import reach, region_centre
from ..core.kinematics import BASE_LINK, OPTICAL_FRAMES, TIP_LINK, LegEyeModel
from ..core.urdf_model import RobotModel
from .dressing import (Distractor, DressingError, Lighting, SceneDressing, distractor_preset,
                       head_frame, load_image, parse_distractors)

__all__ = ["StereoScene", "SceneDressing", "Distractor", "Lighting", "DressingError"]

TARGET_RGBA = (1.0, 0.0, 0.0, 1.0)  # the paper's red object
# OpenGL camera (x right, y up, z backward) from the REP 103 optical frame (x right, y down,
# z forward): T_gl = T_optical @ diag(1, -1, -1, 1).
_OPTICAL_TO_GL = np.diag([1.0, -1.0, -1.0, 1.0])


def view_matrix(T_base_optical: np.ndarray) -> list[float]:
    """PyBullet view matrix (OpenGL, column-major) of a camera whose optical frame has the pose
    T_base_optical: eye at its origin, looking along its z axis, up = its -y axis."""
    view = np.linalg.inv(np.asarray(T_base_optical, dtype=float) @ _OPTICAL_TO_GL)
    return view.T.reshape(-1).tolist()


def projection_matrix(K: Intrinsics, near: float, far: float,
                      pixel_shift=(0.0, 0.0)) -> list[float]:
    """PyBullet projection matrix (OpenGL, column-major) of the pinhole K: normalised device
    x = -1 is the left edge of pixel column 0 (u = -0.5), y = +1 the top edge of row 0
    (v = -0.5). With pixel_shift = (0, 0) and Intrinsics.from_vertical_fov this is the matrix
    of computeProjectionMatrixFOV(vfov, W/H, near, far); it also holds for an off-centre
    (cx, cy) and fx != fy. pixel_shift (du, dv) [px] moves the rendered image content by that
    much (see TINY_RENDERER_SHIFT)."""
    W, H = K.width, K.height
    cx, cy = K.cx + pixel_shift[0], K.cy + pixel_shift[1]
    P = np.array([
        [2.0 * K.fx / W, 0.0, 1.0 - 2.0 * (cx + 0.5) / W, 0.0],
        [0.0, 2.0 * K.fy / H, 2.0 * (cy + 0.5) / H - 1.0, 0.0],
        [0.0, 0.0, -(far + near) / (far - near), -2.0 * far * near / (far - near)],
        [0.0, 0.0, -1.0, 0.0],
    ])
    return P.T.reshape(-1).tolist()


# TinyRenderer samples each pixel at its corner, not its centre: with the exact projection
# matrix, a sphere's rendered centroid lands at (u + 0.5, v - 0.5) px (measured at 160x120,
# 320x240 and 321x241). Rendering with this shift puts the content where K says it is.
TINY_RENDERER_SHIFT = (-0.5, 0.5)


@contextlib.contextmanager
def _captured_stdout():
    """Collect what the C library writes to stdout (PyBullet's URDF importer warns about every
    link without an inertial), so that it reaches the caller only when loading fails."""
    sys.stdout.flush()
    saved = os.dup(1)
    with tempfile.TemporaryFile(mode="w+b") as tmp:
        os.dup2(tmp.fileno(), 1)
        text = []
        try:
            yield text
        finally:
            os.dup2(saved, 1)
            os.close(saved)
            tmp.seek(0)
            text.append(tmp.read().decode(errors="replace"))


def sphere_image_centre(T_base_optical: np.ndarray, K: Intrinsics, centre, radius: float):
    """Pixel (u, v) of the centre of the ellipse a sphere projects to: the expected centroid
    of its blob. It differs from the projection of the sphere's centre by a perspective term
    of order f (radius / distance)^2 tan(angle off axis)."""
    c = np.linalg.solve(T_base_optical, np.append(np.asarray(centre, dtype=float), 1.0))[:3]
    if c @ c <= radius * radius or c[2] <= 0:
        raise ValueError("the camera is inside the sphere or behind it")
    # The silhouette cone: rays x with (x.c)^2 = |x|^2 (|c|^2 - r^2); its conic on z = 1.
    M = np.outer(c, c) - (c @ c - radius * radius) * np.eye(3)
    x, y = np.linalg.solve(M[:2, :2], -M[:2, 2])
    return float(K.fx * x + K.cx), float(K.fy * y + K.cy)


RING_BEADS = TARGET_RING_BEADS   # spheres on the ring target's circle (the tracker's model of it)
RING_BEAD_FRACTION = 0.4  # bead radius / tip marker radius


def ring_bead_positions(radius: float, beads: int = RING_BEADS) -> list[tuple[float, float, float]]:
    """Bead centres of a ring of `radius` [m] about the origin in the local x-y plane."""
    angles = 2.0 * np.pi * np.arange(beads) / beads
    return [(float(radius * np.cos(a)), float(radius * np.sin(a)), 0.0) for a in angles]


def _quaternion(R: np.ndarray) -> tuple[float, float, float, float]:
    """(x, y, z, w) of a rotation matrix."""
    from scipy.spatial.transform import Rotation
    return tuple(float(v) for v in Rotation.from_matrix(np.asarray(R, dtype=float)).as_quat())


def quaternion_z_to(direction) -> tuple[float, float, float, float]:
    """(x, y, z, w) of the shortest rotation that takes +z to `direction`."""
    d = np.asarray(direction, dtype=float)
    d = d / np.linalg.norm(d)
    axis = np.cross([0.0, 0.0, 1.0], d)
    s, c = np.linalg.norm(axis), d[2]
    if s < 1e-12:
        return (0.0, 0.0, 0.0, 1.0) if c > 0 else (1.0, 0.0, 0.0, 0.0)
    half = np.arctan2(s, c) / 2.0
    axis = axis / s * np.sin(half)
    return (float(axis[0]), float(axis[1]), float(axis[2]), float(np.cos(half)))


class StereoScene:
    """The robot of `urdf_path` and a red target in a PyBullet DIRECT client of its own;
    render() gives the left and right camera images.

    The target is the paper's "red object" at the point the tip is to reach. target_shape
    'ring' (the default) is a ring of red beads about that point that always faces the
    cameras; its hole is wider than the tip marker, so the marker can enter it and stay
    visible, and the ring's centroid stays at the point when the marker is inside: a red
    sphere at the point would hide the marker (or be hidden by it) as the servo converges.
    target_radius is the ring's radius (<= 0: twice the tip marker's radius).
    target_shape 'sphere' is a red sphere of target_radius (<= 0: the marker's radius).

    dressing: a SceneDressing (background wall, floor, decoys, lighting; None: today's white
    scene with the light of `ambient` and `diffuse`). A bad image or decoy value raises
    DressingError (a ValueError) naming it."""

    def __init__(self, urdf_path, intrinsics: Intrinsics, target_radius: float = 0.0,
                 near: float = 0.01, far: float = 10.0,
                 ambient: float = 0.65, diffuse: float = 0.35, target_shape: str = "ring",
                 dressing: SceneDressing | None = None):
        self.urdf_path = pathlib.Path(urdf_path)
        self.model = LegEyeModel(RobotModel.from_file(self.urdf_path))
        self.intrinsics = intrinsics
        self.near, self.far = float(near), float(far)
        if dressing is None:
            dressing = SceneDressing(lighting=Lighting(ambient=float(ambient), diffuse=float(diffuse)))
        self.dressing = dressing
        self.lighting = dressing.lighting
        self.time = 0.0
        self.decoys: list[tuple[Distractor, int]] = []   # (object, body)
        self.textures: dict[str, int] = {}               # "background"/"floor" -> body
        self._tmp = tempfile.TemporaryDirectory(prefix="lvs_scene_")
        self.target_position = None
        self.q: dict[str, float] = {}
        self._projection = projection_matrix(intrinsics, self.near, self.far, TINY_RENDERER_SHIFT)
        self.client = p.connect(p.DIRECT)
        if self.client < 0:
            raise RuntimeError("cannot start a PyBullet DIRECT client")
        try:
            # Base link frame at the world origin: world coordinates are base_link coordinates.
            with _captured_stdout() as output:
                try:
                    self.robot = p.loadURDF(str(self.urdf_path), basePosition=(0, 0, 0),
                                            useFixedBase=True, physicsClientId=self.client)
                except p.error:
                    self.robot = -1
            if self.robot < 0:
                raise RuntimeError(f"PyBullet cannot load {self.urdf_path}: {''.join(output).strip()}")
            self.joint_index: dict[str, int] = {}
            self.link_index: dict[str, int] = {}
            for i in range(p.getNumJoints(self.robot, physicsClientId=self.client)):
                info = p.getJointInfo(self.robot, i, physicsClientId=self.client)
                self.joint_index[info[1].decode()] = i
                self.link_index[info[12].decode()] = i
            self.marker_radius = self._sphere_radius(TIP_LINK)
            if target_shape not in ("ring", "sphere"):
                raise ValueError(f"target_shape must be 'ring' or 'sphere', got {target_shape!r}")
            self.target_shape = target_shape
            if target_shape == "sphere":
                self.target_radius = float(target_radius) if target_radius > 0 else self.marker_radius
                shape = p.createVisualShape(p.GEOM_SPHERE, radius=self.target_radius,
                                            rgbaColor=TARGET_RGBA, physicsClientId=self.client)
            else:
                self.target_radius = float(target_radius) if target_radius > 0 else 2.0 * self.marker_radius
                bead = RING_BEAD_FRACTION * self.marker_radius
                if self.target_radius - bead <= self.marker_radius:
                    raise ValueError(f"ring target radius {self.target_radius} m leaves no room for the "
                                     f"tip marker (radius {self.marker_radius} m) in its hole")
                positions = ring_bead_positions(self.target_radius)
                shape = p.createVisualShapeArray(
                    shapeTypes=[p.GEOM_SPHERE] * len(positions), radii=[bead] * len(positions),
                    visualFramePositions=positions, rgbaColors=[TARGET_RGBA] * len(positions),
                    physicsClientId=self.client)
            self.target = p.createMultiBody(baseMass=0.0, baseCollisionShapeIndex=-1,
                                            baseVisualShapeIndex=shape,
                                            basePosition=(0.0, 0.0, -100.0),
                                            physicsClientId=self.client)
            if dressing.background:
                self._add_wall(dressing.background, dressing.background_distance)
            if dressing.floor:
                self._add_floor(dressing.floor)
            self.set_distractors(dressing.distractors)
        except Exception:
            self.close()
            raise
        # (link index, visual index within the link, URDF colour) of every robot visual
        self._visuals = []
        count: dict[int, int] = {}
        for shape in p.getVisualShapeData(self.robot, physicsClientId=self.client):
            link = shape[1]
            self._visuals.append((link, count.get(link, 0), tuple(shape[7])))
            count[link] = count.get(link, 0) + 1

    def _sphere_radius(self, link: str) -> float:
        """Radius of the first sphere visual of a link, as PyBullet loaded it from the URDF."""
        index = self.link_index.get(link)
        for shape in p.getVisualShapeData(self.robot, physicsClientId=self.client):
            if shape[1] == index and shape[2] == p.GEOM_SPHERE:
                return float(shape[3][0])
        raise ValueError(f"{self.urdf_path}: link {link!r} has no sphere visual")

    # ---------- scene state ----------
    def show_links(self, links=None) -> None:
        """Draw only the robot links named in `links` (all of them for None); the others get
        a fully transparent colour, which TinyRenderer skips. For checks that the rendered
        robot is where the URDF kinematics puts it, free of occlusion by other links."""
        keep = None
        if links is not None:
            unknown = [n for n in links if n not in self.link_index and n != BASE_LINK]
            if unknown:
                raise ValueError(f"{self.urdf_path}: no links named {unknown}")
            keep = {-1 if n == BASE_LINK else self.link_index[n] for n in links}
        for link, shape_index, rgba in self._visuals:
            color = rgba if keep is None or link in keep else (*rgba[:3], 0.0)
            p.changeVisualShape(self.robot, link, shapeIndex=shape_index, rgbaColor=color,
                                physicsClientId=self.client)

    def link_pose(self, link: str) -> np.ndarray:
        """World (= base_link) pose of a URDF link frame as PyBullet has it posed: the
        worldLinkFrame of getLinkState, not its inertial frame."""
        if link == BASE_LINK:
            return np.eye(4)
        state = p.getLinkState(self.robot, self.link_index[link], computeForwardKinematics=True,
                               physicsClientId=self.client)
        T = np.eye(4)
        T[:3, :3] = np.array(p.getMatrixFromQuaternion(state[5])).reshape(3, 3)
        T[:3, 3] = state[4]
        return T

    def set_joint_positions(self, q: dict[str, float]) -> None:
        """Pose the robot: URDF joint name -> angle [rad]; unknown names are ignored, joints
        not named keep their last angle (0 at start)."""
        for name, angle in q.items():
            index = self.joint_index.get(name)
            if index is not None:
                p.resetJointState(self.robot, index, float(angle), physicsClientId=self.client)
                self.q[name] = float(angle)

    def set_target(self, xyz) -> None:
        """Move the red target's centre to xyz (base_link) [m]; None hides it."""
        if xyz is None:
            self.target_position = None   # _place_target puts it far below, out of every view
        else:
            position = tuple(float(v) for v in xyz)
            if len(position) != 3 or not all(np.isfinite(position)):
                raise ValueError(f"target position must be 3 finite numbers, got {xyz!r}")
            self.target_position = np.array(position)
        self._place_target()

    def _place_target(self) -> None:
        """Put the target where set_target said; a ring turns to face the camera pair."""
        if self.target_position is None:
            p.resetBasePositionAndOrientation(self.target, (0.0, 0.0, -100.0), (0, 0, 0, 1),
                                              physicsClientId=self.client)
            return
        orientation = self._facing(self.target_position) if self.target_shape == "ring" else (0, 0, 0, 1)
        p.resetBasePositionAndOrientation(self.target, self.target_position.tolist(), orientation,
                                          physicsClientId=self.client)

    # ---------- dressing ----------
    def _textured_quad(self, value: str, centre, R: np.ndarray, need_w: float, need_h: float) -> int:
        """A rectangle textured with the image `value`, centred at `centre` with its image
        right / down / away-from-the-viewer along R's columns, at least need_w x need_h [m]
        half-extents and the image's aspect ratio; returns its body."""
        image = load_image(value)
        h, w = image.shape[:2]
        scale = max(need_w / w, need_h / h)
        hw, hh = scale * w, scale * h
        folder = pathlib.Path(self._tmp.name)
        index = len(list(folder.iterdir()))
        png, obj = folder / f"texture{index}.png", folder / f"quad{index}.obj"
        cv2.imwrite(str(png), cv2.cvtColor(image, cv2.COLOR_RGB2BGR))
        # corners (right, down) with OpenGL texture coordinates (v = 1 at the image's top);
        # the two triangles wound to face a viewer on the -z side (TinyRenderer culls the
        # other side)
        obj.write_text("".join(f"v {x * hw:.6f} {y * hh:.6f} 0\n" for x, y in
                               ((-1, -1), (1, -1), (1, 1), (-1, 1)))
                       + "vt 0 1\nvt 1 1\nvt 1 0\nvt 0 0\nvn 0 0 -1\n"
                       + "f 3/3/1 2/2/1 1/1/1\nf 4/4/1 3/3/1 1/1/1\n")
        with _captured_stdout() as output:
            try:
                shape = p.createVisualShape(p.GEOM_MESH, fileName=str(obj), rgbaColor=(1, 1, 1, 1),
                                            physicsClientId=self.client)
                texture = p.loadTexture(str(png), physicsClientId=self.client)
            except p.error:
                shape = texture = -1
        if shape < 0 or texture < 0:
            raise DressingError(f"PyBullet cannot use the image {value!r}: {''.join(output).strip()}")
        body = p.createMultiBody(baseMass=0.0, baseCollisionShapeIndex=-1, baseVisualShapeIndex=shape,
                                 basePosition=np.asarray(centre, dtype=float).tolist(),
                                 baseOrientation=_quaternion(R), physicsClientId=self.client)
        p.changeVisualShape(body, -1, textureUniqueId=texture, rgbaColor=(1, 1, 1, 1),
                            physicsClientId=self.client)
        return body

    def _view_half_extents(self, distance: float, margin: float = 2.0) -> tuple[float, float]:
        """Half width and height [m] of a camera's view at `distance`, times `margin`."""
        K = self.intrinsics
        return (margin * distance * (K.width / 2.0) / K.fx, margin * distance * (K.height / 2.0) / K.fy)

    def _add_wall(self, value: str, distance: float) -> None:
        """The background photo on a wall facing the cameras at the fixation of the region
        centre, `distance` [m] from the eyes' midpoint along their mean optical axis."""
        if distance * 1.5 >= self.far:   # at vertical_fov 1 rad the corners of the view are 1.34 times as far
            raise DressingError(f"background_distance {distance} m: the wall must be within "
                                f"{self.far / 1.5:.2f} m (the renderer's far plane is {self.far} m)")
        frame = head_frame(self.model, region_centre(self.model))
        centre = frame[:3, 3] + distance * frame[:3, 2]
        self.textures["background"] = self._textured_quad(
            value, centre, frame[:3, :3], *self._view_half_extents(distance))

    def _add_floor(self, value: str) -> None:
        """A horizontal floor 2 cm below all the leg can reach, under the region centre; the
        image's top is away from the robot (+x)."""
        hip = self.model.spherical_to_cartesian(0.0, 0.0, 0.0)
        centre = region_centre(self.model)
        centre[2] = hip[2] - reach(self.model) - 0.02
        R = np.array([[0.0, -1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
        self.textures["floor"] = self._textured_quad(value, centre, R, 1.0, 1.0)

    def resolve_distractors(self, value) -> tuple[Distractor, ...]:
        """The Distractor objects of a value (dressing.parse_distractors; presets for this
        robot's marker and target sizes)."""
        return parse_distractors(value, lambda name: distractor_preset(
            name, self.model, self.marker_radius, self.target_radius))

    def set_distractors(self, value) -> None:
        """Replace the decoys (a value of resolve_distractors); at run time too."""
        objects = self.resolve_distractors(value)
        for _, body in self.decoys:
            p.removeBody(body, physicsClientId=self.client)
        self.decoys = [(d, self._decoy_body(d)) for d in objects]
        self._place_decoys()

    def _decoy_body(self, d: Distractor) -> int:
        c = self.client
        if d.shape == "sphere":
            shape = p.createVisualShape(p.GEOM_SPHERE, radius=d.size, rgbaColor=d.rgba, physicsClientId=c)
        elif d.shape == "box":
            shape = p.createVisualShape(p.GEOM_BOX, halfExtents=[d.size / 2.0] * 3, rgbaColor=d.rgba,
                                        physicsClientId=c)
        elif d.shape == "patch":
            shape = p.createVisualShape(p.GEOM_CYLINDER, radius=d.size, length=0.05 * d.size,
                                        rgbaColor=d.rgba, physicsClientId=c)
        else:   # ring: beads as the target ring's
            positions = ring_bead_positions(d.size)
            shape = p.createVisualShapeArray(
                shapeTypes=[p.GEOM_SPHERE] * len(positions),
                radii=[RING_BEAD_FRACTION * self.marker_radius] * len(positions),
                visualFramePositions=positions, rgbaColors=[d.rgba] * len(positions),
                physicsClientId=c)
        return p.createMultiBody(baseMass=0.0, baseCollisionShapeIndex=-1, baseVisualShapeIndex=shape,
                                 basePosition=list(d.xyz), physicsClientId=c)

    def _place_decoys(self) -> None:
        """Each decoy where its motion puts it at self.time; rings and patches face the eyes."""
        for d, body in self.decoys:
            position = d.position(self.time)
            orientation = self._facing(position) if d.shape in ("ring", "patch") else (0, 0, 0, 1)
            p.resetBasePositionAndOrientation(body, position.tolist(), orientation,
                                              physicsClientId=self.client)

    def _facing(self, position) -> tuple[float, float, float, float]:
        """Orientation whose z axis points from `position` to the eyes' midpoint."""
        eyes = np.mean([self.camera_pose(side)[:3, 3] for side in OPTICAL_FRAMES], axis=0)
        if np.linalg.norm(eyes - position) > 1e-9:
            return quaternion_z_to(eyes - position)
        return (0.0, 0.0, 0.0, 1.0)

    # ---------- rendering ----------
    def camera_pose(self, side: str, q: dict[str, float] | None = None) -> np.ndarray:
        """base_link -> <side> optical frame, by our URDF kinematics, for q (default: the
        angles the scene was last posed with)."""
        return self.model.camera_pose(side, self.q if q is None else q)

    def render_camera(self, side: str) -> np.ndarray:
        """HxWx3 uint8 RGB image of one camera at the current pose."""
        if side not in OPTICAL_FRAMES:
            raise ValueError(f"side must be one of {sorted(OPTICAL_FRAMES)}, got {side!r}")
        T = self.camera_pose(side)
        K = self.intrinsics
        # By default the light comes from behind the camera, so every surface it sees is lit.
        _, _, rgba, _, _ = p.getCameraImage(
            K.width, K.height, viewMatrix=view_matrix(T), projectionMatrix=self._projection,
            renderer=p.ER_TINY_RENDERER, flags=p.ER_NO_SEGMENTATION_MASK, shadow=0,
            physicsClientId=self.client, **self.lighting.at(self.time, T[:3, 2]))
        rgba = np.asarray(rgba, dtype=np.uint8).reshape(K.height, K.width, 4)
        return np.ascontiguousarray(rgba[:, :, :3])

    def render(self, q: dict[str, float] | None = None,
               t: float | None = None) -> tuple[np.ndarray, np.ndarray]:
        """(left_rgb, right_rgb), HxWx3 uint8, after posing the robot with q (names -> rad)
        and, for t [s] (sim time: the frame's stamp), the moving decoys and the light drift."""
        if q is not None:
            self.set_joint_positions(q)
        if t is not None:
            self.time = float(t)
        if q is not None or t is not None:
            self._place_target()
            self._place_decoys()
        return self.render_camera("left"), self.render_camera("right")

    def close(self) -> None:
        if getattr(self, "_tmp", None) is not None:
            self._tmp.cleanup()
            self._tmp = None
        if getattr(self, "client", -1) >= 0:
            try:
                p.disconnect(physicsClientId=self.client)
            except p.error:
                pass
            self.client = -1

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def __del__(self):
        try:
            self.close()
        except Exception:  # interpreter shutdown: pybullet may already be gone
            pass
