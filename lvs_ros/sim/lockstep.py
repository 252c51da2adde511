"""Lockstep simulated time: the physics advances one camera period at a time, and only once the
command computed from an earlier frame has come back (or a wait counts as a missed frame).

No ROS import. Times are integer nanoseconds of simulated time, so that the stamps the bridge
puts on a frame come back unchanged in the command that answers it (the whole graph copies
header stamps: image -> features -> binocular state -> command).

With `delay_frames` d, the step from frame n to frame n+1 uses the command that answers frame
n - d: d = 1 (the default) is a command computed from the image of frame k acting during
frame k+1, as the in-process model (core.simulate) and the gain analysis (docs/control.md)
assume, and it lets the pipeline work on frame n while the physics computes frame n+1;
d = 0 runs everything one after the other. Frames before the first (n - d < 0) need no answer.

With `jitter_frames` J > 0 the loop's delay varies: the command answering frame k comes into
effect at frame k + d + j_k, j_k drawn uniformly from 0..J (seeded by jitter_seed, the run and
k, so a run repeats), and each step uses the newest command in effect. The step still waits
only for the answer to frame n - d, so the graph runs at the same pace.

`sources` names more answers each step waits for besides the joint command (the active gaze
node's camera command, "gaze"): the step from frame n waits until every one of them answered
frame n - d, so that what each contributes comes into effect on the same frame in every run.
"""
from __future__ import annotations

import dataclasses
import random


@dataclasses.dataclass
class Lockstep:
    period_ns: int                  # camera period T [ns]
    delay_frames: int = 1           # d
    frame: int = 0                  # n: the frame the physics is at (published)
    start_ns: int = 0               # simulated time of frame 0
    newest_answer_ns: int = -1      # newest frame stamp a command has answered
    missed: int = 0                 # frames stepped without their answer
    jitter_frames: int = 0          # J
    jitter_seed: int = 0
    sources: tuple = ()             # more answers a step waits for (answer_from)

    def __post_init__(self):
        self.newest_from = {name: -1 for name in self.sources}
        if self.period_ns <= 0:
            raise ValueError(f"lockstep period must be > 0 ns, got {self.period_ns}")
        if self.delay_frames < 0:
            raise ValueError(f"lockstep delay_frames must be >= 0, got {self.delay_frames}")
        if self.jitter_frames < 0:
            raise ValueError(f"lockstep jitter_frames must be >= 0, got {self.jitter_frames}")

    def stamp_ns(self, frame: int | None = None) -> int:
        """Simulated time of a frame (default: the current one) [ns]."""
        return self.start_ns + (self.frame if frame is None else frame) * self.period_ns

    def frame_of(self, stamp_ns: int) -> int:
        """The frame index of this run that a stamp [ns] belongs to (negative: before it)."""
        return int(round((stamp_ns - self.start_ns) / self.period_ns))

    def effect_frame(self, stamp_ns: int) -> int:
        """The frame from which the command answering the frame stamped stamp_ns is in
        effect: k + d, plus the jitter j_k (0..J) drawn for it."""
        k = self.frame_of(stamp_ns)
        jitter = 0
        if self.jitter_frames > 0:
            jitter = random.Random(f"{self.jitter_seed}:{self.start_ns}:{k}").randint(0, self.jitter_frames)
        return k + self.delay_frames + jitter

    def awaited_ns(self) -> int | None:
        """The frame stamp whose answer the next step needs; None: no answer is needed."""
        k = self.frame - self.delay_frames
        return None if k < 0 else self.stamp_ns(k)

    def answer(self, stamp_ns: int) -> bool:
        """A command answering the frame stamped stamp_ns came; True if it is the newest."""
        if stamp_ns > self.newest_answer_ns:
            self.newest_answer_ns = stamp_ns
            return True
        return False

    def answer_from(self, source: str, stamp_ns: int) -> bool:
        """An answer of one of `sources` to the frame stamped stamp_ns came; True if it is that
        source's newest. KeyError for a source this lockstep does not wait for."""
        if stamp_ns > self.newest_from[source]:
            self.newest_from[source] = stamp_ns
            return True
        return False

    def ready(self) -> bool:
        """The next step's command (and the answer of every one of `sources`) is here."""
        awaited = self.awaited_ns()
        return awaited is None or (self.newest_answer_ns >= awaited
                                   and all(s >= awaited for s in self.newest_from.values()))

    def advance(self, missed: bool = False) -> int:
        """Step to the next frame; returns its stamp [ns]. missed: its answer never came."""
        self.missed += int(missed)
        self.frame += 1
        return self.stamp_ns()

    def restart(self) -> int:
        """A new run one period after the current frame (a reset of the robot); returns the
        stamp of its frame 0 [ns]. Time never runs backwards, and answers to frames from
        before the reset (still in flight) cannot stand for a frame of the new run; an answer
        stamped later than the new start is forgotten."""
        self.start_ns = self.stamp_ns() + self.period_ns
        self.frame = 0
        # an answer latched from beyond the new start (a command stamped in the future) would
        # stand for every frame of the new run: cleared
        self.newest_answer_ns = min(self.newest_answer_ns, self.start_ns - 1)
        self.newest_from = {k: min(v, self.start_ns - 1) for k, v in self.newest_from.items()}
        return self.start_ns
