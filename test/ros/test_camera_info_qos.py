"""CameraInfo over topics: stereo_camera's CameraInfo publishers and every subscriber of them
(binocular_space, a reader with common.CAMERA_INFO_QOS as the bench's monitor and the tests use)
have compatible QoS, and binocular_space computes V with the intrinsics stereo_camera sent."""
import math

import numpy as np
import pytest

from ros_helpers import spin_until

from lvs_ros.core.binocular import binocular_from_image, image_vector
from lvs_ros.core.camera import Intrinsics

W, H, VFOV = 160, 120, 1.0
INFO_TOPICS = ("/stereo/left/camera_info", "/stereo/right/camera_info")


def camera_pose(angles):
    """Joint positions by name: the leg (j0..j3) at zero, the cameras at `angles` (left pan,
    right pan, tilt) [rad]."""
    from lvs_ros.core.kinematics import CAMERA_JOINTS, LEG_JOINTS
    return {**{name: 0.0 for name in (*LEG_JOINTS, "j3_hip_rotation")}, **dict(zip(CAMERA_JOINTS, angles))}


def test_camera_info_publishers_and_subscribers_match_and_binocular_space_uses_it(ros_node, launch_node):
    from rclpy.qos import QoSCompatibility, qos_check_compatible
    from rclpy.event_handler import SubscriptionEventCallbacks
    from sensor_msgs.msg import CameraInfo, JointState
    from lvs_interfaces.msg import BinocularState, StereoFeatures
    from lvs_ros.ros import common

    incompatible = []
    infos = {"left": [], "right": []}
    for side, topic in (("left", common.LEFT_INFO), ("right", common.RIGHT_INFO)):
        ros_node.create_subscription(
            CameraInfo, topic, lambda m, s=side: infos[s].append(m), common.CAMERA_INFO_QOS,
            event_callbacks=SubscriptionEventCallbacks(incompatible_qos=incompatible.append))
    states = []
    ros_node.create_subscription(BinocularState, common.BINOCULAR, states.append, common.STREAM_QOS)
    camera = launch_node("stereo_camera", params={"robot": "hoap1", "width": W, "height": H,
                                                  "vertical_fov": VFOV, "rate_hz": 15.0})
    binocular = launch_node("binocular_space", params={"robot": "hoap1", "exact_arctan": False})

    # every publisher of CameraInfo against every subscriber, as the graph discovered them
    def endpoints():
        pubs = {t: ros_node.get_publishers_info_by_topic(t) for t in INFO_TOPICS}
        subs = {t: [s for s in ros_node.get_subscriptions_info_by_topic(t) if s.node_name == "binocular_space"]
                for t in INFO_TOPICS}
        return pubs, subs
    # until the endpoints carry their node names too (discovery can list an endpoint before
    # its node: '_NODE_NAME_UNKNOWN_', seen once on a busy machine)
    def discovered():
        pubs, subs = endpoints()
        return all(s and any(p.node_name == "stereo_camera" for p in pubs[t]) for t, s in subs.items())
    assert spin_until(ros_node, discovered, 30.0), camera.log() + binocular.log()
    pubs, subs = endpoints()
    for topic in INFO_TOPICS:
        assert [p.node_name for p in pubs[topic]] == ["stereo_camera"], pubs[topic]
        offered = pubs[topic][0].qos_profile
        for reader in subs[topic]:     # as discovered: every policy known
            result, reason = qos_check_compatible(offered, reader.qos_profile)
            assert result == QoSCompatibility.OK, (topic, reason)
        # the shared profile itself leaves liveliness etc. at the system default, which the
        # check can only warn about; reliability and durability must not clash
        result, reason = qos_check_compatible(offered, common.CAMERA_INFO_QOS)
        assert result != QoSCompatibility.ERROR, (topic, reason)

    # the cameras turned by known angles; one tracked point at the principal point of both
    # images, the other 10 px right in the left image and 10 px left in the right one
    q = camera_pose((0.05, -0.04, 0.1))
    js_pub = ros_node.create_publisher(JointState, common.JOINT_STATES, common.STREAM_QOS)
    f_pub = ros_node.create_publisher(StereoFeatures, common.FEATURES, common.STREAM_QOS)
    K = Intrinsics.from_vertical_fov(W, H, VFOV)
    cx, cy = K.cx, K.cy
    features = StereoFeatures(tip=[cx, cx, cy, cy], tip_found=[True, True], tip_area=[30.0, 30.0],
                              target=[cx + 10.0, cx - 10.0, cy, cy], target_found=[True, True],
                              target_area=[9.0, 9.0])
    js = JointState(name=list(q), position=[float(v) for v in q.values()])

    def tick():
        stamp = ros_node.get_clock().now().to_msg()
        js.header.stamp = features.header.stamp = stamp
        js_pub.publish(js)
        f_pub.publish(features)
        return True
    got_valid = spin_until(ros_node, lambda: tick() and any(s.tip_valid and s.target_valid for s in states)
                           and len(infos["left"]) >= 3 and len(infos["right"]) >= 3, 60.0, step=0.05)
    assert got_valid, camera.log() + binocular.log()
    assert not incompatible
    # what binocular_space received: the intrinsics of stereo_camera's own pinhole
    for side in ("left", "right"):
        info = infos[side][-1]
        assert (info.width, info.height) == (W, H)
        assert list(info.k) == pytest.approx(K.k)
    state = [s for s in states if s.tip_valid and s.target_valid][-1]
    angles = np.array(state.camera_angles)
    assert all(math.isfinite(a) for a in angles)
    tip = binocular_from_image(angles, *image_vector(*features.tip, cx, cx, cy, cy), f=K.fx, f_y=K.fy)
    target = binocular_from_image(angles, *image_vector(*features.target, cx, cx, cy, cy), f=K.fx, f_y=K.fy)
    assert list(state.tip) == pytest.approx(list(tip), abs=1e-12)
    assert list(state.target) == pytest.approx(list(target), abs=1e-12)
    # 20 px of disparity at stereo_camera's focal length, not at another one
    assert state.target[0] - state.tip[0] == pytest.approx(20.0 / K.fx, abs=1e-12)
    assert camera.stop() == 0 and binocular.stop() == 0
