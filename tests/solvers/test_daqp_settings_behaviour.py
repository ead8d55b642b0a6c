"""DAQP runs with its primal tolerance tightened from its default 1e-6 to 1e-10
(`daqp_.SETTINGS`): a row the unconstrained optimum breaks by less than DAQP's default tolerance
must still join the working set, or the answer breaks the limit by that much, above the limits
path's relative 1e-7. Checked on the backend's own session, with the program solved by hand."""

from __future__ import annotations

import numpy as np
import pytest

from allocsvc.solvers import SOLVERS
from allocsvc.solvers.quadratic_program import QuadraticProgram


@pytest.mark.parametrize("miss", [5e-7, 2e-8])
def test_a_row_broken_by_less_than_daqps_default_tolerance_is_kept(miss: float) -> None:
    """min ½|x − (1, 1)|² subject to x₀ + x₁ ≤ 2 − miss: the unconstrained optimum (1, 1)
    breaks the row by `miss`; the optimum is (1 − miss/2, 1 − miss/2), on the row."""
    program = QuadraticProgram(
        np.eye(2), np.array([-1.0, -1.0]), G=np.array([[1.0, 1.0]]), h=np.array([2.0 - miss])
    )
    solution = SOLVERS["daqp"].solve(program)
    assert solution.found and solution.x is not None
    np.testing.assert_allclose(solution.x, [1.0 - miss / 2, 1.0 - miss / 2], rtol=0, atol=1e-13)
    assert float(solution.x.sum()) <= 2.0 - miss + 1e-13
