"""The loop delay study of docs/control.md: one start/target pair run with 0..N frames between
an image and the action of its command, in the in-process model and in the lockstep graph
(hoap1_bridge pybullet.lockstep_delay_frames), side by side.

    python -m lvs_ros.experiments.delay --out docs/figures/control_delay.png [--graph-delays 1 3 5]
"""
from __future__ import annotations

import argparse
import json
import math
import pathlib
import sys

import numpy as np

from ..core import baselines, simulate
from ..core.kinematics import LegEyeModel
from ..core.lvs_table import load_table
from ..core.urdf_model import load_robot, share_dir
from . import plotting
from .graph_session import GraphSession
from .scenarios import custom_run


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m lvs_ros.experiments.delay", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--j3", type=float, default=45.0)
    ap.add_argument("--start", type=float, nargs=3, default=(5.0, 35.0, 75.0), help="[deg]")
    ap.add_argument("--target", type=float, nargs=3, default=(-8.0, 48.0, 92.0),
                    help="where the tip would be at these joints [deg]")
    ap.add_argument("--model-delays", type=int, nargs="+", default=list(range(7)))
    ap.add_argument("--graph-delays", type=int, nargs="*", default=[1, 3, 5])
    ap.add_argument("--seconds", type=float, default=10.0)
    ap.add_argument("--out", default="out/delay/control_delay.png")
    ap.add_argument("--log-dir", default="out/delay/logs")
    args = ap.parse_args(argv)
    model = LegEyeModel(load_robot("hoap1"))
    table = load_table(share_dir() / "config" / "hoap1_lvs_table.yaml", model.robot.sha256)
    law = baselines.controller("lvs", model, table)
    spec = custom_run(model, args.j3, args.start, args.target)
    target = np.asarray(spec.target_xyz)
    rows, curves = [], {}
    for d in args.model_delays:
        r = simulate.simulate(model, law, np.asarray(spec.start), spec.j3, target, record=True,
                              config=simulate.SimConfig(delay_frames=d, time_limit=args.seconds,
                                                        converge_hold=args.seconds))
        t = r.trajectory["t"]
        curves[("model", d)] = (t, r.trajectory["error_px"])
        rows.append(("model", d, _settle(t, r.trajectory["error_px"])))
    for d in args.graph_delays:
        with GraphSession(pathlib.Path(args.log_dir) / f"d{d}",
                          overrides={"hoap1_bridge": {"pybullet.lockstep_delay_frames": d}}) as session:
            g = session.run(spec, model, seconds=args.seconds, hold=args.seconds)
        tr = np.array(g.image_errors)
        curves[("graph", d)] = (tr[:, 0], tr[:, 1])
        rows.append(("graph", d, g.time_to_converge_s))
    print("loop | delay [frames] | time to 0.5 px held 0.3 s [s]")
    for loop, d, ttc in rows:
        print(f"{loop} | {d} | {'-' if ttc is None else f'{ttc:.2f}'}")
    _plot(curves, pathlib.Path(args.out), spec)
    pathlib.Path(args.out).with_suffix(".json").write_text(json.dumps(
        [{"loop": lp, "delay_frames": d, "time_to_converge_s": ttc} for lp, d, ttc in rows], indent=1))
    print(f"wrote {args.out}")
    return 0


def _settle(t, error_px, px: float = 0.5, hold: float = 0.3):
    """When the image error went below px and stayed there for hold [s] (None: never)."""
    below = None
    for ti, e in zip(t, error_px):
        if e < px:
            below = ti if below is None else below
            if ti - below >= hold - 1e-9:
                return float(below)
        else:
            below = None
    return None


def _plot(curves: dict, path: pathlib.Path, spec) -> None:
    plt = plotting.pyplot()
    fig, ax = plt.subplots(figsize=(8, 4.5))
    colours = plt.cm.viridis(np.linspace(0, 0.9, 1 + max(d for _, d in curves)))
    for (loop, d), (t, e) in sorted(curves.items()):
        ax.plot(t, e, "-" if loop == "model" else "o", color=colours[d], ms=2.5,
                label=f"{loop}, {d} frame{'s' if d != 1 else ''} of delay")
    ax.set_yscale("log")
    ax.set_ylim(0.01, 200.0)
    ax.axhline(0.5, color="grey", lw=0.8, ls="--")
    ax.set_xlabel("t [s] (simulated)")
    ax.set_ylabel("image error, max of both images [px]\n(model: exact projection; graph: tracked)")
    ax.set_title(f"LVS, gain 4 1/s at 30 Hz, j3 = {math.degrees(spec.j3):.0f} deg: the loop delay "
                 f"(lines: in-process model, dots: node graph in lockstep)", fontsize=9)
    ax.legend(fontsize=7, ncol=2)
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    plotting.save(fig, path, dpi=90)


if __name__ == "__main__":
    sys.exit(main())
