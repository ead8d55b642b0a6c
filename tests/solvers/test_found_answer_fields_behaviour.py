"""What a found answer of `solve_program` carries besides x: the certificate it passed (at the
backend's own tolerance, its measures those of the answer) and the backend call's wall time,
on the equality route (DAQP's equality solve from the scaled arrays) and the general one (an
inequality program). A caller reporting how sure and how fast an answer was reads these."""

from __future__ import annotations

import time

import numpy as np
import pytest

from allocsvc.solvers.quadratic_program import QuadraticProgram
from allocsvc.solvers.solution import Certificate
from allocsvc.solvers.solve import solve_program
from allocsvc.tolerances import certificate_tolerance

_P = np.diag([2.0, 1.0, 4.0])
_Q = np.array([-1.0, 0.5, 0.0])


def _equality() -> QuadraticProgram:
    return QuadraticProgram(_P, _Q, A=np.array([[1.0, 1.0, 1.0]]), b=np.array([3.0]))


def _inequality() -> QuadraticProgram:
    # x0 ≤ 0.1 binds (the unconstrained x0 is 0.5).
    return QuadraticProgram(_P, _Q, G=np.array([[1.0, 0.0, 0.0]]), h=np.array([0.1]))


@pytest.mark.parametrize(
    ("program", "x"),
    [(_equality, None), (_inequality, [0.1, -0.5, 0.0])],
    ids=["equality", "inequality"],
)
@pytest.mark.parametrize("solver", ["daqp", "clarabel"])
def test_a_found_answer_carries_its_certificate_and_its_time(
    program: object, x: list[float] | None, solver: str
) -> None:
    before = time.perf_counter()
    solution = solve_program(program(), solver)  # type: ignore[operator]
    wall_s = time.perf_counter() - before
    assert solution.found and solution.x is not None
    if x is not None:
        np.testing.assert_allclose(solution.x, x, atol=1e-6)
    else:  # the equality's KKT system solved by hand: x = P⁻¹(λ·1 − q), 1ᵀx = 3
        inverse = 1.0 / np.diag(_P)
        lam = (3.0 + float(inverse @ _Q)) / float(inverse.sum())
        np.testing.assert_allclose(solution.x, inverse * (lam - _Q), atol=1e-6)
    certificate = solution.certificate
    assert isinstance(certificate, Certificate) and certificate.ok
    assert certificate.tolerance == certificate_tolerance(solver)
    assert isinstance(solution.solve_time_s, float)
    assert 0.0 < solution.solve_time_s <= wall_s
