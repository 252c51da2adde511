"""`lvs calibrate`: stereo calibration from chessboard views -> OUT/left.yaml, OUT/right.yaml
(camera_calibration_parsers YAML, stereo_camera's left/right_camera_info_url) and a report
(OUT/report.md and report.json: RMS reprojection error, per-view errors; OUT/coverage.png).

  lvs calibrate --left DIR_OR_VIDEO --right DIR_OR_VIDEO --board 9x6 --square 0.025 --out OUT
  lvs calibrate --bag BAG --board 9x6 --square 0.025 --out OUT
  lvs calibrate --live --views 30 --board 9x6 --square 0.025 --out OUT   (the running stereo_camera)
  lvs calibrate --sim --distortion K1,K2,P1,P2,K3 --views N --out OUT

--board counts INNER corners (a board of 10 x 7 squares has 9 x 6). --sim renders the board
at N sampled poses in front of the robot's eye cameras (the pinhole of --width, --height,
--vertical-fov, as stereo_camera's parameters) through the lens distortion given, calibrates
from the rendered views and reports the errors against that truth."""
from __future__ import annotations

import argparse
import logging
import math
import pathlib
import sys

from .cameras import coefficients
from .main import standalone

log = logging.getLogger(__name__)


def add_arguments(ap: argparse.ArgumentParser) -> None:
    ap.description, ap.formatter_class = __doc__, argparse.RawDescriptionHelpFormatter
    src = ap.add_mutually_exclusive_group(required=True)
    src.add_argument("--left", help="left images: a folder (paired with --right by sorted name) or a video file")
    src.add_argument("--bag", help="a bag with both image topics (lvs record, rosbag2 MCAP)")
    src.add_argument("--live", action="store_true", help="the live stereo image topics")
    src.add_argument("--sim", action="store_true", help="a board rendered in the simulation")
    ap.add_argument("--right", help="right images: a folder or a video file, as --left")
    ap.add_argument("--board", default="9x6", help="inner corners COLSxROWS (default 9x6)")
    ap.add_argument("--square", type=float, default=0.015, help="square size [m] (default 0.015)")
    ap.add_argument("--out", required=True, help="output directory")
    ap.add_argument("--views", type=int, default=30, help="--live, --sim: views to take")
    ap.add_argument("--every", type=int, default=1, help="videos, bags: every N-th frame / pair")
    ap.add_argument("--topics", nargs=2, metavar=("LEFT", "RIGHT"),
                    default=["stereo/left/image_raw", "stereo/right/image_raw"], help="--bag, --live: image topics")
    ap.add_argument("--max-pair-skew", type=float, default=0.0,
                    help="--bag, --live: pair images whose stamps are at most this far apart [s]")
    ap.add_argument("--interval", type=float, default=1.0, help="--live: at most a view every this many s")
    ap.add_argument("--timeout", type=float, default=300.0, help="--live: give up after [s]")
    ap.add_argument("--distortion", type=coefficients, default=(0.0,) * 5, metavar="K1,K2,P1,P2,K3",
                    help="--sim: the lenses' distortion (10 values: left, then right)")
    ap.add_argument("--robot", default="hoap1", help="--sim: URDF preset of the cameras")
    ap.add_argument("--width", type=int, default=640, help="--sim: image width [px]")
    ap.add_argument("--height", type=int, default=480, help="--sim: image height [px]")
    ap.add_argument("--vertical-fov", type=float, default=1.0, help="--sim: [rad]")
    ap.add_argument("--supersample", type=int, default=2, help="--sim: rendered this many times finer, then averaged")
    ap.add_argument("--seed", type=int, default=0, help="--sim: seed of the board poses")


def run(args) -> int:
    from ..experiments import calibrate as cal
    ap = args.parser
    try:
        board = cal.Board.parse(args.board, args.square)
    except ValueError as exc:
        ap.error(str(exc))
    if args.views < 3 or args.every < 1:
        ap.error("--views must be at least 3 and --every at least 1")
    extra = {"source": " ".join(args.argv), "board": [board.cols, board.rows],
             "square_m": board.square}
    if args.left:
        if not args.right:
            ap.error("--left needs --right")
        left, right = pathlib.Path(args.left), pathlib.Path(args.right)
        pairs = cal.folder_pairs(left, right) if left.is_dir() else cal.video_pairs(left, right, args.every)
    elif args.bag:
        pairs = cal.bag_pairs(args.bag, *args.topics, every=args.every, max_skew=args.max_pair_skew)
    elif args.live:
        pairs = cal.live_pairs(args.views, board, args.interval, args.timeout, args.max_pair_skew, args.topics)
    else:
        from ..core.calibration import parse_distortion
        from ..core.camera import Intrinsics
        if not 0 < args.vertical_fov < math.pi or args.width < 16 or args.height < 16 or args.supersample < 1:
            ap.error("--sim needs 0 < --vertical-fov < pi, images of at least 16x16 px and --supersample >= 1")
        K = Intrinsics.from_vertical_fov(args.width, args.height, args.vertical_fov)
        distortion = parse_distortion(args.distortion)
        pairs = cal.sim_pairs(args.robot, K, distortion, board, args.views, args.seed, args.supersample)
    def progress(name, ok):
        log.info(f"  {name}: {'board in both' if ok else 'skipped'}")
    try:
        result = cal.calibrate(pairs, board, progress=progress)
    except (ValueError, RuntimeError) as exc:
        log.error(f"lvs calibrate: {exc}")
        return 1
    if args.sim:
        extra["truth"] = cal.truth_errors(result, K, distortion)
        extra["true_K"] = K.k
        extra["true_D"] = distortion
    report = cal.write(args.out, result, extra)
    print(f"{result.views} views ({len(result.skipped)} skipped): RMS left {report['rms_px']['left']:.3f} px, "
          f"right {report['rms_px']['right']:.3f} px, stereo {report['stereo_rms_px']:.3f} px")
    for side, err in extra.get("truth", {}).items():
        print(f"  {side}: K within {err['K_max_rel'] * 100:.3f} %, D within {err['D_max_abs']:.4f} of the truth")
    log.info(f"wrote {args.out}/left.yaml, right.yaml, report.md, report.json, coverage.png")
    return 0



def main(argv=None) -> int:
    return standalone(add_arguments, run, "lvs calibrate", argv)


if __name__ == "__main__":
    sys.exit(main())
