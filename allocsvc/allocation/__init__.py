"""The allocation layer: one problem (`AllocationProblem`) and options in, an `Allocation` out.

- `types`: `SolveOptions`, `Allocation`.
- `allocator`: `allocate` — the closed form, the equality QP by a solver, the cross-check.
- `limits`: bounds, friction cones and the constrained allocation that honours them.
"""

from .allocator import (
    allocate,
    cross_check_closed_form,
    cross_check_closed_forms,
    cross_check_equality_program,
    solve_and_cross_check_closed_forms,
    solve_and_cross_check_lone,
)
from .types import Allocation, SolveOptions

__all__ = [
    "Allocation",
    "SolveOptions",
    "allocate",
    "cross_check_closed_form",
    "cross_check_closed_forms",
    "cross_check_equality_program",
    "solve_and_cross_check_closed_forms",
    "solve_and_cross_check_lone",
]
