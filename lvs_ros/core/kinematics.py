"""Kinematics of the leg-eye system, all read from the URDF.

Joint names (the interface between the paper's symbols and the URDF):
  j0, j1, j2  : LEG_JOINTS, the servoed joints (hip yaw, hip pitch, knee pitch)
  j3          : REDUNDANT_JOINT, the hip rotation about the thigh, held constant while servoing
  alpha_L, alpha_R, alpha_D : CAMERA_JOINTS (left pan, right pan, common tilt)
  n1, n2      : NECK_JOINTS (pan, tilt)

Camera angles as eq. 1 takes them (docs/model.md): alpha_L, alpha_R positive when the camera
turns to the right, alpha_D positive when both turn UP, so that a point below the eyes has
delta < 0. The pan joints' positions are alpha_L, alpha_R. The tilt joint's position is alpha_D
when its positive rotation turns the cameras up (paper.urdf: axis -y), -alpha_D when it turns
them down (hoap1.urdf: axis +y); LegEyeModel reads which from the URDF (tilt_sign) and maps
between the two in camera_angles / angles_from_joints.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from .urdf_model import Joint, RobotModel, UrdfError

BASE_LINK = "base_link"
TIP_LINK = "tip_marker"
LEG_JOINTS = ("j0_hip_yaw", "j1_hip_pitch", "j2_knee_pitch")
REDUNDANT_JOINT = "j3_hip_rotation"
CAMERA_JOINTS = ("left_camera_pan", "right_camera_pan", "camera_tilt")
NECK_JOINTS = ("neck_pan", "neck_tilt")
OPTICAL_FRAMES = {"left": "left_camera_optical_frame", "right": "right_camera_optical_frame"}


class WorkspaceError(ValueError):
    """The requested tip position cannot be reached within the joint limits."""


@dataclasses.dataclass
class Chain:
    """A serial chain of URDF joints from a base link to a tip link."""
    joints: list[Joint]

    def frames(self, q: dict[str, float]) -> list[np.ndarray]:
        """Base -> child link transform of every joint in the chain (missing angles are 0)."""
        T = np.eye(4)
        out = []
        for joint in self.joints:
            T = T @ joint.transform(q.get(joint.name, 0.0))
            out.append(T)
        return out

    def forward(self, q: dict[str, float]) -> np.ndarray:
        frames = self.frames(q)
        return frames[-1] if frames else np.eye(4)

    def position_jacobian(self, q: dict[str, float], names) -> np.ndarray:
        """d(tip position)/d(angles of `names`), 3 x len(names), geometric form a x (p - o)."""
        return self.position_and_jacobian(q, names)[1]

    def position_and_jacobian(self, q: dict[str, float], names) -> tuple[np.ndarray, np.ndarray]:
        """Tip position and its position Jacobian from one pass over the chain."""
        frames = self.frames(q)
        tip = frames[-1][:3, 3]
        index = {j.name: i for i, j in enumerate(self.joints)}
        J = np.zeros((3, len(names)))
        for col, name in enumerate(names):
            i = index[name]
            frame = frames[i]  # child frame: the joint rotates about its axis at this origin
            axis = frame[:3, :3] @ self.joints[i].axis
            J[:, col] = np.cross(axis, tip - frame[:3, 3])
        return tip.copy(), J


class LegEyeModel:
    """The leg and the active stereo head of one URDF preset."""

    def __init__(self, robot: RobotModel):
        self.robot = robot
        self.leg = Chain(robot.chain(BASE_LINK, TIP_LINK))
        self.cameras = {side: Chain(robot.chain(BASE_LINK, frame))
                        for side, frame in OPTICAL_FRAMES.items()}
        names = {j.name for j in self.leg.joints}
        for name in LEG_JOINTS + (REDUNDANT_JOINT,):
            if name not in names:
                raise UrdfError(f"{robot.path}: joint {name!r} is not on the leg chain")
        self.leg_limits = np.array([[robot.joint(n).lower, robot.joint(n).upper] for n in LEG_JOINTS])
        j3 = robot.joint(REDUNDANT_JOINT)
        self.j3_limits = (j3.lower, j3.upper)
        # Hip centre: the origin of the first leg joint, where the three hip axes intersect.
        self.hip_center = self.leg.frames({})[0][:3, 3].copy()
        self.tilt_sign = self._tilt_sign()

    def _tilt_sign(self) -> float:
        """+1 if a positive angle of the tilt joint turns the optical axes up (base_link +z),
        -1 if down: read from the URDF at zero angles."""
        tilt, h = CAMERA_JOINTS[2], 1e-3
        up = [self.cameras["left"].forward({tilt: a})[2, 2] for a in (-h, h)]
        if abs(up[1] - up[0]) < 1e-6:
            raise UrdfError(f"{self.robot.path}: joint {tilt!r} does not tilt the cameras up or down")
        return 1.0 if up[1] > up[0] else -1.0

    # ---------- leg ----------
    def leg_angles(self, j, j3: float) -> dict[str, float]:
        q = dict(zip(LEG_JOINTS, map(float, j)))
        q[REDUNDANT_JOINT] = float(j3)
        return q

    def tip_position(self, j, j3: float = 0.0) -> np.ndarray:
        """Forward kinematics: tip marker position in base_link [m] for j = (j0, j1, j2) [rad]."""
        return self.leg.forward(self.leg_angles(j, j3))[:3, 3].copy()

    def tip_jacobian(self, j, j3: float = 0.0) -> np.ndarray:
        return self.leg.position_jacobian(self.leg_angles(j, j3), LEG_JOINTS)

    def within_limits(self, j, tol: float = 1e-9) -> bool:
        j = np.asarray(j)
        return bool(np.all(j >= self.leg_limits[:, 0] - tol) and np.all(j <= self.leg_limits[:, 1] + tol))

    def inverse_kinematics(self, p, j3: float = 0.0, seed=None, tol: float = 1e-10,
                           max_iter: int = 40) -> np.ndarray:
        """j0..j2 that put the tip at p (base_link, m) with the redundant joint at j3.

        Damped Newton on the URDF forward kinematics from `seed` (default: the middle of the
        joint limits), then from a few more seeds if that does not land within the limits.
        Raises WorkspaceError when no solution within the joint limits is found."""
        p = np.asarray(p, dtype=float)
        mid = self.leg_limits.mean(axis=1)
        seeds = [np.asarray(seed, dtype=float)] if seed is not None else []
        seeds += [mid, mid + [0.3, 0.3, 0.5], mid - [0.3, 0.3, 0.5]]
        best = None
        for s in seeds:
            j = s.copy()
            for _ in range(max_iter):
                tip, J = self.leg.position_and_jacobian(self.leg_angles(j, j3), LEG_JOINTS)
                err = p - tip
                if err @ err < tol * tol:
                    break
                step = np.linalg.solve(J.T @ J + 1e-6 * np.eye(3), J.T @ err)
                norm = np.linalg.norm(step)
                if norm < 1e-12:
                    break  # stalled at the boundary of the reachable set
                if norm > 0.5:
                    step *= 0.5 / norm
                j = j + step
            err = np.linalg.norm(p - self.tip_position(j, j3))
            if err < 1e-7:
                j = (j + np.pi) % (2 * np.pi) - np.pi
                if self.within_limits(j):
                    return j
                best = best if best is not None else j
        where = "outside the joint limits" if best is not None else "out of reach"
        raise WorkspaceError(
            f"tip position {np.round(p, 4).tolist()} m with j3 = {np.degrees(j3):.1f} deg is {where}")

    # ---------- region of Table 2 ----------
    def spherical_to_cartesian(self, r: float, phi: float, psi: float) -> np.ndarray:
        """Tip position (base_link) of spherical coordinates about the hip centre.

        r [m] distance from the hip centre; psi [rad] angle from the downward vertical (-z),
        so 90 deg is horizontal; phi [rad] azimuth in the horizontal plane from -y (the leg's
        lateral side) toward +x, so 90 deg is straight ahead. See docs/model.md."""
        d = np.array([np.sin(psi) * np.sin(phi), -np.sin(psi) * np.cos(phi), -np.cos(psi)])
        return self.hip_center + r * d

    # ---------- cameras ----------
    def camera_angles(self, alpha_L: float, alpha_R: float, alpha_D: float,
                      neck=(0.0, 0.0)) -> dict[str, float]:
        """Joint positions (names -> rad) of the camera angles of eq. 1 [rad] (alpha_D positive
        up) and the neck angles (n1, n2) [rad]."""
        q = dict(zip(CAMERA_JOINTS, (alpha_L, alpha_R, self.tilt_sign * alpha_D)))
        q.update(zip(NECK_JOINTS, neck))
        return q

    def angles_from_joints(self, q: dict[str, float]) -> np.ndarray:
        """(alpha_L, alpha_R, alpha_D) [rad] of eq. 1 from the camera joints' positions (names
        -> rad): the inverse of camera_angles."""
        aL, aR, t = (float(q[n]) for n in CAMERA_JOINTS)
        return np.array([aL, aR, self.tilt_sign * t])

    def camera_pose(self, side: str, q: dict[str, float]) -> np.ndarray:
        """base_link -> <side>_camera_optical_frame for the joint angles q (names -> rad)."""
        return self.cameras[side].forward(q)

    def fixation_angles(self, p, neck=(0.0, 0.0), tol: float = 1e-24) -> np.ndarray:
        """Camera angles (alpha_L, alpha_R, alpha_D) [rad] whose optical axes both pass
        through p (base_link): the fixation point of eq. 1 (alpha_D < 0 for a point below the
        cameras). Gauss-Newton on the normalised
        image coordinates of p in both cameras, all geometry from the URDF, until their sum of
        squares is below tol (1e-24: 1e-12 of the image plane, 1e-10 px)."""
        p = np.append(np.asarray(p, dtype=float), 1.0)
        a = np.zeros(3)

        def residual(a):
            q = self.camera_angles(*a, neck=neck)
            out = []
            for side in ("left", "right"):
                pc = np.linalg.inv(self.camera_pose(side, q)) @ p
                if pc[2] <= 0:
                    raise WorkspaceError(f"point {np.round(p[:3], 4).tolist()} is behind the {side} camera")
                out += [pc[0] / pc[2], pc[1] / pc[2]]
            return np.array(out)

        for _ in range(50):
            r = residual(a)
            if r @ r < tol:
                break
            h = 1e-7
            J = np.column_stack([(residual(a + h * e) - r) / h for e in np.eye(3)])
            a = a - np.linalg.lstsq(J, r, rcond=None)[0]
        if residual(a) @ residual(a) > 1e-10:
            raise WorkspaceError(f"cannot fixate {np.round(p[:3], 4).tolist()}: "
                                 "the camera geometry has no common fixation")
        return a
