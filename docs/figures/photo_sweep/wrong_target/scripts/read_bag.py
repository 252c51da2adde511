"""Scratch: frame-by-frame reading of a demo bag against the truth."""
import sys, math, bisect
import numpy as np
from rclpy.serialization import deserialize_message
import importlib
def get_message(t):
    pkg, _, name = t.split('/')
    return getattr(importlib.import_module(pkg + '.msg'), name)
from lvs_ros.bag.reader import BagReader
from lvs_ros.core.camera import Intrinsics
from lvs_ros.core.kinematics import LegEyeModel
from lvs_ros.core.urdf_model import load_robot
from lvs_ros.core import tip_prior

bag, target = sys.argv[1], np.array([float(x) for x in sys.argv[2].split(",")])
model = LegEyeModel(load_robot("hoap1"))
msgs = {}
for m in BagReader(bag).messages():
    msgs.setdefault(m.topic, []).append(deserialize_message(m.data, get_message(m.type)))
st = lambda h: h.stamp.sec + h.stamp.nanosec * 1e-9
js = sorted(msgs["/joint_states"], key=lambda m: st(m.header)); jst = [st(m.header) for m in js]
info = {s: msgs[f"/stereo/{s}/camera_info"][-1] for s in ("left", "right")}
K = {s: Intrinsics.from_k(i.width, i.height, i.k, tuple(i.d), i.distortion_model or "plumb_bob") for s, i in info.items()}
status = {round(st(m.header), 4): m for m in msgs["/lvs/servo_status"]}
tips = sorted(msgs["/lvs/sim/tip_position"], key=lambda m: st(m.header)); tipt = [st(m.header) for m in tips]
stnames = None
def q_at(t):
    i = bisect.bisect_right(jst, t + 1e-6) - 1
    m = js[max(i, 0)]
    return dict(zip(m.name, m.position)), jst[max(i, 0)]
print("t     | tip found L R  uL uR vL vR  | true tip uL uR vL vR | err tip L R | target found | tgt uL uR vL vR | true tgt | err tgt L R | conf tip tgt | details | servo | 3-D err")
for f in sorted(msgs["/lvs/features"], key=lambda m: st(m.header)):
    t = st(f.header)
    q, tq = q_at(t)
    (tl, tr), _ = tip_prior.tip_image_points(model, q, K["left"], K["right"])
    gl = tip_prior.project_distorted(model.camera_pose("left", q), K["left"], target)
    gr = tip_prior.project_distorted(model.camera_pose("right", q), K["right"], target)
    et = [math.hypot(f.tip[0]-tl[0], f.tip[2]-tl[1]), math.hypot(f.tip[1]-tr[0], f.tip[3]-tr[1])]
    eg = [math.hypot(f.target[0]-gl[0], f.target[2]-gl[1]), math.hypot(f.target[1]-gr[0], f.target[3]-gr[1])]
    i = bisect.bisect_right(tipt, t + 1e-6) - 1
    tip3 = tips[max(i,0)].point; e3 = 1000*np.linalg.norm(np.array([tip3.x, tip3.y, tip3.z]) - target)
    s = min(status.items(), key=lambda kv: abs(kv[0]-t))[1] if status else None
    sstate = f"{s.state}" if s else "-"
    fmt = lambda v: " ".join(f"{x:6.1f}" for x in v)
    print(f"{t:5.3f} dq={t-tq:+.3f} | tip {int(f.tip_found[0])}{int(f.tip_found[1])} {fmt(f.tip)} | {fmt([tl[0],tr[0],tl[1],tr[1]])} | {fmt(et)} | tgt {int(f.target_found[0])}{int(f.target_found[1])} {fmt(f.target)} | {fmt([gl[0],gr[0],gl[1],gr[1]])} | {fmt(eg)} | c {f.tip_confidence[0]:.2f},{f.tip_confidence[1]:.2f} {f.target_confidence[0]:.2f},{f.target_confidence[1]:.2f} | a {f.tip_area[0]:.0f},{f.tip_area[1]:.0f} {f.target_area[0]:.0f},{f.target_area[1]:.0f} | {f.tip_detail!r} {f.target_detail!r} | {sstate} {getattr(s,'detail','')!r} | {e3:.1f}")
