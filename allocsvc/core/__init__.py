"""Pure numeric core of allocsvc: numpy and Pinocchio only, no I/O, no zenoh, no CLI libraries.

Modules, one concept each:

- `spatial`: skew matrices, quaternions [x, y, z, w], roll-pitch-yaw, grasp blocks B_i.
- `load`: the rigid load and its required wrench h (eq. 6).
- `grasp`: the grasp matrix B = [B_1 … B_n] (eq. 9–11).
- `cost`: per-arm cost matrices and their change of frame (§ IV.4 point 5).
- `problem`: the allocation problem B·φ = h, min φᵀCφ.
- `distribution`: the closed-form optimal distribution D (eq. 19b, block form eq. 24b).
- `split`: co-active / counter-active splits of measured wrenches (§ IV.4, § V).
- `timelaw`, `trajectory`, `motion`: the load's trajectory and the nominal hand motions (eq. 1–5).
- `fast`, `batched`: the same closed form as compiled kernels for the hot paths.
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {
    "ClosedFormAllocation": "distribution",
    "distribution_blocks": "distribution",
    "distribution_matrix": "distribution",
    "solve_closed_form": "distribution",
    "grasp_blocks": "grasp",
    "grasp_matrix": "grasp",
    "RigidLoad": "load",
    "required_wrench": "load",
    "AllocationProblem": "problem",
    "WrenchSplit": "split",
    "counteractive_basis": "split",
    "euclidean_split": "split",
    "physical_split": "split",
}
"""Re-exports, loaded on first use (PEP 562): the columnar CLI imports `batched` alone and so
does not pay for Pinocchio's import at process start — `allocsvc.cli.columnar`."""


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(importlib.import_module(f"{__name__}.{module}"), name)


__all__ = [
    "AllocationProblem",
    "ClosedFormAllocation",
    "RigidLoad",
    "WrenchSplit",
    "counteractive_basis",
    "distribution_blocks",
    "distribution_matrix",
    "euclidean_split",
    "grasp_blocks",
    "grasp_matrix",
    "physical_split",
    "required_wrench",
    "solve_closed_form",
]
