"""A chessboard in the PyBullet scene, rendered by the head cameras through their lenses: the
views `lvs calibrate --sim` calibrates from (experiments/calibrate.py).

No ROS import. The board is a textured quad (p.loadTexture of a generated PNG: cols x rows
inner corners of squares `square` m wide, one white square of border) posed in front of the
cameras; the robot is hidden so that nothing occludes it. Each eye is rendered `supersample`
times finer and area-averaged down (TinyRenderer does not anti-alias: a hard edge would cost
the corner finder a fraction of a pixel), then warped by the eye's lens (sim/lens.py).
"""
from __future__ import annotations

import pathlib
import tempfile

import cv2
import numpy as np
import pybullet as p

from ..core.camera import Intrinsics
from .lens import LensedScene, render_intrinsics
from .scene import StereoScene

TEXTURE_PX = 64     # texture pixels per square


def board_png(path, cols: int, rows: int) -> pathlib.Path:
    """The texture: (cols + 1) x (rows + 1) squares (cols x rows inner corners), black at the
    top-left, inside a white border of one square."""
    img = np.full(((rows + 3) * TEXTURE_PX, (cols + 3) * TEXTURE_PX, 3), 255, np.uint8)
    for r in range(rows + 1):
        for c in range(cols + 1):
            if (r + c) % 2 == 0:
                img[(r + 1) * TEXTURE_PX:(r + 2) * TEXTURE_PX, (c + 1) * TEXTURE_PX:(c + 2) * TEXTURE_PX] = 0
    cv2.imwrite(str(path), img)
    return pathlib.Path(path)


def board_points(cols: int, rows: int, square: float) -> np.ndarray:
    """(cols x rows) x 3 inner-corner positions in the board's frame [m], row by row from the
    top-left, as cv2.findChessboardCorners orders them; z = 0 on the board's face."""
    c, r = np.meshgrid(np.arange(cols), np.arange(rows))
    return np.stack([(c.ravel() - (cols - 1) / 2) * square, (r.ravel() - (rows - 1) / 2) * square,
                     np.zeros(cols * rows)], axis=1)


class BoardScene:
    """The robot's eye cameras (K of width x height, lens distortion per eye) looking at a
    chessboard: pose(T_base_board) and render() -> (left, right) RGB images."""

    def __init__(self, urdf_path, K: Intrinsics, distortion: dict[str, tuple[float, ...]], cols: int,
                 rows: int, square: float, supersample: int = 3, q: dict[str, float] | None = None):
        self.K, self.s = K, int(supersample)
        self.cols, self.rows, self.square = cols, rows, square
        wide = render_intrinsics(K, distortion.values())
        s = self.s   # pixel i of the wide image is the mean of pixels s i .. s i + s - 1 of the fine one
        fine = Intrinsics(wide.width * s, wide.height * s, wide.fx * s, wide.fy * s,
                          wide.cx * s + (s - 1) / 2, wide.cy * s + (s - 1) / 2)
        self.scene = StereoScene(urdf_path, fine)
        self.wide = wide
        self.cameras = LensedScene(_Downsampled(self.scene, wide), K, distortion)
        self.scene.set_joint_positions(q or {})
        self.scene.show_links([])
        self.scene.set_target(None)
        c = self.scene.client
        with tempfile.TemporaryDirectory() as tmp:
            texture = p.loadTexture(str(board_png(pathlib.Path(tmp) / "board.png", cols, rows)), physicsClientId=c)
        w, h = (cols + 3) * square, (rows + 3) * square
        vertices = [[-w / 2, -h / 2, 0], [w / 2, -h / 2, 0], [w / 2, h / 2, 0], [-w / 2, h / 2, 0]]
        # texture v grows downward in the PNG; board y grows downward too (rows from the top)
        shape = p.createVisualShape(p.GEOM_MESH, vertices=vertices, indices=[0, 1, 2, 0, 2, 3, 0, 2, 1, 0, 3, 2],
                                    uvs=[[0, 0], [1, 0], [1, 1], [0, 1]], normals=[[0, 0, 1]] * 4,
                                    physicsClientId=c)
        self.board = p.createMultiBody(0, -1, shape, basePosition=[0, 0, -100], physicsClientId=c)
        p.changeVisualShape(self.board, -1, textureUniqueId=texture, rgbaColor=[1, 1, 1, 1], physicsClientId=c)

    def camera_pose(self, side: str) -> np.ndarray:
        return self.scene.camera_pose(side)

    def pose(self, T_base_board: np.ndarray) -> None:
        from scipy.spatial.transform import Rotation
        q = Rotation.from_matrix(T_base_board[:3, :3]).as_quat()
        p.resetBasePositionAndOrientation(self.board, T_base_board[:3, 3].tolist(), q.tolist(),
                                          physicsClientId=self.scene.client)

    def render(self) -> tuple[np.ndarray, np.ndarray]:
        return self.cameras.render()

    def close(self) -> None:
        self.scene.close()


class _Downsampled:
    """A StereoScene's renders area-averaged `s` times down to `intrinsics` (what LensedScene
    expects of a scene: render() and intrinsics)."""

    def __init__(self, scene: StereoScene, intrinsics: Intrinsics):
        self.scene, self.intrinsics = scene, intrinsics

    def render(self, q=None, t=None):
        size = (self.intrinsics.width, self.intrinsics.height)
        return tuple(cv2.resize(img, size, interpolation=cv2.INTER_AREA) for img in self.scene.render(q, t=t))
