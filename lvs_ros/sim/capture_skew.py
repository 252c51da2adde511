"""Capture skew of the simulated stereo pair: the right eye takes its frame a fixed time after
the left, and sees the robot as it has moved on by then.

No ROS import. The robot's pose at the right eye's instant is the joint positions of the
joint_states being rendered, extrapolated over the skew with that message's joint velocities
(constant velocity over one skew, a few ms to tens of ms); a joint whose velocity is not known
(no velocities in the message, or not one per joint) stands still. Stamps are integer
nanoseconds, so the right eye's stamp is the left's plus the skew exactly.
"""
from __future__ import annotations

from collections.abc import Iterable, Mapping


class CaptureSkew:
    """The right eye `skew_s` seconds after the left (0: both eyes at once)."""

    def __init__(self, skew_s: float):
        self.skew_ns = int(round(float(skew_s) * 1e9))
        self.velocity: dict[str, float] = {}    # the newest joint velocities [rad/s]

    def __bool__(self) -> bool:
        return self.skew_ns != 0

    @property
    def seconds(self) -> float:
        return self.skew_ns * 1e-9

    def observe(self, names: Iterable[str], velocities: Iterable[float]) -> None:
        """The velocities of a joint_states message (names and velocities as in the message);
        none known unless there is one velocity per name."""
        names, velocities = list(names), [float(x) for x in velocities]
        self.velocity = dict(zip(names, velocities)) if len(velocities) == len(names) else {}

    def right_pose(self, q: Mapping[str, float]) -> dict[str, float]:
        """The joints `q` [rad] extrapolated over the skew with the observed velocities."""
        dt = self.seconds
        return {name: angle + self.velocity.get(name, 0.0) * dt for name, angle in q.items()}

    def right_stamp_ns(self, left_ns: int) -> int:
        """The right eye's stamp [ns] for the left eye's `left_ns`."""
        return int(left_ns) + self.skew_ns
