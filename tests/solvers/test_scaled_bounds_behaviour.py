"""Box bounds survive the restatement in scale-free units: x = s·x̃ with the bounds divided by s.

min ½‖x − c‖² with c = (−3000, 1000, 7) and −1000 ≤ x₁, x₂ ≤ 500: the answer is c clipped to the
box, (−1000, 500, 7), whatever variable scale the program is solved at.
"""

from __future__ import annotations

import numpy as np
import pytest

from allocsvc.solvers import available_solvers
from allocsvc.solvers.quadratic_program import QuadraticProgram
from allocsvc.solvers.solve import solve_program

CENTRE = np.array([-3000.0, 1000.0, 7.0])
BOXED = QuadraticProgram(
    P=np.eye(3),
    q=-CENTRE,
    lb=np.array([-1000.0, -np.inf, -np.inf]),
    ub=np.array([np.inf, 500.0, np.inf]),
)
CLIPPED = np.array([-1000.0, 500.0, 7.0])


SOLVERS = sorted({"daqp", "clarabel_socp", "proxqp"} & set(available_solvers()))


@pytest.mark.parametrize("solver", SOLVERS)
@pytest.mark.parametrize("scale", [None, 1.0, 1024.0, 3000.0])
def test_a_box_is_kept_at_every_variable_scale(solver: str, scale: float | None) -> None:
    solution = solve_program(BOXED, solver, variable_scale=scale)
    assert solution.found, solution.status
    np.testing.assert_allclose(solution.x, CLIPPED, rtol=1e-7, atol=1e-6)
