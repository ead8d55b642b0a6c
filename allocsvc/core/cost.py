"""Per-arm cost matrices C_i and their change of frame (§ IV.4 point 5)."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InvalidRequest
from ..tolerances import SYMMETRY_TOLERANCE
from .spatial import block_rotation

Array = NDArray[np.float64]


def check_spd(matrix: ArrayLike, what: str) -> Array:
    """Return `matrix` as a float array if it is finite, symmetric and positive definite.

    Raises
    ------
    InvalidRequest
        Naming `what` otherwise (without a path: the caller knows which field it decoded).
    """
    m = np.asarray(matrix, dtype=float)
    if not np.all(np.isfinite(m)):
        raise InvalidRequest(f"{what} must be finite")
    scale = float(np.max(np.abs(m))) if m.size else 0.0
    if scale == 0.0 or np.max(np.abs(m - m.T)) > SYMMETRY_TOLERANCE * scale:
        raise InvalidRequest(f"{what} must be symmetric positive definite")
    try:
        np.linalg.cholesky(m)
    except np.linalg.LinAlgError:
        raise InvalidRequest(f"{what} must be symmetric positive definite") from None
    return 0.5 * (m + m.T)


def cost_in_task(cost_in_frame: ArrayLike, rotation_frame_to_task: ArrayLike) -> Array:
    """C^R = Q · C^F · Qᵀ with Q = diag(R_F, R_F): a cost stated in frame F, in task axes [—].

    Parameters
    ----------
    cost_in_frame
        6×6 SPD cost C^F on [force; torque] components along F's axes.
    rotation_frame_to_task
        R_F, rotation of frame F in the task frame.
    """
    q = block_rotation(rotation_frame_to_task)
    return np.asarray(q @ np.asarray(cost_in_frame, dtype=float) @ q.T, dtype=float)


def block_diagonal(blocks: ArrayLike) -> Array:
    """The 6n × 6n block-diagonal matrix diag(C_1 … C_n) of an (n, 6, 6) stack."""
    stack = np.asarray(blocks, dtype=float)
    n = stack.shape[0]
    full = np.zeros((6 * n, 6 * n))
    for i in range(n):
        full[6 * i : 6 * i + 6, 6 * i : 6 * i + 6] = stack[i]
    return full
