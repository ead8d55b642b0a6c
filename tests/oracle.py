"""The test oracle of a solve request: the Pinocchio-based formulation, independent of the kernel.

Poses compose as pin.SE3 (`allocsvc.codec.geometry.decode_geometry`), h comes from
`allocsvc.core.load.required_wrench` (pin.Inertia), costs turn into task axes by
`allocsvc.core.cost.cost_in_task`, and the answer is `allocsvc.core.distribution.
solve_closed_form` (stacked numpy solves) — none of it shares code with
`allocsvc.kernels.request_rows`, which serves every request.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from allocsvc.codec.geometry import decode_geometry, decode_wrench, vector
from allocsvc.core.distribution import ClosedFormAllocation, solve_closed_form
from allocsvc.core.load import STANDARD_GRAVITY_IN_TASK, required_wrench
from allocsvc.core.problem import AllocationProblem

Array = NDArray[np.float64]


@dataclass(frozen=True)
class OracleAnswer:
    """The reference answer of one request."""

    problem: AllocationProblem
    closed: ClosedFormAllocation

    @property
    def scale(self) -> float:
        """max(1, max|h|, max|φ|): the unit the comparisons are made in."""
        return max(
            1.0,
            float(np.max(np.abs(self.problem.required_wrench))),
            float(np.max(np.abs(self.closed.wrenches))),
        )


def oracle_problem(request: dict[str, Any]) -> AllocationProblem:
    """The `AllocationProblem` of a valid solve request, by the Pinocchio-based decoding."""
    given_h = "required_wrench" in request
    geometry = decode_geometry(request, need_dynamics=not given_h)
    if given_h:
        h = decode_wrench(request["required_wrench"], "/required_wrench")
    else:
        h = required_wrench(
            geometry.load,
            vector(request.get("gravity", STANDARD_GRAVITY_IN_TASK), "/gravity", 3),
            decode_wrench(request.get("task_wrench"), "/task_wrench"),
        )
    internal = request.get("internal_wrench")
    return AllocationProblem(
        grasp_blocks=geometry.grasp_blocks,
        cost_blocks=geometry.cost_blocks,
        required_wrench=h,
        arm_names=geometry.arm_names,
        internal_wrench=None if internal is None else np.asarray(internal, dtype=float),
    )


def oracle(request: dict[str, Any]) -> OracleAnswer:
    """The reference closed-form answer of a valid solve request without limits."""
    problem = oracle_problem(request)
    return OracleAnswer(problem, solve_closed_form(problem))
