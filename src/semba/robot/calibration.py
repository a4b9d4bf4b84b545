"""Hand-eye calibration for Eq. 9: T_rc (camera -> robot base) from views of a ChArUco board.

Two set-ups, both eye-to-hand (the camera is fixed, as in the paper):
- `hand`: the gripper holds the board and visits several poses; with the board's pose in
  the camera (from its corners) and the gripper's pose in the base (from the arm),
  cv2.calibrateHandEye solves the camera-to-base transform.
- `table`: the board lies still on the table at a pose measured in the base frame
  (for instance by touching its origin with the tool); T_rc = T_base_board T_cam_board^-1,
  averaged over the views.
The residual says how well the views agree: for `hand`, the spread of the board's pose in
the gripper (which is constant if T_rc is right); for `table`, the spread of T_rc itself.

Needs OpenCV's aruco module, 4.7 or later (`pip install 'semba[robot]'`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..config import ConfigError
from ..jsonio import write_json
from .config import BoardConfig


def _cv2():
    try:
        import cv2
    except ImportError:
        raise ConfigError("calibration needs OpenCV with aruco: pip install 'semba[robot]'") from None
    if not hasattr(cv2, "aruco") or not hasattr(cv2.aruco, "CharucoDetector"):
        raise ConfigError(f"OpenCV {cv2.__version__} lacks the 4.7+ aruco API (CharucoDetector); "
                          "pip install 'semba[robot]' pins one that has it")
    return cv2


def make_board(spec: BoardConfig = BoardConfig()):
    cv2 = _cv2()
    d = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, spec.dictionary))
    return cv2.aruco.CharucoBoard((spec.squares_x, spec.squares_y), spec.square_m, spec.marker_m, d)


def board_image(spec: BoardConfig = BoardConfig(), px_per_square: int = 80) -> np.ndarray:
    """The board as a grey image (to print, or to texture a simulated board): board x to the
    right, board y down the image, origin at the top-left corner."""
    w, h = spec.squares_x * px_per_square, spec.squares_y * px_per_square
    return make_board(spec).generateImage((w, h), marginSize=0, borderBits=1)


def rigid(R: np.ndarray, t) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = np.asarray(t, dtype=float).reshape(3)
    return T


def board_pose(rgb: np.ndarray, K: np.ndarray, spec: BoardConfig = BoardConfig(),
               dist: np.ndarray | None = None) -> tuple[np.ndarray, int] | None:
    """T_cam_board (4x4) from one image, and the number of corners used; None: no board."""
    cv2 = _cv2()
    board = make_board(spec)
    gray = cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY) if rgb.ndim == 3 else rgb
    corners, ids, _, _ = cv2.aruco.CharucoDetector(board).detectBoard(gray)
    if ids is None or len(ids) < spec.min_corners:
        return None
    obj, img = board.matchImagePoints(corners, ids)
    dist = np.zeros(5) if dist is None else dist
    ok, rvec, tvec = cv2.solvePnP(obj, img, np.asarray(K, dtype=float), dist, flags=cv2.SOLVEPNP_ITERATIVE)
    if not ok:
        return None
    return rigid(cv2.Rodrigues(rvec)[0], tvec), int(len(ids))


def _angle_deg(R: np.ndarray) -> float:
    return math.degrees(math.acos(float(np.clip((np.trace(R) - 1) / 2, -1.0, 1.0))))


def _spread(Ts: list[np.ndarray]) -> dict:
    """Largest deviation from the mean translation (mm) and from the first rotation (degrees)."""
    t = np.array([T[:3, 3] for T in Ts])
    mean = t.mean(axis=0)
    return {"translation_mm": float(1000 * np.linalg.norm(t - mean, axis=1).max()),
            "rotation_deg": float(max(_angle_deg(Ts[0][:3, :3].T @ T[:3, :3]) for T in Ts))}


def _mean_rigid(Ts: list[np.ndarray]) -> np.ndarray:
    M = sum(T[:3, :3] for T in Ts)
    U, _, Vt = np.linalg.svd(M)
    R = U @ np.diag([1, 1, np.linalg.det(U @ Vt)]) @ Vt
    return rigid(R, np.mean([T[:3, 3] for T in Ts], axis=0))


@dataclass
class Calibration:
    T_rc: np.ndarray
    mode: str
    views: int
    residual: dict

    def to_dict(self) -> dict:
        return {"T_rc": self.T_rc.tolist(), "mode": self.mode, "views": self.views, "residual": self.residual,
                "convention": "camera (OpenCV: x right, y down, z forward) -> robot base, metres"}

    def write(self, path: str | Path) -> Path:
        path = Path(path)
        return write_json(path, self.to_dict(), indent=1)


def solve_hand(T_base_gripper: list[np.ndarray], T_cam_board: list[np.ndarray]) -> Calibration:
    """Eye-to-hand with the board in the gripper: cv2.calibrateHandEye on base->gripper motions."""
    cv2 = _cv2()
    if len(T_base_gripper) != len(T_cam_board) or len(T_cam_board) < 3:
        raise ConfigError(f"hand-eye calibration needs at least 3 views with a board, got {len(T_cam_board)}")
    inv = [np.linalg.inv(T) for T in T_base_gripper]  # eye-to-hand: the inverse gripper motion
    R, t = cv2.calibrateHandEye([T[:3, :3] for T in inv], [T[:3, 3] for T in inv],
                                [T[:3, :3] for T in T_cam_board], [T[:3, 3] for T in T_cam_board],
                                method=cv2.CALIB_HAND_EYE_PARK)
    T_rc = rigid(R, t)
    in_gripper = [np.linalg.inv(Tg) @ T_rc @ Tb for Tg, Tb in zip(T_base_gripper, T_cam_board, strict=True)]
    return Calibration(T_rc, "hand", len(T_cam_board), _spread(in_gripper))


def solve_table(T_base_board: np.ndarray, T_cam_board: list[np.ndarray]) -> Calibration:
    if not T_cam_board:
        raise ConfigError("table calibration needs at least one view of the board")
    Ts = [T_base_board @ np.linalg.inv(T) for T in T_cam_board]
    return Calibration(_mean_rigid(Ts), "table", len(Ts), _spread(Ts))


def project_point(p_base, K: np.ndarray, T_rc: np.ndarray) -> tuple[float, float]:
    """`semba robot check`: where a base-frame point (the tool point) appears in the image."""
    q = np.linalg.inv(T_rc) @ np.append(np.asarray(p_base, dtype=float), 1.0)
    uvw = np.asarray(K) @ q[:3]
    return float(uvw[0] / uvw[2]), float(uvw[1] / uvw[2])


def transform_error(A: np.ndarray, B: np.ndarray) -> tuple[float, float]:
    """(translation mm, rotation degrees) between two rigid transforms."""
    return float(1000 * np.linalg.norm(A[:3, 3] - B[:3, 3])), _angle_deg(A[:3, :3].T @ B[:3, :3])


__all__ = ["Calibration", "board_image", "board_pose", "make_board", "project_point", "rigid", "solve_hand",
           "solve_table", "transform_error"]
