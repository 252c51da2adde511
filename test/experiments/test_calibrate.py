"""lvs calibrate: the simulated round trip (known K and D -> rendered board views -> the files)
and the image-folder source, through the command line."""
import numpy as np
import pytest

from lvs_ros.cli import calibrate as cli
from lvs_ros.core import calibration
from lvs_ros.core.camera import Intrinsics
from lvs_ros.experiments import calibrate as cal

D = (-0.25, 0.05, 0.001, -0.001, 0.0)


@pytest.fixture(scope="module")
def sim_views():
    K = Intrinsics.from_vertical_fov(640, 480, 1.0)
    board = cal.Board(9, 6, 0.015)
    return K, board, list(cal.sim_pairs("hoap1", K, {"left": D, "right": D}, board, 10, seed=3, supersample=2))


def test_sim_round_trip_recovers_k_and_d(sim_views):
    K, board, pairs = sim_views
    result = cal.calibrate(pairs, board)
    errors = cal.truth_errors(result, K, {"left": D, "right": D})
    assert result.views >= 6
    for side in ("left", "right"):
        assert errors[side]["K_max_rel"] < 0.01 and errors[side]["D_max_abs"] < 0.02, errors
        assert result.rms[side] < 0.3
    # the eyes are the URDF's: the baseline is theirs
    assert np.linalg.norm(result.T) == pytest.approx(0.06, rel=0.5)


def test_folders_through_the_command_line(sim_views, tmp_path):
    import cv2
    _, _, pairs = sim_views
    for side, k in (("left", 1), ("right", 2)):
        (tmp_path / side).mkdir()
        for name, *images in pairs:
            cv2.imwrite(str(tmp_path / side / f"{name.replace(' ', '_')}.png"), images[k - 1][:, :, ::-1])
    out = tmp_path / "out"
    assert cli.main(["--left", str(tmp_path / "left"), "--right", str(tmp_path / "right"), "--board", "9x6",
                     "--square", "0.015", "--out", str(out)]) == 0
    for side in ("left", "right"):
        got = calibration.read(out / f"{side}.yaml")
        assert (got.width, got.height) == (640, 480) and got.d[0] == pytest.approx(D[0], abs=0.02)
    assert (out / "coverage.png").stat().st_size > 0 and "RMS" in (out / "report.md").read_text()


def test_too_few_views_and_bad_boards(tmp_path):
    blank = np.full((60, 80, 3), 255, np.uint8)
    with pytest.raises(ValueError, match="at least 3 needed"):
        cal.calibrate([("a", blank, blank)] * 3, cal.Board(9, 6, 0.015))
    with pytest.raises(ValueError, match="COLSxROWS"):
        cal.Board.parse("9by6", 0.01)
    with pytest.raises(SystemExit):
        cli.main(["--left", str(tmp_path), "--out", str(tmp_path / "o")])    # --left without --right


def test_bag_and_video_sources_pair_their_views(sim_views, tmp_path):
    import cv2

    from lvs_ros.bag.writer import BagWriter
    from lvs_ros.ros import cdr
    _, board, pairs = sim_views
    # a bag whose right images are stamped 4 ms after the left: paired within --max-pair-skew
    with BagWriter(tmp_path / "bag") as bag:
        for topic in ("stereo/left/image_raw", "stereo/right/image_raw"):
            bag.add_topic(topic, "sensor_msgs/msg/Image")
        for k, (_, left, right) in enumerate(pairs[:4]):
            t = (k + 1) * 1_000_000_000
            bag.write("stereo/left/image_raw", cdr.encode(k + 1, 0, "l", left), t)
            bag.write("stereo/right/image_raw", cdr.encode(k + 1, 4_000_000, "r", right), t + 4_000_000)
    assert list(cal.bag_pairs(tmp_path / "bag", "stereo/left/image_raw", "stereo/right/image_raw")) == []
    got = list(cal.bag_pairs(tmp_path / "bag", "stereo/left/image_raw", "stereo/right/image_raw", max_skew=0.005))
    assert [name for name, *_ in got] == ["stamp 1.000", "stamp 2.000", "stamp 3.000", "stamp 4.000"]
    assert all(np.array_equal(g[1], p[1]) and np.array_equal(g[2], p[2]) for g, p in zip(got, pairs))
    # two videos, paired by frame number, every second frame
    for side, k in (("left", 1), ("right", 2)):
        writer = cv2.VideoWriter(str(tmp_path / f"{side}.avi"), cv2.VideoWriter_fourcc(*"MJPG"), 10.0, (640, 480))
        for view in pairs[:4]:
            writer.write(np.ascontiguousarray(view[k][:, :, ::-1]))
        writer.release()
    frames = list(cal.video_pairs(tmp_path / "left.avi", tmp_path / "right.avi", every=2))
    assert [name for name, *_ in frames] == ["frame 0", "frame 2"]
    assert cal.find_corners(frames[0][1], board) is not None


def test_live_topics_give_views_with_the_board(sim_views, ros_node):
    """Images published on the stereo topics (the right 3 ms late) are paired and taken."""
    import threading

    from sensor_msgs.msg import Image
    from lvs_ros.ros import cdr, common
    _, board, pairs = sim_views
    pubs = [ros_node.create_publisher(Image, t, common.IMAGE_QOS) for t in (common.LEFT_IMAGE, common.RIGHT_IMAGE)]
    stop = threading.Event()

    def publish():
        k = 0
        while not stop.is_set():
            _, left, right = pairs[k % len(pairs)]
            k += 1
            pubs[0].publish(cdr.encode(k, 0, "l", left))
            pubs[1].publish(cdr.encode(k, 3_000_000, "r", right))
            stop.wait(0.1)
    thread = threading.Thread(target=publish, daemon=True)
    thread.start()
    try:
        got = list(cal.live_pairs(3, board, interval=0.2, timeout=60.0, max_skew=0.004))
    finally:
        stop.set()
        thread.join()
    assert len(got) == 3
    assert all(cal.find_corners(left, board) is not None for _, left, _ in got)
