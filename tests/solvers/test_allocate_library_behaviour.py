"""`allocate` as a library caller sees it: every field of the `Allocation`, on each route.

The oracle is the closed form written here from its definition, D = C⁻¹Bᵀ(BC⁻¹Bᵀ)⁻¹ and
φ = D·h, with B built from the grapple positions; the QP route must give the same φ, its
residual max|Bφ − h| and its cross-check against the closed form with the documented relative
tolerance. Solvers that fail are stand-ins registered under a name of their own (no library
fails on demand); the ones that answer are the real backends.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

from allocsvc.allocation import SolveOptions, allocate, allocator
from allocsvc.core.grasp import grasp_blocks
from allocsvc.core.problem import AllocationProblem
from allocsvc.errors import InvalidRequest, SolverFailed
from allocsvc.solvers import SOLVERS, QPSolution, QuadraticProgram, default_cross_check_solver
from allocsvc.tolerances import cross_check_tolerance

POSITIONS = np.array([[0.4, 0.1, 0.0], [-0.3, 0.2, 0.1], [0.0, -0.35, -0.05]])
COSTS = np.stack([np.diag([1.0, 2.0, 3.0, 0.5, 0.7, 0.9]) * (k + 1) for k in range(3)])
H = np.array([3.0, -2.0, 40.0, 0.5, -1.5, 0.25])


def problem(h: np.ndarray = H, internal: np.ndarray | None = None) -> AllocationProblem:
    return AllocationProblem(
        grasp_blocks=grasp_blocks(POSITIONS, np.zeros(3)),
        cost_blocks=COSTS,
        required_wrench=h,
        arm_names=("a", "b", "c"),
        internal_wrench=internal,
    )


def grasp_matrix() -> np.ndarray:
    """B = [B_1 … B_n], B_i = [[I, 0], [[r_i]×, I]] (the arm's wrench at its grapple, moved to
    the CoM at the origin)."""
    blocks = []
    for r in POSITIONS:
        cross = np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])
        blocks.append(np.block([[np.eye(3), np.zeros((3, 3))], [cross, np.eye(3)]]))
    return np.hstack(blocks)


def oracle_distribution() -> np.ndarray:
    b = grasp_matrix()
    c_inv = np.linalg.inv(np.zeros((18, 18)) + _block_diag(COSTS))
    return np.asarray(c_inv @ b.T @ np.linalg.inv(b @ c_inv @ b.T))


def _block_diag(blocks: np.ndarray) -> np.ndarray:
    out = np.zeros((6 * len(blocks), 6 * len(blocks)))
    for k, block in enumerate(blocks):
        out[6 * k : 6 * k + 6, 6 * k : 6 * k + 6] = block
    return out


def test_the_closed_form_reports_its_residual_and_its_cross_check() -> None:
    phi = oracle_distribution() @ H
    result = allocate(problem(), SolveOptions(cross_check=True))
    assert (result.status, result.method) == ("optimal", "closed_form")
    np.testing.assert_allclose(np.asarray(result.wrenches).reshape(-1), phi, rtol=1e-10)
    assert result.residual == pytest.approx(float(np.max(np.abs(grasp_matrix() @ phi - H))),
                                            abs=1e-12)  # fmt: skip
    check = result.cross_check
    name = default_cross_check_solver()
    assert check is not None and name is not None
    assert (check.solver, check.agrees) == (name, True)
    assert check.tolerance == cross_check_tolerance(name) * float(np.max(np.abs(phi)))
    assert 0.0 <= check.max_abs_diff <= check.tolerance
    assert result.distribution is None
    without = allocate(problem(), SolveOptions())
    assert without.cross_check is None


def test_the_qp_route_gives_the_closed_form_with_its_residual_and_distribution() -> None:
    d = oracle_distribution()
    phi = d @ H
    result = allocate(problem(), SolveOptions(method="qp", return_distribution=True))
    assert result.status == "optimal" and result.method in SOLVERS
    wrenches = np.asarray(result.wrenches)
    assert wrenches.shape == (3, 6)
    np.testing.assert_allclose(wrenches.reshape(-1), phi, rtol=1e-7, atol=1e-8)
    residual = float(np.max(np.abs(grasp_matrix() @ wrenches.reshape(-1) - H)))
    assert isinstance(result.residual, float)
    assert result.residual == pytest.approx(residual, abs=1e-12)
    assert result.cost == pytest.approx(float(wrenches.reshape(-1) @ _block_diag(COSTS)
                                              @ wrenches.reshape(-1)), rel=1e-12)  # fmt: skip
    np.testing.assert_allclose(np.asarray(result.distribution).reshape(18, 6), d, rtol=1e-9)
    assert result.cross_check is None
    assert allocate(problem(), SolveOptions(method="qp")).distribution is None


def test_the_qp_routes_cross_check_is_the_closed_form_at_a_relative_tolerance() -> None:
    result = allocate(problem(), SolveOptions(method="qp", solver="daqp", cross_check=True))
    check = result.cross_check
    assert check is not None
    phi = oracle_distribution() @ H
    assert (check.solver, check.agrees, result.status) == ("closed_form", True, "optimal")
    assert check.tolerance == pytest.approx(cross_check_tolerance("daqp") * np.max(np.abs(phi)),
                                            rel=1e-12)  # fmt: skip
    assert check.max_abs_diff == pytest.approx(
        float(np.max(np.abs(np.asarray(result.wrenches).reshape(-1) - phi))), abs=1e-12
    )


def test_a_zero_answer_is_cross_checked_on_the_unit_scale() -> None:
    """h = 0 and no squeeze: φ = 0, so the relative tolerance is taken on the unit (1), not 0."""
    result = allocate(problem(h=np.zeros(6)), SolveOptions(method="qp", solver="daqp",
                                                          cross_check=True))  # fmt: skip
    check = result.cross_check
    assert check is not None
    assert check.tolerance == cross_check_tolerance("daqp")
    np.testing.assert_array_equal(np.asarray(result.wrenches), np.zeros((3, 6)))


@dataclass
class GivesUp:
    """A backend that finds nothing (a library that gave up)."""

    name: str = "gives_up"
    supports_cones: bool = False

    def solve(self, program: QuadraticProgram) -> QPSolution:
        return QPSolution(self.name, None, False, "gave up", 0.0)


@dataclass
class Misses:
    """A backend that claims DAQP's answer moved by 1e-3 N everywhere (off B·φ = h, not
    certified)."""

    name: str = "misses"
    supports_cones: bool = False

    def solve(self, program: QuadraticProgram) -> QPSolution:
        solution = SOLVERS["daqp"].solve(program)
        assert solution.x is not None
        return QPSolution(self.name, solution.x + 1e-3, True, "solved", 0.0)


def test_the_fallback_names_each_solver_that_failed_and_why(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setitem(SOLVERS, "gives_up", GivesUp())
    monkeypatch.setitem(SOLVERS, "misses", Misses())
    monkeypatch.setattr(allocator, "CROSS_CHECK_PREFERENCE", ("gives_up", "misses", "daqp"))
    result = allocate(problem(), SolveOptions(method="qp"))
    assert result.method == "daqp"
    assert [(d.code, d.message) for d in result.diagnostics] == [
        ("solver_fallback",
         "answered by daqp after: gives_up: gave up; misses: solved, but optimality not "
         "certified (primal 0.0031, stationarity 0.00039, gap 0; tolerance 1e-06)"),
    ]  # fmt: skip


def test_when_every_solver_fails_the_error_names_them_all(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(SOLVERS, "gives_up", GivesUp())
    monkeypatch.setattr(allocator, "CROSS_CHECK_PREFERENCE", ("gives_up",))
    with pytest.raises(SolverFailed) as raised:
        allocate(problem(), SolveOptions(method="qp"))
    assert raised.value.message == "no solver produced a valid answer (gives_up: gave up)"


def test_without_solvers_the_qp_route_and_the_cross_check_are_refused_at_their_options(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    for name in list(SOLVERS):
        monkeypatch.delitem(SOLVERS, name)
    with pytest.raises(InvalidRequest) as raised:
        allocate(problem(), SolveOptions(method="qp"))
    assert (raised.value.message, raised.value.path) == (
        "no QP solver is installed",
        "/options/solver",
    )
    with pytest.raises(InvalidRequest) as raised:
        allocate(problem(), SolveOptions(cross_check=True))
    assert (raised.value.message, raised.value.path) == (
        "no solver is installed for the cross-check",
        "/options/cross_check",
    )
