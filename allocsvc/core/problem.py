"""The allocation problem: find φ = col_i(f_i, t_i) with B·φ = h minimising φᵀCφ (eq. 12–14)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .cost import block_diagonal

Array = NDArray[np.float64]


@dataclass(frozen=True)
class AllocationProblem:
    """One force-distribution problem, everything in task axes.

    Attributes
    ----------
    grasp_blocks
        B_i, shape (n, 6, 6): wrench at grapple origin i → wrench at the CoM.
    cost_blocks
        C_i in task axes, shape (n, 6, 6), each SPD; C = diag(C_i).
    required_wrench
        h = [force [N]; torque [N m]] at the CoM, task axes, shape (6,).
    arm_names
        One unique name per arm, in the order of the blocks.
    internal_wrench
        Optional commanded squeeze φ_int, shape (6n,): the answer becomes
        φ = D·h + (I − D·B)·φ_int, which is the minimiser of (φ − φ_int)ᵀC(φ − φ_int), B·φ = h.
    limits
        Optional per-arm limits (one entry per arm, None where an arm has none); only a solver
        honours them.
    """

    grasp_blocks: Array
    cost_blocks: Array
    required_wrench: Array
    arm_names: tuple[str, ...]
    internal_wrench: Array | None = None
    limits: tuple[Any, ...] | None = None

    @property
    def n_arms(self) -> int:
        """Number of arms n."""
        return int(self.grasp_blocks.shape[0])

    @property
    def grasp(self) -> Array:
        """B = [B_1 … B_n], shape (6, 6n)."""
        return np.concatenate(list(self.grasp_blocks), axis=1)

    @property
    def cost(self) -> Array:
        """C = diag(C_1 … C_n), shape (6n, 6n)."""
        return block_diagonal(self.cost_blocks)

    @property
    def has_limits(self) -> bool:
        """True if any arm carries limits."""
        return self.limits is not None and any(lim is not None for lim in self.limits)
