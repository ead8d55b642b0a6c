"""Every registered backend on small programs whose answer and multipliers are known by hand.

min ½ (x − c)ᵀ P (x − c) with P = diag(1, 2, 4), c = (1, −2, 3), under one kind of constraint at
a time, then all kinds together: each answer is the unconstrained c moved onto the constraint
that binds, and each multiplier follows from stationarity, P (x − c) + Gᵀz + z_bounds = 0 (in
`Duals`' convention: z ≥ 0, bound multipliers > 0 at an upper and < 0 at a lower bound). The
backends without cones refuse a cone program in one exact way; those with cones project c onto
the unit ball (P = I there), with the cone's multiplier x − c on its vector part.
"""

from __future__ import annotations

import numpy as np
import pytest

from allocsvc.solvers import available_solvers, get_solver
from allocsvc.solvers.quadratic_program import QuadraticProgram, SecondOrderCone
from allocsvc.solvers.solution import QPSolution

WEIGHTS = np.array([1.0, 2.0, 4.0])
P = np.diag(WEIGHTS)
CENTRE = np.array([1.0, -2.0, 3.0])
Q = -P @ CENTRE
INF = np.inf

# name: (program, x*, inequality multipliers z*, bound multipliers*)
CASES: dict[str, tuple[QuadraticProgram, list[float], list[float] | None, list[float] | None]] = {
    # x₃ ≤ 1 binds: x = (1, −2, 1), z = 4 · (3 − 1) = 8.
    "inequality": (
        QuadraticProgram(P, Q, G=np.array([[0.0, 0.0, 1.0]]), h=np.array([1.0])),
        [1.0, -2.0, 1.0], [8.0], None,
    ),
    # x₂ ≥ −1 binds (no upper bounds given): x = (1, −1, 3), multiplier −2 · (−1 + 2) = −2.
    "lower bound": (
        QuadraticProgram(P, Q, lb=np.array([-INF, -1.0, -INF])),
        [1.0, -1.0, 3.0], None, [0.0, -2.0, 0.0],
    ),
    # x₁ ≤ 0.5 binds (no lower bounds given): x = (0.5, −2, 3), multiplier 1 · (1 − 0.5) = 0.5.
    "upper bound": (
        QuadraticProgram(P, Q, ub=np.array([0.5, INF, INF])),
        [0.5, -2.0, 3.0], None, [0.5, 0.0, 0.0],
    ),
    # Both sides given, one of each binds; a slack row of G (x₁ + x₂ ≤ 10) has z = 0.
    "all kinds": (
        QuadraticProgram(
            P, Q,
            G=np.array([[0.0, 0.0, 1.0], [1.0, 1.0, 0.0]]), h=np.array([2.0, 10.0]),
            lb=np.array([-5.0, -1.0, -5.0]), ub=np.array([0.5, 5.0, 5.0]),
        ),
        [0.5, -1.0, 2.0], [4.0, 0.0], [0.5, -2.0, 0.0],
    ),
}  # fmt: skip

BACKENDS = available_solvers()


@pytest.mark.parametrize("case", sorted(CASES))
@pytest.mark.parametrize("name", BACKENDS)
def test_each_backend_finds_the_answer_and_its_multipliers(name: str, case: str) -> None:
    program, x_expected, z_expected, bounds_expected = CASES[case]
    solution = get_solver(name).solve(program)
    assert (solution.solver, solution.found, solution.infeasible) == (name, True, False)
    assert isinstance(solution.status, str) and solution.status
    assert isinstance(solution.solve_time_s, float) and solution.solve_time_s >= 0.0
    np.testing.assert_allclose(solution.x, x_expected, rtol=0, atol=1e-6)
    duals = solution.duals
    assert duals is not None and duals.equality is None and duals.cones == ()
    if z_expected is None:
        assert duals.inequality is None
    else:
        np.testing.assert_allclose(duals.inequality, z_expected, rtol=0, atol=1e-5)
    if bounds_expected is None:
        assert duals.bounds is None
    else:
        np.testing.assert_allclose(duals.bounds, bounds_expected, rtol=0, atol=1e-5)


@pytest.mark.parametrize("name", BACKENDS)
def test_each_backend_meets_an_equality_with_its_multiplier(name: str) -> None:
    """1ᵀx = ½: x = c + P⁻¹1 · (½ − 1ᵀc) / (1ᵀP⁻¹1); y of either sign (the certificate
    re-fits its sign), of magnitude (1ᵀc − ½) / (1ᵀP⁻¹1)."""
    program = QuadraticProgram(P, Q, A=np.ones((1, 3)), b=np.array([0.5]))
    share = (0.5 - CENTRE.sum()) / (1.0 / WEIGHTS).sum()
    solution = get_solver(name).solve(program)
    assert (solution.solver, solution.found) == (name, True)
    np.testing.assert_allclose(solution.x, CENTRE + share / WEIGHTS, rtol=0, atol=1e-6)
    assert solution.duals is not None and solution.duals.equality is not None
    np.testing.assert_allclose(np.abs(solution.duals.equality), [abs(share)], atol=1e-5)
    assert solution.duals.inequality is None and solution.duals.bounds is None


CONE_PROGRAM = QuadraticProgram(
    np.eye(3),
    -CENTRE,
    cones=(SecondOrderCone(np.eye(3), np.zeros(3), np.zeros(3), 1.0),),
)
"""‖x‖ ≤ 1 with the unconstrained optimum c outside: x = c / ‖c‖."""


@pytest.mark.parametrize("name", BACKENDS)
def test_a_cone_program_is_refused_or_solved_by_each_backend(name: str) -> None:
    backend = get_solver(name)
    solution = backend.solve(CONE_PROGRAM)
    if not backend.supports_cones:
        assert solution == QPSolution(name, None, False, "cones_unsupported", 0.0)
        return
    assert (solution.solver, solution.found) == (name, True)
    x = CENTRE / np.linalg.norm(CENTRE)
    np.testing.assert_allclose(solution.x, x, rtol=0, atol=1e-5)
    # Stationarity x − c − u₁: = 0 with u₀ = ‖u₁:‖ (the answer on the cone's boundary).
    assert solution.duals is not None and len(solution.duals.cones) == 1
    u = solution.duals.cones[0]
    np.testing.assert_allclose(u[1:], x - CENTRE, rtol=0, atol=1e-4)
    assert u[0] == pytest.approx(np.linalg.norm(x - CENTRE), abs=1e-4)


def test_a_daqp_session_refuses_a_cone_program_by_name() -> None:
    """The stream cache's warm DAQP session is built only for programs without cones; one with
    a cone is refused with DAQP named, not solved without it."""
    from allocsvc.solvers.daqp_ import DaqpSession

    with pytest.raises(ValueError, match=r"^DAQP takes no second-order cones$"):
        DaqpSession(CONE_PROGRAM)
