"""The robot in PyBullet physics: velocity-controlled leg joints, position-held head joints."""
from __future__ import annotations

import numpy as np
import pybullet as pb


class RobotPhysics:
    """One PyBullet DIRECT client with the URDF robot on a fixed base.

    Joints named in `velocity_joints` follow velocity commands (motor force from the URDF's
    effort limit); every other movable joint holds the position it was set to; drive() moves a
    joint from one group to the other. A link the
    URDF gives no <inertial> (the tip marker, the optical frames) is a frame, as ROS tools
    take it: PyBullet would give it 1 kg and 1 kg m^2, here it gets FRAME_MASS."""

    FRAME_MASS = 1e-6       # [kg], with an inertia of FRAME_MASS * (1 mm)^2 about each axis

    def __init__(self, urdf_path: str, time_step: float, velocity_joints, gravity: float = -9.81,
                 massless_links=()):
        self.client = pb.connect(pb.DIRECT)
        pb.setTimeStep(time_step, physicsClientId=self.client)
        pb.setGravity(0, 0, gravity, physicsClientId=self.client)
        self.body = pb.loadURDF(str(urdf_path), useFixedBase=True,
                                flags=pb.URDF_USE_INERTIA_FROM_FILE, physicsClientId=self.client)
        self.index: dict[str, int] = {}
        self.max_force: dict[str, float] = {}
        for i in range(pb.getNumJoints(self.body, physicsClientId=self.client)):
            info = pb.getJointInfo(self.body, i, physicsClientId=self.client)
            if info[2] == pb.JOINT_REVOLUTE:
                name = info[1].decode()
                self.index[name] = i
                self.max_force[name] = float(info[10])
            if info[12].decode() in massless_links:
                pb.changeDynamics(self.body, i, mass=self.FRAME_MASS,
                                  localInertiaDiagonal=[self.FRAME_MASS * 1e-6] * 3,
                                  physicsClientId=self.client)
        self.velocity_joints = list(velocity_joints)
        self.held: dict[str, float] = {}
        self.time_step = time_step

    def drive(self, joint: str, velocity_driven: bool) -> None:
        """Switch `joint` between following velocity commands (appended to velocity_joints: the
        next step's velocities give its command after the others') and holding a position (the
        one it has now, until reset sets another). No change when it already is so."""
        if velocity_driven and joint not in self.velocity_joints:
            self.velocity_joints.append(joint)
            self.held.pop(joint, None)
        elif not velocity_driven and joint in self.velocity_joints:
            self.velocity_joints.remove(joint)
            self.held[joint] = pb.getJointState(self.body, self.index[joint], physicsClientId=self.client)[0]

    def hold_at(self, joint: str, q: float) -> None:
        """Move the position a held joint holds to q [rad] (a position-driven joint: the
        cameras under active gaze). ValueError for a joint that is velocity-driven."""
        if joint in self.velocity_joints:
            raise ValueError(f"{joint} is velocity-driven, it holds no position")
        self.held[joint] = float(q)

    def held_position(self, joint: str) -> float:
        """The position [rad] a held joint is driven to."""
        return self.held[joint]

    @property
    def joint_names(self) -> list[str]:
        return list(self.index)

    def reset(self, positions: dict[str, float]) -> None:
        for name, q in positions.items():
            pb.resetJointState(self.body, self.index[name], q, 0.0, physicsClientId=self.client)
            if name not in self.velocity_joints:
                self.held[name] = q
        for name in self.index:
            if name not in self.velocity_joints:
                self.held.setdefault(name, 0.0)

    def step(self, velocities) -> None:
        """One physics step with the leg joints commanded at `velocities` [rad/s]."""
        cl = self.client
        for name, v in zip(self.velocity_joints, velocities):
            pb.setJointMotorControl2(self.body, self.index[name], pb.VELOCITY_CONTROL,
                                     targetVelocity=float(v), force=self.max_force[name],
                                     physicsClientId=cl)
        for name, q in self.held.items():
            pb.setJointMotorControl2(self.body, self.index[name], pb.POSITION_CONTROL,
                                     targetPosition=q, force=self.max_force[name], physicsClientId=cl)
        pb.stepSimulation(physicsClientId=cl)

    def positions(self) -> dict[str, float]:
        states = pb.getJointStates(self.body, list(self.index.values()), physicsClientId=self.client)
        return {name: s[0] for name, s in zip(self.index, states)}

    def velocities(self) -> dict[str, float]:
        states = pb.getJointStates(self.body, list(self.index.values()), physicsClientId=self.client)
        return {name: s[1] for name, s in zip(self.index, states)}

    def close(self) -> None:
        if pb.isConnected(self.client):
            pb.disconnect(self.client)


def vector(d: dict[str, float], names) -> np.ndarray:
    return np.array([d[n] for n in names])
