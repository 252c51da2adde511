"""What the stereo tracker (core.stereo_tracking.StereoTracker.track) takes from a frame's joint
states and CameraInfo besides its images: the tip's prior, the target's reach check and the
epipolar rows. blob_tracker and `lvs bench tracking` both build them here, so that a bench pose
is tracked with the node's very inputs. No ROS import.

A frame's eyes are ((EyesAt or None, why), (EyesAt or None, why)): the joint state at each
image's own stamp (core.tip_prior.frame_eyes; one EyesAt for both images when they share it),
or why there is none. K: each eye's Intrinsics, or None with `missing` saying why.
"""
from __future__ import annotations

import dataclasses

from . import reach, tip_prior


@dataclasses.dataclass(frozen=True)
class Inputs:
    """StereoTracker.track's priors, reach and rows of one frame (None: off or not to be had),
    and why each of them is not to be had ('' when it is, or is off)."""
    priors: dict | None
    reach: dict | None
    rows: object
    no_prior: str = ""
    no_reach: str = ""
    no_rows: str = ""


@dataclasses.dataclass(frozen=True)
class FrameInputs:
    """The rules that read the frame's cameras: the tip prior within prior_radius [px] (0: off)
    of where the joint angles put the marker of marker_radius [m]; the reach check of
    leg_reach (None: off) with margin [m] for the target of kind target_kind; the epipolar
    rows (epipolar)."""
    prior_radius: float = 0.0
    marker_radius: float = 0.0
    leg_reach: reach.LegReach | None = None
    reach_margin: float = 0.0
    target_kind: str = "ring"
    epipolar: bool = False

    def of(self, eyes, K, missing: str = "") -> Inputs:
        """The frame's Inputs (module doc: eyes, K, missing)."""
        priors, no_prior = self.priors(eyes, K, missing)
        cameras = self.cameras(eyes, K, missing) if self.leg_reach is not None or self.epipolar else None
        checks, no_reach = self.reach_checks(cameras)
        rows, no_rows = self.stereo_rows(cameras)
        return Inputs(priors, checks, rows, no_prior, no_reach, no_rows)

    def priors(self, eyes, K, missing: str = "") -> tuple[dict | None, str]:
        """(track's priors, '') from each eye's point at its own joint state (both images of one
        joint state projected once), or (None, why there is none); (None, '') when off."""
        if self.prior_radius <= 0:
            return None, ""
        if K is None:
            return None, missing
        points, sizes, done = [], [], {}
        for i, (at, why) in enumerate(eyes):
            if at is None:
                return None, why
            if id(at) not in done:
                both, why = at.image_points(*K)
                done[id(at)] = (both, why, None if both is None else at.image_radii(*K, self.marker_radius))
            both, why, radii = done[id(at)]
            if both is None:
                return None, why
            points.append(both[i])
            sizes.append(radii[i])
        return {"tip": (tuple(points), self.prior_radius, tuple(sizes))}, ""

    @staticmethod
    def cameras(eyes, K, missing: str = "") -> tuple:
        """((T_L, T_R), (K_L, K_R), '') of the frame's eyes: each eye's pose at its own joint
        state, or (None, None, why there are none)."""
        why = missing if K is None else next((why for at, why in eyes if at is None), "")
        if why:
            return None, None, why
        return tuple(at.poses[i] for i, (at, _) in enumerate(eyes)), tuple(K), ""

    def reach_checks(self, cameras) -> tuple[dict | None, str]:
        """(track's reach, '') of the frame's cameras (cameras()), or (a check that refuses
        every target candidate, why there is none: a target the servo cannot check is none to
        move to); (None, '') when off."""
        if self.leg_reach is None:
            return None, ""
        poses, K, why = cameras
        if why:
            return {"target": lambda uv, w=f"no reach check: {why}": w}, why
        return {"target": reach.reach_check(self.leg_reach, poses, K, self.reach_margin, self.target_kind)}, ""

    def stereo_rows(self, cameras) -> tuple:
        """(track's rows, ''): the epipolar distance of the frame's cameras (cameras();
        core.reach.epipolar_distance); (None, why) without them (the rows' difference then);
        (None, '') when off."""
        if not self.epipolar:
            return None, ""
        poses, K, why = cameras
        if why:
            return None, why
        return (lambda uv: reach.epipolar_distance(poses, K, uv)), ""


def one_state(eyes: tip_prior.EyesAt) -> tuple:
    """The eyes of a frame whose two images share one joint state (a rendered pose)."""
    return ((eyes, ""), (eyes, ""))
