"""Every installed solver that can take a limited problem, compared; cone handling; choice rules.

Per solver, the answer must agree with cvxpy's independent formulation (Clarabel at 1e-10) to
limits_cross_check_tolerance(solver) · max(1, max|φ|) — the figures of allocsvc/tolerances.py,
which this test measured — plus the reference's own error (5e-8 on linear limits, 2e-6 on
cones). Every returned answer has already passed allocsvc's own check (limits to 1e-7 relative,
B φ = h); a solver whose answer fails it is refused with solver_failed. The only solver allowed
to be refused here is cvxpy on linear limits: at its default gap 1e-8 it breaks limits by up to
1e-4 N (measured), which the check rightly rejects.
"""

from __future__ import annotations

import json

import cvxpy as cp
import numpy as np
import pytest

from allocsvc.allocation import SolveOptions
from allocsvc.allocation.limits import allocate_with_limits
from allocsvc.allocation.limits.solver_choice import solver_chain
from allocsvc.allocation.limits.verification import scale_of
from allocsvc.codec.dispatch import handle_payload
from allocsvc.codec.operations import OperationContext
from allocsvc.errors import InvalidRequest, SolverFailed
from allocsvc.solvers import SOLVERS, available_solvers
from allocsvc.solvers.quadratic_program import QuadraticProgram, SecondOrderCone
from allocsvc.tolerances import limits_cross_check_tolerance

from .problems import CONE_KINDS, KINDS, cvxpy_reference, random_limited_problem

REFERENCE_ERROR = {False: 5e-8, True: 2e-6}
"""cvxpy's own error on these problems (linear limits, cones), relative."""

MAY_BE_REFUSED = {("cvxpy", False)}


def _problems() -> list[tuple[str, object, np.ndarray]]:
    rng = np.random.default_rng(77)
    out = []
    for kind in KINDS:
        for trial in range(2):
            problem, _ = random_limited_problem(rng, int(rng.integers(2, 9)), kind, trial == 1)
            reference = cvxpy_reference(problem)
            assert reference is not None
            out.append((kind, problem, reference))
    return out


PROBLEMS = _problems()


@pytest.mark.parametrize("solver", available_solvers())
def test_every_solver_that_can_take_the_problem_agrees(solver: str) -> None:
    backend = SOLVERS[solver]
    compared = 0
    for kind, problem, reference in PROBLEMS:
        cones = kind in CONE_KINDS
        options = SolveOptions(solver=solver)
        if cones and not backend.supports_cones:
            with pytest.raises(InvalidRequest) as refused:
                allocate_with_limits(problem, options)  # type: ignore[arg-type]
            assert refused.value.path == "/options/solver"
            continue
        try:
            allocation = allocate_with_limits(problem, options)  # type: ignore[arg-type]
        except SolverFailed:
            assert (solver, cones) in MAY_BE_REFUSED, (solver, kind)
            continue
        assert allocation.status == "optimal" and allocation.method == solver
        assert allocation.wrenches is not None
        phi = allocation.wrenches.reshape(-1)
        tolerance = limits_cross_check_tolerance(solver) + REFERENCE_ERROR[cones]
        scale = max(1.0, float(np.max(np.abs(reference))))
        assert np.max(np.abs(phi - reference)) <= tolerance * scale, (solver, kind)
        compared += 1
    assert compared >= 6, f"{solver} compared on too few problems"


@pytest.mark.parametrize("kind", ["pyramid", "cone", "mixed", "force_box_load"])
def test_cross_check_agrees_with_the_stated_tolerance(kind: str) -> None:
    rng = np.random.default_rng(KINDS.index(kind) + 300)
    problem, _ = random_limited_problem(rng, 4, kind)
    allocation = allocate_with_limits(problem, SolveOptions(cross_check=True))
    check = allocation.cross_check
    assert check is not None and allocation.status == "optimal"
    assert allocation.wrenches is not None
    assert check.solver != allocation.method
    assert check.agrees, check
    expected = max(
        limits_cross_check_tolerance(check.solver),
        limits_cross_check_tolerance(allocation.method),
    ) * scale_of(problem.required_wrench, allocation.wrenches.reshape(-1))
    assert check.tolerance == pytest.approx(expected)


def test_a_disagreeing_cross_check_is_never_silent(monkeypatch: pytest.MonkeyPatch) -> None:
    rng = np.random.default_rng(301)
    problem, _ = random_limited_problem(rng, 3, "pyramid")

    class Off:
        name = "quadprog"
        supports_cones = False

        def solve(self, program: QuadraticProgram) -> object:
            true = SOLVERS["daqp"].solve(program)
            assert true.x is not None
            return type(true)("quadprog", true.x + 1e-3, True, "solved", 0.0)

    monkeypatch.setitem(SOLVERS, "quadprog", Off())
    allocation = allocate_with_limits(problem, SolveOptions(cross_check=True))
    assert allocation.cross_check is not None and not allocation.cross_check.agrees
    assert allocation.status == "cross_check_failed"


def test_solver_choice_rules() -> None:
    assert solver_chain(needs_cones=False, requested=None)[0] == "daqp"
    assert solver_chain(needs_cones=True, requested=None)[0] == "clarabel_socp"
    assert solver_chain(needs_cones=True, requested="cvxpy") == ["cvxpy"]
    with pytest.raises(InvalidRequest) as error:
        solver_chain(needs_cones=True, requested="daqp")
    assert error.value.path == "/options/solver" and "cone" in error.value.message
    with pytest.raises(InvalidRequest) as missing:
        solver_chain(needs_cones=False, requested="no-such-solver")
    assert missing.value.path == "/options/solver"


def test_a_qp_solver_asked_for_a_cone_problem_is_an_invalid_request_on_the_wire() -> None:
    request = {
        "load": {},
        "required_wrench": {"force": [0, 0, 10.0], "torque": [0, 0, 0]},
        "arms": [
            {"name": "a", "grapple": {}, "limits": {"force_norm_max": 20.0}},
        ],
        "options": {"solver": "quadprog"},
    }
    outcome = handle_payload("solve", json.dumps(request).encode(), OperationContext())
    error = json.loads(outcome.body)["error"]
    assert not outcome.ok
    assert error["code"] == "invalid_request" and error["path"] == "/options/solver"


def test_clarabel_socp_states_cones_with_offsets_like_cvxpy() -> None:
    """Random SOCPs ‖Mx + c‖ ≤ aᵀx + d (nonzero c, d), equality and inequality rows, vs cvxpy."""
    rng = np.random.default_rng(302)
    for _ in range(10):
        size = int(rng.integers(3, 9))
        anchor = rng.normal(size=size)  # a strictly feasible point
        cones = []
        for _ in range(int(rng.integers(1, 4))):
            m = rng.normal(size=(int(rng.integers(1, 4)), size))
            c = rng.normal(size=m.shape[0])
            a = rng.normal(size=size)
            d = float(np.linalg.norm(m @ anchor + c) - a @ anchor + rng.uniform(0.1, 1.0))
            cones.append(SecondOrderCone(m, c, a, d))
        g = rng.normal(size=(2, size))
        a_eq = rng.normal(size=(1, size))
        program = QuadraticProgram(
            P=2.0 * np.eye(size),
            q=rng.normal(size=size) * 5.0,
            A=a_eq,
            b=a_eq @ anchor,
            G=g,
            h=g @ anchor + 0.5,
            cones=tuple(cones),
        )
        ours = SOLVERS["clarabel_socp"].solve(program)
        x = cp.Variable(size)
        constraints = [a_eq @ x == a_eq @ anchor, g @ x <= g @ anchor + 0.5]
        constraints += [
            cp.norm(c.matrix @ x + c.offset) <= c.direction @ x + c.bound for c in cones
        ]
        reference = cp.Problem(cp.Minimize(cp.sum_squares(x) + program.q @ x), constraints)
        reference.solve(solver=cp.CLARABEL, tol_gap_abs=1e-10, tol_gap_rel=1e-10, tol_feas=1e-10)
        assert ours.x is not None
        # Two interior-point answers on cone boundaries: ≈ 1e-6 apart (a sign slip in the
        # offsets moves x by O(1)); their objective values agree far tighter.
        np.testing.assert_allclose(ours.x, x.value, atol=2e-5)
        value = float(ours.x @ ours.x + program.q @ ours.x)
        assert value == pytest.approx(reference.value, rel=1e-8, abs=1e-8)


def test_a_crashing_or_malformed_solver_never_takes_the_request_down(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    class Raising:
        name = "daqp"
        supports_cones = False

        def solve(self, program: QuadraticProgram) -> object:
            raise RuntimeError("native crash")

    class Malformed(Raising):
        def solve(self, program: QuadraticProgram) -> object:
            return type(SOLVERS["quadprog"].solve(program))("daqp", np.ones(3), True, "ok", 0.0)

    rng = np.random.default_rng(303)
    problem, _ = random_limited_problem(rng, 3, "pyramid")
    reference = cvxpy_reference(problem)
    assert reference is not None
    for broken in (Raising(), Malformed()):
        with monkeypatch.context() as patch:
            patch.setitem(SOLVERS, "daqp", broken)
            # No session either: the registry's (broken) daqp is what gets called.
            patch.setattr(
                "allocsvc.allocation.limits.stream_cache._session_factory", lambda solver: None
            )
            allocation = allocate_with_limits(problem)
            assert allocation.method == "quadprog" and allocation.wrenches is not None
            assert np.max(np.abs(allocation.wrenches.reshape(-1) - reference)) < 1e-6 * np.max(
                np.abs(reference)
            )
            with pytest.raises(SolverFailed):
                allocate_with_limits(problem, SolveOptions(solver="daqp"))
