"""The grasp matrix B = [B_1 … B_n] that reduces per-arm wrenches to the CoM (eq. 9–11)."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]


def grasp_blocks(grapple_positions_in_task: ArrayLike, com_in_task: ArrayLike) -> Array:
    """Stack of grasp blocks B_i = [[I3, 0], [X(r_i − r_c), I3]], shape (n, 6, 6).

    Parameters
    ----------
    grapple_positions_in_task
        Grapple origins r_i in the task frame [m], shape (n, 3).
    com_in_task
        CoM r_c in the task frame [m], shape (3,).
    """
    levers = np.asarray(grapple_positions_in_task, dtype=float) - np.asarray(com_in_task, float)
    n = levers.shape[0]
    blocks = np.zeros((n, 6, 6))
    eye = np.arange(6)
    blocks[:, eye, eye] = 1.0
    x, y, z = levers[:, 0], levers[:, 1], levers[:, 2]
    # X(r) in the lower-left 3×3 block: rows [0 -z y; z 0 -x; -y x 0].
    blocks[:, 3, 1], blocks[:, 3, 2] = -z, y
    blocks[:, 4, 0], blocks[:, 4, 2] = z, -x
    blocks[:, 5, 0], blocks[:, 5, 1] = -y, x
    return blocks


def grasp_matrix(grapple_positions_in_task: ArrayLike, com_in_task: ArrayLike) -> Array:
    """Grasp matrix B = [B_1 … B_n], shape (6, 6n); B·φ is the net wrench at the CoM."""
    blocks = grasp_blocks(grapple_positions_in_task, com_in_task)
    return np.concatenate(list(blocks), axis=1) if len(blocks) else np.zeros((6, 0))
