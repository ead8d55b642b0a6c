"""A solver that raises or returns garbage is caught: fallback or solver_failed, never a wrong φ."""

from __future__ import annotations

import json
from dataclasses import dataclass

import numpy as np
import pytest

from allocsvc import solvers
from allocsvc.allocation import SolveOptions, allocate
from allocsvc.codec.dispatch import handle_payload
from allocsvc.codec.operations import OperationContext
from allocsvc.core import solve_closed_form
from allocsvc.errors import SolverFailed
from allocsvc.solvers import QPSolution, QuadraticProgram

from ..random_problems import random_problem


@dataclass
class RaisingBackend:
    """Raises inside its solve, as a crashing native solver binding would."""

    name: str = "raising"
    supports_cones: bool = False

    def solve(self, program: QuadraticProgram) -> QPSolution:
        raise RuntimeError("segfault-like failure inside the solver")


@dataclass
class GarbageBackend:
    """Claims success with a wrong answer."""

    name: str = "garbage"
    supports_cones: bool = False

    def solve(self, program: QuadraticProgram) -> QPSolution:
        return QPSolution(self.name, np.full(program.P.shape[0], 3.0), True, "solved", 0.0)


@pytest.fixture
def faulty_solvers(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(solvers.SOLVERS, "garbage", GarbageBackend())
    monkeypatch.setitem(solvers.SOLVERS, "raising", RaisingBackend())


@pytest.mark.usefixtures("faulty_solvers")
@pytest.mark.parametrize("broken", ["garbage", "raising"])
def test_automatic_choice_falls_back_past_a_broken_solver(
    broken: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr("allocsvc.allocation.allocator.CROSS_CHECK_PREFERENCE", (broken, "daqp"))
    problem = random_problem(np.random.default_rng(0), 2)
    result = allocate(problem, SolveOptions(method="qp"))
    assert result.method == "daqp"
    assert [d.code for d in result.diagnostics] == ["solver_fallback"]
    assert broken in result.diagnostics[0].message
    assert result.wrenches is not None
    np.testing.assert_allclose(result.wrenches, solve_closed_form(problem).wrenches, atol=1e-7)


@pytest.mark.usefixtures("faulty_solvers")
@pytest.mark.parametrize("broken", ["garbage", "raising"])
def test_a_named_broken_solver_is_solver_failed(broken: str) -> None:
    """A named solver is used alone: its failure is reported, not papered over."""
    problem = random_problem(np.random.default_rng(0), 2)
    with pytest.raises(SolverFailed) as info:
        allocate(problem, SolveOptions(method="qp", solver=broken))
    assert broken in info.value.message


@pytest.mark.usefixtures("faulty_solvers")
def test_only_garbage_available_is_solver_failed(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr("allocsvc.allocation.allocator.CROSS_CHECK_PREFERENCE", ("garbage",))
    problem = random_problem(np.random.default_rng(1), 3)
    with pytest.raises(SolverFailed) as info:
        allocate(problem, SolveOptions(method="qp", solver="garbage"))
    # Its claim of success is measured: the answer is neither feasible nor optimal.
    assert "optimality not certified" in info.value.message


@pytest.mark.usefixtures("faulty_solvers")
def test_garbage_cross_check_is_never_silent() -> None:
    problem = random_problem(np.random.default_rng(2), 2)
    result = allocate(problem, SolveOptions(cross_check=True, cross_check_solver="garbage"))
    assert result.status == "cross_check_failed"
    assert result.cross_check is not None and not result.cross_check.agrees


@pytest.mark.usefixtures("faulty_solvers")
def test_solver_failed_reaches_the_wire(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr("allocsvc.allocation.allocator.CROSS_CHECK_PREFERENCE", ("garbage",))
    request = {
        "load": {"mass": 1.0, "inertia": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]},
        "arms": [{"name": "a", "grapple": {}}],
        "options": {"method": "qp", "solver": "garbage"},
    }
    outcome = handle_payload("solve", json.dumps(request).encode(), OperationContext())
    assert not outcome.ok
    assert json.loads(outcome.body)["error"]["code"] == "solver_failed"


def test_deadline_cuts_late_work_and_spares_others() -> None:
    """options.deadline_ms: an item past its deadline fails alone, with solver_failed."""
    base = {
        "load": {"mass": 1.0, "inertia": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]},
        "arms": [{"name": "a", "grapple": {}}],
    }
    slow = {**base, "options": {"method": "qp", "solver": "cvxpy", "deadline_ms": 1e-3}}
    relaxed = {**base, "options": {"deadline_ms": 60_000}}
    outcome = handle_payload(
        "solve", json.dumps([slow, relaxed, base]).encode(), OperationContext()
    )
    replies = json.loads(outcome.body)
    assert replies[0]["error"]["code"] == "solver_failed"
    assert replies[0]["error"]["path"] == "/options/deadline_ms"
    assert "deadline" in replies[0]["error"]["message"]
    assert replies[1]["status"] == "optimal" and replies[2]["status"] == "optimal"
    single = handle_payload("solve", json.dumps(slow).encode(), OperationContext())
    assert not single.ok and json.loads(single.body)["error"]["code"] == "solver_failed"


def test_a_merely_feasible_least_squares_answer_is_never_called_optimal(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Every allocation solve fails and stage 2 (the cheapest φ at the closest wrench) finds
    nothing: stage 1's φ reaches h but minimises nothing, so the answer is solver_failed, not
    that φ as optimal (it once was: 1008993 N where normal_min = 1e6 N was the optimum)."""
    from allocsvc.allocation.limits import allocate as limits_allocate
    from allocsvc.allocation.limits import allocate_with_limits

    from ..limits.problems import random_limited_problem

    problem, _ = random_limited_problem(np.random.default_rng(7), 3, "cone")
    real_closest = limits_allocate.closest_wrench

    def stage1_only(prepared, h, q, stage1, stage2, unit=None):  # type: ignore[no-untyped-def]
        return real_closest(prepared, h, q, stage1, [], unit)

    monkeypatch.setattr(limits_allocate, "_first_good", lambda *args: (None, ""))
    monkeypatch.setattr(limits_allocate, "closest_wrench", stage1_only)
    with pytest.raises(SolverFailed):
        allocate_with_limits(problem)
