import sys, importlib, numpy as np, cv2
from rclpy.serialization import deserialize_message
from lvs_ros.bag.reader import BagReader
from sensor_msgs.msg import Image
bag, idx, out = sys.argv[1], int(sys.argv[2]), sys.argv[3]
pts = [tuple(float(v) for v in p.split(",")) for p in sys.argv[4:]]  # uL,uR,vL,vR
imgs = {"left": [], "right": []}
for m in BagReader(bag).messages(topics=["/stereo/left/image_raw", "/stereo/right/image_raw"]):
    imgs["left" if "left" in m.topic else "right"].append(deserialize_message(m.data, Image))
row = []
for k, side in enumerate(("left", "right")):
    im = imgs[side][idx]
    a = np.frombuffer(bytes(im.data), np.uint8).reshape(im.height, im.width, -1)[:, :, :3].copy()
    if im.encoding == "rgb8": a = a[:, :, ::-1].copy()
    for j, p in enumerate(pts):
        cv2.circle(a, (int(round(p[k])), int(round(p[2 + k]))), 12, [(0,255,0),(255,0,255),(255,255,0)][j], 1)
    np.save(out + f"_{side}.npy", a)
    row.append(a)
cv2.imwrite(out, np.hstack(row))
print(imgs["left"][idx].header.stamp, imgs["left"][idx].encoding)
