"""Scratch: replay a bag's stereo frames through StereoTracker (target only) offline, against the
truth; MAXJUMP > 0 turns on target_max_jump (if the module has it). Also counts, per
frame, the red groups of a ring's size that failed the ring's shape test (near misses)."""
import sys, math, importlib, numpy as np, cv2, dataclasses
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import Image, JointState, CameraInfo
from lvs_ros.bag.reader import BagReader
from lvs_ros.core import stereo_tracking as st, tracking, tip_prior
from lvs_ros.core.tracking import HsvRange
from lvs_ros.core.camera import Intrinsics
from lvs_ros.core.kinematics import LegEyeModel
from lvs_ros.core.urdf_model import load_robot
bag, target, maxjump = sys.argv[1], np.array([float(x) for x in sys.argv[2].split(",")]), float(sys.argv[3])
print(st.__file__)
model = LegEyeModel(load_robot("hoap1"))
imgs = {"left": [], "right": []}; js = []; info = {}
for m in BagReader(bag).messages():
    if m.topic.endswith("image_raw"):
        imgs["left" if "left" in m.topic else "right"].append(deserialize_message(m.data, Image))
    elif m.topic == "/joint_states":
        js.append(deserialize_message(m.data, JointState))
    elif m.topic.endswith("camera_info"):
        info["left" if "left" in m.topic else "right"] = deserialize_message(m.data, CameraInfo)
K = {s: Intrinsics.from_k(i.width, i.height, i.k, tuple(i.d), i.distortion_model or "plumb_bob") for s, i in info.items()}
stamp = lambda h: h.stamp.sec + h.stamp.nanosec * 1e-9
right = {stamp(m.header): m for m in imgs["right"]}
rng = (HsvRange((176, 200, 80), (4, 255, 255)),)
kw = {"target_max_jump": maxjump} if maxjump > 0 else {}
cfg = st.StereoTrackerConfig(min_area=6.0, **kw)
tr = st.StereoTracker({"target": (rng, "ring")}, cfg)
def arr(im):
    return np.frombuffer(bytes(im.data), np.uint8).reshape(im.height, im.width, -1)[:, :, :3]
def near_misses(im):
    hsv = tracking.to_hsv(im, "rgb8"); mask = tracking.threshold(hsv, rng); W = im.shape[1]
    grown = cv2.dilate(mask, np.ones((2 * cfg.ring_join + 1,) * 2, np.uint8))
    n, labels, stats, _ = cv2.connectedComponentsWithStats(grown, connectivity=8)
    out = []
    for k in range(1, n):
        x, y, w, h, area = stats[k]
        if area < cfg.min_area or not st.sized((x, y, w - 2 * cfg.ring_join, h - 2 * cfg.ring_join), W, cfg.ring_radius):
            continue
        sub = mask[y:y + h, x:x + w] & (labels[y:y + h, x:x + w] == k).view(np.uint8) * 255
        import inspect
        args = (sub, (x, y), cfg, W) + ((im, (x, y)) if 'image' in inspect.signature(st._ring_candidate).parameters else ())
        if st._ring_candidate(*args) is None:
            out.append((int(x), int(y), int(w), int(h)))
    return out
def mid(q, a, b):
    from lvs_ros.core.calibration import undistort_points
    rays = []
    for side, uv in (("left", a), ("right", b)):
        T = model.camera_pose(side, q); k = K[side]
        x, y = undistort_points(np.array([uv]), k)[0]
        d = T[:3, :3] @ np.array([(x - k.cx) / k.fx, (y - k.cy) / k.fy, 1.0]); rays.append((T[:3, 3], d / np.linalg.norm(d)))
    (o1, d1), (o2, d2) = rays; w = o1 - o2; bb, d, e = d1 @ d2, d1 @ w, d2 @ w; den = 1 - bb * bb
    s_, t_ = (bb * e - d) / den, (e - bb * d) / den
    return 0.5 * ((o1 + s_ * d1) + (o2 + t_ * d2))
jt = [stamp(m.header) for m in js]
wrong = lost = right_n = 0
for L in imgs["left"]:
    t = stamp(L.header); R = right.get(t)
    if R is None: continue
    i = max(k for k in range(len(jt)) if jt[k] <= t + 1e-6) if any(x <= t + 1e-6 for x in jt) else 0
    q = dict(zip(js[i].name, js[i].position))
    truth = [tip_prior.project_distorted(model.camera_pose(s, q), K[s], target) for s in ("left", "right")]
    startup = tr.last["target"] is None
    f = tr.track(arr(L), arr(R))["target"]
    if f.found:
        e = [math.hypot(b.u - p[0], b.v - p[1]) for b, p in zip((f.left, f.right), truth)]
        tag = "RIGHT" if max(e) < 5 else "WRONG"
        P = mid(q, (f.left.u, f.left.v), (f.right.u, f.right.v))
        try:
            jj = model.inverse_kinematics(P, q.get('j3_knee_pitch2', 0.0) if False else 0.0); reach = 'reachable' if model.within_limits(jj) else 'IK outside limits'
        except Exception as ex:
            reach = 'OUT OF REACH'
        tag += f" 3-D {np.round(P,4).tolist()} {1000*np.linalg.norm(P-target):.0f} mm from target, {reach};"
        wrong += tag.startswith("WRONG"); right_n += tag.startswith("RIGHT")
        s = f"{tag} ({f.left.u:.1f},{f.left.v:.1f}) ({f.right.u:.1f},{f.right.v:.1f}) err {e[0]:.1f} {e[1]:.1f} px conf {f.confidence[0]:.2f}"
    else:
        lost += 1; s = f"lost: {f.detail}"
    nm = (near_misses(arr(L)), near_misses(arr(R))) if startup else ""
    print(f"{t:.3f} {'startup' if startup else 'tracked'} {s} {('near misses L R: ' + str(nm)) if startup else ''}")
print(f"frames: {wrong + lost + right_n}, target right {right_n}, WRONG {wrong}, lost {lost}")
