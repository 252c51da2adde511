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

    # ---------- batches: the same maths on n sets of angles at once ----------
    def frames_batch(self, q: dict, n: int) -> list[np.ndarray]:
        """frames() for n sets of angles: q maps joint names to (n,) arrays [rad] (missing
        angles are 0); returns one (n, 4, 4) base -> child link stack per joint."""
        T = np.broadcast_to(np.eye(4), (n, 4, 4))
        out = []
        for joint in self.joints:
            if joint.movable and joint.name in q:
                T = T @ (joint.origin @ rotation_batch(joint.axis, np.broadcast_to(q[joint.name], (n,))))
            else:
                T = T @ joint.transform(0.0)
            out.append(T)
        return out

    def forward_batch(self, q: dict, n: int) -> np.ndarray:
        """forward() for n sets of angles: (n, 4, 4)."""
        frames = self.frames_batch(q, n)
        return frames[-1] if frames else np.broadcast_to(np.eye(4), (n, 4, 4))

    def position_and_jacobian_batch(self, q: dict, names, n: int) -> tuple[np.ndarray, np.ndarray]:
        """position_and_jacobian() for n sets of angles: tips (n, 3) [m], Jacobians (n, 3, len(names))."""
        frames = self.frames_batch(q, n)
        tip = frames[-1][:, :3, 3]
        index = {j.name: i for i, j in enumerate(self.joints)}
        J = np.zeros((n, 3, len(names)))
        for col, name in enumerate(names):
            i = index[name]
            frame = frames[i]
            axis = frame[:, :3, :3] @ self.joints[i].axis
            J[:, :, col] = np.cross(axis, tip - frame[:, :3, 3])
        return tip.copy(), J


def rotation_batch(axis, angles: np.ndarray) -> np.ndarray:
    """(n, 4, 4) homogeneous rotations about a unit axis by n angles [rad]: Rodrigues' formula
    as urdf_model.axis_angle_matrix, term for term."""
    x, y, z = axis
    c, s = np.cos(angles), np.sin(angles)
    C = 1.0 - c
    T = np.zeros((len(angles), 4, 4))
    T[:, 0, 0], T[:, 0, 1], T[:, 0, 2] = c + x * x * C, x * y * C - z * s, x * z * C + y * s
    T[:, 1, 0], T[:, 1, 1], T[:, 1, 2] = y * x * C + z * s, c + y * y * C, y * z * C - x * s
    T[:, 2, 0], T[:, 2, 1], T[:, 2, 2] = z * x * C - y * s, z * y * C + x * s, c + z * z * C
    T[:, 3, 3] = 1.0
    return T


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

    def leg_angles_batch(self, j: np.ndarray, j3: np.ndarray) -> dict[str, np.ndarray]:
        """leg_angles for n rows: j (n, 3), j3 (n,) [rad] -> names -> (n,) arrays."""
        q = {name: j[:, k] for k, name in enumerate(LEG_JOINTS)}
        q[REDUNDANT_JOINT] = np.broadcast_to(np.asarray(j3, dtype=float), (len(j),))
        return q

    def tip_positions(self, j, j3=0.0) -> np.ndarray:
        """tip_position for n rows: j (n, 3) [rad], j3 scalar or (n,) [rad] -> (n, 3) [m]."""
        j = np.atleast_2d(np.asarray(j, dtype=float))
        return self.leg.forward_batch(self.leg_angles_batch(j, j3), len(j))[:, :3, 3].copy()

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

    def inverse_kinematics_batch(self, P, j3, seeds=None, tol: float = 1e-10,
                                 max_iter: int = 40) -> tuple[np.ndarray, np.ndarray]:
        """inverse_kinematics for n tip positions at once: P (n, 3) [m] in base_link, j3 scalar
        or (n,) [rad], seeds (n, 3) [rad] with NaN rows for "no seed" (default: none).

        Row by row the same algorithm: damped Newton from the row's seed, then from the same
        fallback seeds, each row stopping on its own tests. Returns (j (n, 3) [rad], ok (n,)):
        where ok is False the row has no solution within the joint limits (j is NaN there),
        where inverse_kinematics would raise WorkspaceError."""
        P = np.atleast_2d(np.asarray(P, dtype=float))
        n = len(P)
        j3 = np.broadcast_to(np.asarray(j3, dtype=float), (n,))
        mid = self.leg_limits.mean(axis=1)
        stages = [] if seeds is None else [np.asarray(seeds, dtype=float)]
        stages += [np.broadcast_to(s, (n, 3)) for s in (mid, mid + [0.3, 0.3, 0.5], mid - [0.3, 0.3, 0.5])]
        out = np.full((n, 3), np.nan)
        done = np.zeros(n, dtype=bool)
        damping = 1e-6 * np.eye(3)
        lo, hi = self.leg_limits[:, 0] - 1e-9, self.leg_limits[:, 1] + 1e-9
        for S in stages:
            idx = np.nonzero(~done & np.isfinite(S).all(axis=1))[0]
            if not idx.size:
                continue
            j = S[idx].copy()
            active = np.arange(len(idx))
            for _ in range(max_iter):
                if not active.size:
                    break
                rows = idx[active]
                tip, J = self.leg.position_and_jacobian_batch(
                    self.leg_angles_batch(j[active], j3[rows]), LEG_JOINTS, len(active))
                err = P[rows] - tip
                moving = np.einsum("ij,ij->i", err, err) >= tol * tol
                Jt = np.swapaxes(J, 1, 2)
                step = np.linalg.solve(Jt @ J + damping, (Jt @ err[:, :, None]))[:, :, 0]
                norm = np.linalg.norm(step, axis=1)
                moving &= norm >= 1e-12  # stalled at the boundary of the reachable set
                big = moving & (norm > 0.5)
                step[big] *= (0.5 / norm[big])[:, None]
                j[active[moving]] = j[active[moving]] + step[moving]
                active = active[moving]
            err = np.linalg.norm(P[idx] - self.tip_positions(j, j3[idx]), axis=1)
            j = (j + np.pi) % (2 * np.pi) - np.pi
            ok = (err < 1e-7) & np.all((j >= lo) & (j <= hi), axis=1)
            out[idx[ok]] = j[ok]
            done[idx[ok]] = True
        return out, done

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

    def camera_joint_rates(self, d_alpha) -> np.ndarray:
        """Velocities of the CAMERA_JOINTS [rad/s] for rates of eq. 1's (alpha_L, alpha_R,
        alpha_D) [rad/s]: camera_angles is linear, the tilt's sign from the URDF."""
        return np.asarray(d_alpha, dtype=float) * np.array([1.0, 1.0, self.tilt_sign])

    def camera_angle_limits(self) -> tuple[np.ndarray, np.ndarray]:
        """The camera joints' URDF position limits as eq. 1 angles (alpha_L, alpha_R, alpha_D)
        [rad]: (lower, upper), the tilt's pair swapped where its joint turns the eyes down."""
        joints = [self.robot.joint(n) for n in CAMERA_JOINTS]
        ends = np.array([[j.lower for j in joints], [j.upper for j in joints]])
        ends[:, 2] *= self.tilt_sign
        return ends.min(axis=0), ends.max(axis=0)

    def angles_from_joints(self, q: dict[str, float]) -> np.ndarray:
        """(alpha_L, alpha_R, alpha_D) [rad] of eq. 1 from the camera joints' positions (names
        -> rad): the inverse of camera_angles."""
        aL, aR, t = (float(q[n]) for n in CAMERA_JOINTS)
        return np.array([aL, aR, self.tilt_sign * t])

    def camera_poses_batch(self, side: str, angles: np.ndarray, neck=(0.0, 0.0)) -> np.ndarray:
        """base_link -> <side>_camera_optical_frame for n sets of camera angles (alpha_L,
        alpha_R, alpha_D) [rad] of eq. 1 (angles (n, 3)) and one neck pose: (n, 4, 4)."""
        n = len(angles)
        q = dict(zip(CAMERA_JOINTS, (angles[:, 0], angles[:, 1], self.tilt_sign * angles[:, 2])))
        q.update({name: np.full(n, float(v)) for name, v in zip(NECK_JOINTS, neck)})
        return self.cameras[side].forward_batch(q, n)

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

    def fixation_angles_batch(self, P, neck=(0.0, 0.0), tol: float = 1e-24) -> tuple[np.ndarray, np.ndarray]:
        """fixation_angles for n points at once: P (n, 3) [m] in base_link. Row by row the same
        Gauss-Newton (from zero, forward-difference Jacobian, the same stopping tests).
        Returns (angles (n, 3) [rad], ok (n,)): where ok is False the point is behind a camera
        or cannot be fixated (angles NaN there), where fixation_angles would raise."""
        P = np.atleast_2d(np.asarray(P, dtype=float))
        n = len(P)
        Ph = np.hstack([P, np.ones((n, 1))])[:, :, None]
        a = np.zeros((n, 3))
        ok = np.ones(n, dtype=bool)

        def residual(a, rows):
            """Normalised image coordinates (xL, yL, xR, yR) of the rows' points, and which
            rows' points are behind a camera."""
            out, behind = [], np.zeros(len(rows), dtype=bool)
            for side in ("left", "right"):
                pc = (np.linalg.inv(self.camera_poses_batch(side, a, neck)) @ Ph[rows])[:, :, 0]
                behind |= pc[:, 2] <= 0
                out += [pc[:, 0] / pc[:, 2], pc[:, 1] / pc[:, 2]]
            return np.column_stack(out), behind

        active = np.arange(n)
        h = 1e-7
        with np.errstate(divide="ignore", invalid="ignore"):
            for _ in range(50):
                if not active.size:
                    break
                r, behind = residual(a[active], active)
                ok[active[behind]] = False
                going = ~behind & ~(np.einsum("ij,ij->i", r, r) < tol)
                active, r = active[going], r[going]
                if not active.size:
                    break
                cols = []
                for e in np.eye(3):
                    re, be = residual(a[active] + h * e, active)
                    behind = be if not cols else behind | be
                    cols.append((re - r) / h)
                ok[active[behind]] = False
                J = np.stack(cols, axis=2)[~behind]
                active, r = active[~behind], r[~behind]
                a[active] = a[active] - (np.linalg.pinv(J) @ r[:, :, None])[:, :, 0]
            rows = np.nonzero(ok)[0]
            r, behind = residual(a[rows], rows)
            ok[rows[behind | (np.einsum("ij,ij->i", r, r) > 1e-10)]] = False
        a[~ok] = np.nan
        return a, ok
