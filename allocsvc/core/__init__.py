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
- `fast`, `batched`: the same closed form as compiled kernels for the hot paths (issue 8).
"""

from .distribution import (
    ClosedFormAllocation,
    distribution_blocks,
    distribution_matrix,
    solve_closed_form,
)
from .grasp import grasp_blocks, grasp_matrix
from .load import RigidLoad, required_wrench
from .problem import AllocationProblem
from .split import (
    WrenchSplit,
    counteractive_basis,
    euclidean_split,
    physical_split,
)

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
