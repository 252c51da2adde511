import sys, numpy as np, cv2
from lvs_ros.core import stereo_tracking as st, tracking
from lvs_ros.core.tracking import HsvRange
L = np.load(sys.argv[1] + "_left.npy")[:, :, ::-1].copy(); R = np.load(sys.argv[1] + "_right.npy")[:, :, ::-1].copy()
print(st.__file__)
cfg = st.StereoTrackerConfig(min_area=float(sys.argv[2]) if len(sys.argv) > 2 else 20.0)
rng = (HsvRange((176, 200, 80), (4, 255, 255)),)
for side, im in (("left", L), ("right", R)):
    hsv = tracking.to_hsv(im, "rgb8")
    mask = tracking.threshold(hsv, rng)
    grown = cv2.dilate(mask, np.ones((2 * cfg.ring_join + 1,) * 2, np.uint8))
    n, labels, stats, cents = cv2.connectedComponentsWithStats(grown, connectivity=8)
    print(side, "groups:", [(tuple(int(x) for x in stats[k][:5]), tuple(round(c) for c in cents[k])) for k in range(1, n) if stats[k][4] > 20])
    cs = st.candidates("ring", hsv, im, rng, cfg)
    print(side, "ring candidates:", [(round(c.blob.u, 1), round(c.blob.v, 1), c.blob.area, c.box) for c in cs])
