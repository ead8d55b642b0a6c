"""What a limited solve reports on its less common paths: failed checks, fallbacks, refusals.

Each case is a problem solved by hand (the two-arm squeeze grasp of `test_limits_infeasible`, one
arm under a task-frame box) and the reply is asserted in full: status, method, the cross-check's
fields, each diagnostic's code and message, the error's message and pointer. A solver that fails
is a stand-in registered under a backend's name only where no real library fails on demand; the
others stay the real ones, and every answer is checked against the hand solution.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np
import pytest

from allocsvc.allocation import SolveOptions
from allocsvc.allocation.limits import ArmLimits, FrictionLimits, allocate_with_limits
from allocsvc.allocation.limits.stream_cache import PreparedProblem, StreamCache
from allocsvc.codec.dispatch import handle_payload
from allocsvc.codec.operations import OperationContext
from allocsvc.core.distribution import distribution_blocks
from allocsvc.core.grasp import grasp_blocks
from allocsvc.core.problem import AllocationProblem
from allocsvc.errors import InvalidRequest, SolverFailed
from allocsvc.solvers import SOLVERS
from allocsvc.solvers.quadratic_program import QuadraticProgram
from allocsvc.solvers.solution import QPSolution
from allocsvc.tolerances import (
    ACTIVE_TOLERANCE,
    FAST_PATH_TOLERANCE,
    REMAINDER_CROSS_CHECK_TOLERANCE,
    limits_cross_check_tolerance,
)

from .problems import cvxpy_reference
from .test_limits_infeasible import WEIGHT, squeeze_grasp

LEAST_SQUARES = SolveOptions(on_infeasible="least_squares")


@dataclass
class NoAnswer:
    """A backend that returns no answer (as a library that gave up would)."""

    name: str
    supports_cones: bool = True

    def solve(self, program: QuadraticProgram) -> QPSolution:
        return QPSolution(self.name, None, False, "gave up", 0.0)


@dataclass
class Refusing:
    """The real backend `inner`, except on the programs `refuses` picks: no answer for those."""

    name: str
    inner: object
    refuses: Callable[[QuadraticProgram], bool]
    supports_cones: bool = True

    def solve(self, program: QuadraticProgram) -> QPSolution:
        if self.refuses(program):
            return QPSolution(self.name, None, False, "refused", 0.0)
        return self.inner.solve(program)  # type: ignore[attr-defined, no-any-return]


@pytest.fixture
def no_sessions(monkeypatch: pytest.MonkeyPatch) -> Iterator[None]:
    """Every solve goes to the registry's backend (the stream cache's DAQP and Clarabel sessions
    would otherwise answer for `daqp` and `clarabel_socp` whatever the registry holds)."""
    monkeypatch.setattr(PreparedProblem, "solve", lambda self, kind, solver, program: None)
    yield


def one_arm_box(force_max: float = 10.0, weight: float = 100.0) -> AllocationProblem:
    """One arm at the CoM, |f| ≤ force_max per task axis, asked for f_z = weight: infeasible
    beyond force_max, the closest wrench f = (0, 0, force_max)."""
    return AllocationProblem(
        grasp_blocks=grasp_blocks(np.zeros((1, 3)), np.zeros(3)),
        cost_blocks=np.eye(6)[None],
        required_wrench=np.array([0.0, 0.0, weight, 0.0, 0.0, 0.0]),
        arm_names=("a",),
        limits=(ArmLimits(frame="task", force_max=np.full(3, force_max)),),
    )


def two_arm_pyramid(normal_min: float = 0.0, weight: float = WEIGHT) -> AllocationProblem:
    """The squeeze grasp with a friction pyramid (linear limits, μ = 0.5, no normal_max) and h
    = (0, 0, weight): each arm lifts weight/2 and must press weight (μ f_n ≥ weight/2)."""
    problem = squeeze_grasp(mu=0.5, normal_max=1e3, model="pyramid")
    limits = tuple(
        ArmLimits(
            rotation_grapple_to_task=lim.rotation_grapple_to_task,
            friction=FrictionLimits(mu=0.5, normal_min=normal_min, model="pyramid"),
        )
        for lim in problem.limits or ()
    )
    return AllocationProblem(
        grasp_blocks=problem.grasp_blocks,
        cost_blocks=problem.cost_blocks,
        required_wrench=np.array([0.0, 0.0, weight, 0.0, 0.0, 0.0]),
        arm_names=problem.arm_names,
        limits=limits,
    )


def assert_optimum(problem: AllocationProblem, wrenches: np.ndarray | None) -> None:
    """φ is cvxpy's optimum of the same limits stated from the fields (`problems`)."""
    assert wrenches is not None
    reference = cvxpy_reference(problem)
    assert reference is not None
    scale = float(np.abs(problem.required_wrench).max())
    np.testing.assert_allclose(wrenches.reshape(-1), reference, rtol=0, atol=1e-6 * scale)


# --- the cross-check of an infeasible answer ------------------------------------------------


@pytest.mark.parametrize("on_infeasible", ["least_squares", "report"])
def test_an_infeasible_cross_check_whose_solver_finds_nothing_fails(
    on_infeasible: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The remainder is confirmed by a second conic solver (cvxpy after Clarabel): when it finds
    no closest wrench, nothing confirms the answer, so the check fails — status
    cross_check_failed, the difference unknown (NaN), the tolerance the one that would apply."""
    monkeypatch.setitem(SOLVERS, "cvxpy", NoAnswer("cvxpy"))
    options = SolveOptions(cross_check=True, on_infeasible=on_infeasible)  # type: ignore[arg-type]
    allocation = allocate_with_limits(squeeze_grasp(0.5, 50.0), options, cache=StreamCache())
    assert (allocation.status, allocation.method) == ("cross_check_failed", "clarabel_socp")
    check = allocation.cross_check
    assert check is not None and (check.solver, check.agrees) == ("cvxpy", False)
    assert math.isnan(check.max_abs_diff)
    assert check.tolerance == REMAINDER_CROSS_CHECK_TOLERANCE * WEIGHT
    assert [d.code for d in allocation.diagnostics] == ["infeasible"]
    if on_infeasible == "report":
        assert allocation.wrenches is None
    else:  # the least-squares answer is kept: what the primary solver found
        assert allocation.wrenches is not None
        np.testing.assert_allclose(allocation.wrenches[:, 2], [25.0, 25.0], rtol=1e-6)


def test_on_the_wire_the_unconfirmed_remainder_is_cross_check_failed_with_no_difference(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """The squeeze grasp as a client sends it (grapple +z into the load: a quarter turn about
    ∓x); the difference is null, as JSON has no NaN."""
    monkeypatch.setitem(SOLVERS, "cvxpy", NoAnswer("cvxpy"))
    half = math.sqrt(0.5)
    arms = [
        {
            "name": name,
            "grapple": {"position": [0, side * 0.2, 0], "orientation": [half, side * half, 0, 0]},
            "limits": {"friction": {"mu": 0.5, "normal_max": 50.0}},
        }
        for name, side in (("left", 1.0), ("right", -1.0))
    ]
    request = {
        "load": {},
        "required_wrench": {"force": [0, 0, WEIGHT], "torque": [0, 0, 0]},
        "arms": arms,
        "options": {"cross_check": True, "on_infeasible": "least_squares"},
    }
    outcome = handle_payload("solve", json.dumps(request).encode(), OperationContext())
    reply = json.loads(outcome.body)
    assert reply["status"] == "cross_check_failed"
    assert reply["cross_check"] == {
        "solver": "cvxpy",
        "max_abs_diff": None,
        "tolerance": pytest.approx(REMAINDER_CROSS_CHECK_TOLERANCE * WEIGHT, rel=1e-12),
        "agrees": False,
    }


def test_an_optimal_cross_check_whose_solver_finds_nothing_fails(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """The named check solver gives up: cross_check_failed with the answer kept, NaN, and the
    looser of the two solvers' tolerances times the problem's size max(max|h|, max|φ|)."""
    monkeypatch.setitem(SOLVERS, "quadprog", NoAnswer("quadprog", supports_cones=False))
    problem = two_arm_pyramid()
    options = SolveOptions(cross_check=True, cross_check_solver="quadprog")
    allocation = allocate_with_limits(problem, options, cache=StreamCache())
    assert (allocation.status, allocation.method) == ("cross_check_failed", "daqp")
    assert allocation.wrenches is not None
    assert_optimum(problem, allocation.wrenches)
    check = allocation.cross_check
    assert check is not None and (check.solver, check.agrees) == ("quadprog", False)
    assert math.isnan(check.max_abs_diff)
    relative = max(limits_cross_check_tolerance("quadprog"), limits_cross_check_tolerance("daqp"))
    size = max(WEIGHT, float(np.abs(allocation.wrenches).max()))  # max(max|h|, max|φ|)
    assert check.tolerance == pytest.approx(relative * size, rel=1e-12)


# --- the least-squares answer and its diagnostics --------------------------------------------


def test_the_least_squares_answer_states_its_miss_cost_and_binding_limits() -> None:
    """Each arm lifts at most μ·normal_max = 25 N: 48.1 N missing; φ = (0, ±50, 25) per arm,
    cost Σ|φ|² = 2 · (50² + 25²) = 6250; only the "infeasible" diagnostic."""
    allocation = allocate_with_limits(squeeze_grasp(0.5, 50.0), LEAST_SQUARES, cache=StreamCache())
    assert (allocation.status, allocation.method) == ("infeasible", "clarabel_socp")
    assert [d.code for d in allocation.diagnostics] == ["infeasible"]
    assert allocation.diagnostics[0].message == (
        "no phi satisfies B phi = h within the limits; the closest achievable net wrench misses "
        "h by 48.1 (2-norm, N and N m); binding there: left: normal_max/friction_cone, "
        "right: normal_max/friction_cone"
    )
    assert allocation.cost == pytest.approx(6250.0, rel=1e-6)
    assert allocation.residual == pytest.approx(WEIGHT - 50.0, rel=1e-7)


def test_reported_infeasibility_names_the_solver_that_established_it() -> None:
    """Linear limits: DAQP's exact stage 1 decides, and the report (no wrenches) says so."""
    allocation = allocate_with_limits(one_arm_box(), cache=StreamCache())
    assert (allocation.status, allocation.method, allocation.wrenches) == (
        "infeasible", "daqp", None,
    )  # fmt: skip
    assert (allocation.cost, allocation.residual, allocation.active_limits) == (None, None, ((),))
    assert [d.message for d in allocation.diagnostics] == [
        "no phi satisfies B phi = h within the limits; the closest achievable net wrench misses "
        "h by 90 (2-norm, N and N m); binding there: a: force_max.z"
    ]


def test_a_failed_cheapest_stage_keeps_the_closest_answer_and_says_why(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """The named solver (for the allocation and stage 2) gives up; DAQP's stage 1 still finds
    the closest wrench f = (0, 0, 10): its φ is returned, not minimised, with both reasons."""
    monkeypatch.setitem(SOLVERS, "quadprog", NoAnswer("quadprog", supports_cones=False))
    options = SolveOptions(solver="quadprog", on_infeasible="least_squares")
    allocation = allocate_with_limits(one_arm_box(), options, cache=StreamCache())
    assert (allocation.status, allocation.method) == ("infeasible", "daqp")
    assert [(d.code, d.message) for d in allocation.diagnostics] == [
        (
            "infeasible",
            "no phi satisfies B phi = h within the limits; the closest achievable net wrench "
            "misses h by 90 (2-norm, N and N m); binding there: a: force_max.z",
        ),
        (
            "least_squares_cost_not_minimised",
            "the closest wrench was found but minimising the cost at it failed: "
            "quadprog (stage 2): gave up",
        ),
    ]
    assert allocation.wrenches is not None and allocation.unallocated_wrench is not None
    np.testing.assert_allclose(allocation.wrenches[0, :3], [0.0, 0.0, 10.0], atol=1e-9)
    np.testing.assert_allclose(allocation.unallocated_wrench, [0, 0, 90.0, 0, 0, 0], atol=1e-9)
    phi = allocation.wrenches.reshape(-1)
    assert allocation.cost == pytest.approx(float(phi @ phi), rel=1e-12)


def test_infeasibility_no_solver_can_establish_is_solver_failed(
    monkeypatch: pytest.MonkeyPatch, no_sessions: None
) -> None:
    """Both conic solvers give up on the allocation and on the closest wrench: nothing says
    whether the problem is infeasible, so it is an error naming each attempt."""
    monkeypatch.setitem(SOLVERS, "clarabel_socp", NoAnswer("clarabel_socp"))
    monkeypatch.setitem(SOLVERS, "cvxpy", NoAnswer("cvxpy"))
    with pytest.raises(SolverFailed) as info:
        allocate_with_limits(squeeze_grasp(0.5, 50.0), cache=StreamCache())
    assert info.value.message == (
        "infeasibility could not be established: no solver could solve the closest-wrench "
        "problem: clarabel_socp: gave up; cvxpy: gave up"
    )


# --- fallbacks along the chain ---------------------------------------------------------------


def has_equalities(program: QuadraticProgram) -> bool:
    """The allocation program (B φ = h); the least-squares stages have none."""
    return program.A is not None


def test_the_fallback_answer_is_the_next_solver_s_own(
    monkeypatch: pytest.MonkeyPatch, no_sessions: None
) -> None:
    """DAQP and quadprog give up, piqp answers the allocation but refuses stage 2's program: the
    answer is piqp's (method piqp), not stage 2's (proxqp's), and it is the optimum."""
    monkeypatch.setitem(SOLVERS, "daqp", NoAnswer("daqp", supports_cones=False))
    monkeypatch.setitem(SOLVERS, "quadprog", NoAnswer("quadprog", supports_cones=False))
    piqp = Refusing("piqp", SOLVERS["piqp"], lambda p: not has_equalities(p), False)
    monkeypatch.setitem(SOLVERS, "piqp", piqp)
    problem = two_arm_pyramid()
    allocation = allocate_with_limits(problem, cache=StreamCache())
    assert (allocation.status, allocation.method) == ("optimal", "piqp")
    assert [(d.code, d.message) for d in allocation.diagnostics] == [
        ("solver_fallback", "answered by piqp after: daqp: gave up; quadprog: gave up"),
    ]
    assert_optimum(problem, allocation.wrenches)


def only(monkeypatch: pytest.MonkeyPatch, backends: dict[str, object]) -> None:
    """Make `backends` the whole registry for this test."""
    for name in list(SOLVERS):
        if name not in backends:
            monkeypatch.delitem(SOLVERS, name)
    for name, backend in backends.items():
        monkeypatch.setitem(SOLVERS, name, backend)


def test_stage_two_s_certified_answer_stands_in_when_every_allocation_solve_fails(
    monkeypatch: pytest.MonkeyPatch, no_sessions: None
) -> None:
    """Only DAQP and Clarabel, both refusing the allocation program: the cheapest φ at the
    closest wrench (which here reaches h) is certified and returned, by stage 2's solver."""
    real = {name: SOLVERS[name] for name in ("daqp", "clarabel_socp")}
    only(monkeypatch, {
        "daqp": Refusing("daqp", real["daqp"], has_equalities, False),
        "clarabel_socp": Refusing("clarabel_socp", real["clarabel_socp"], has_equalities),
    })  # fmt: skip
    problem = two_arm_pyramid()
    allocation = allocate_with_limits(problem, cache=StreamCache())
    assert (allocation.status, allocation.method) == ("optimal", "daqp")
    assert [(d.code, d.message) for d in allocation.diagnostics] == [
        ("solver_fallback", "answered by daqp after: daqp: refused; clarabel_socp: refused"),
    ]
    assert_optimum(problem, allocation.wrenches)


def test_a_feasible_problem_no_solver_answers_is_solver_failed_naming_every_attempt(
    monkeypatch: pytest.MonkeyPatch, no_sessions: None
) -> None:
    """Only DAQP, which solves stage 1's QP form (singular P) and nothing else: the problem is
    known feasible, yet nothing minimised the cost, so no answer — an error with each attempt."""
    daqp = SOLVERS["daqp"]

    def definite(program: QuadraticProgram) -> bool:
        eigenvalues = np.linalg.eigvalsh(program.P)
        return bool(eigenvalues.min() > 1e-9 * eigenvalues.max())

    only(monkeypatch, {"daqp": Refusing("daqp", daqp, definite, False)})
    with pytest.raises(SolverFailed) as info:
        allocate_with_limits(two_arm_pyramid(), cache=StreamCache())
    assert info.value.message == (
        "no solver found an answer that satisfies the limits and B phi = h "
        "(daqp: refused; daqp (stage 2): refused)"
    )


# --- what the reply carries besides φ ------------------------------------------------------


@pytest.mark.parametrize("fast", [True, False], ids=["fast_path", "solver"])
def test_the_distribution_is_returned_when_asked(fast: bool) -> None:
    """D of eq. 24b, (6n × 6) as rows of 6, from the fast path (a box the closed form keeps)
    and from the solver (the pyramid grasp); without the option, none."""
    problem = one_arm_box(force_max=200.0) if fast else two_arm_pyramid()
    options = SolveOptions(return_distribution=True)
    allocation = allocate_with_limits(problem, options, cache=StreamCache())
    assert allocation.status == "optimal" and allocation.distribution is not None
    assert (allocation.method == "closed_form") == fast
    expected = distribution_blocks(problem.grasp_blocks, problem.cost_blocks).reshape(-1, 6)
    np.testing.assert_allclose(allocation.distribution, expected, rtol=1e-12, atol=1e-15)
    assert allocate_with_limits(problem, cache=StreamCache()).distribution is None


def test_method_closed_form_is_refused_with_its_reason() -> None:
    with pytest.raises(InvalidRequest) as info:
        allocate_with_limits(two_arm_pyramid(), SolveOptions(method="closed_form"))
    assert (info.value.message, info.value.path) == (
        "method closed_form cannot honour limits; use auto (closed form when it satisfies them, "
        "else a solver) or qp",
        "/options/method",
    )


def test_a_cone_problem_with_no_cone_solver_installed_says_none(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.delitem(SOLVERS, "clarabel_socp")
    monkeypatch.delitem(SOLVERS, "cvxpy")
    with pytest.raises(InvalidRequest) as info:
        allocate_with_limits(squeeze_grasp(0.5, 200.0), SolveOptions(solver="daqp"))
    assert (info.value.message, info.value.path) == (
        "solver 'daqp' cannot take second-order cones, which these limits need (friction model "
        "cone, force_norm_max, torque_norm_max); use a cone solver (none) or a friction pyramid",
        "/options/solver",
    )


def test_a_cross_check_solver_without_cones_is_refused_naming_every_cone_solver() -> None:
    """The cone problem's named cross-check solver cannot take cones: the refusal points at
    /options/cross_check_solver and lists the installed cone solvers, fastest first."""
    assert {"clarabel_socp", "cvxpy"} <= set(SOLVERS)
    options = SolveOptions(cross_check=True, cross_check_solver="daqp")
    with pytest.raises(InvalidRequest) as info:
        allocate_with_limits(squeeze_grasp(0.5, 200.0), options, cache=StreamCache())
    assert (info.value.message, info.value.path) == (
        "solver 'daqp' cannot take second-order cones, which these limits need (friction model "
        "cone, force_norm_max, torque_norm_max); use a cone solver (clarabel_socp, cvxpy) or a "
        "friction pyramid",
        "/options/cross_check_solver",
    )


@pytest.mark.parametrize(
    ("needs_cones", "kept", "expected"),
    [
        (True, "clarabel_socp", "no installed solver can take this problem (second-order cones)"),
        (False, "daqp", "no second solver besides 'daqp' is installed for the cross-check"),
    ],
)
def test_a_cross_check_with_no_second_able_solver_is_refused_exactly(
    monkeypatch: pytest.MonkeyPatch, needs_cones: bool, kept: str, expected: str
) -> None:
    """A QP whose only installed solver answered it has no second one to check it; a cone
    problem with no cone solver installed has none at all."""
    from allocsvc.allocation.limits.solver_choice import cross_check_solver

    only(monkeypatch, {kept: SOLVERS[kept]})
    if needs_cones:
        monkeypatch.delitem(SOLVERS, kept)
    with pytest.raises(InvalidRequest) as info:
        cross_check_solver(needs_cones, kept, None)
    assert (info.value.message, info.value.path) == (expected, "/options/cross_check")


def test_a_qp_with_no_installed_solver_is_refused_naming_what_it_needs(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    only(monkeypatch, {})
    with pytest.raises(InvalidRequest) as info:
        allocate_with_limits(two_arm_pyramid(), SolveOptions(method="qp"), cache=StreamCache())
    assert (info.value.message, info.value.path) == (
        "no installed solver can take this problem (a QP)",
        "/options/solver",
    )


def test_with_no_load_to_carry_the_normal_minimum_sets_the_answer() -> None:
    """h = 0 and no squeeze: the closed form is 0, below normal_min = 10 N; the optimum presses
    with exactly 10 N from each side (f_y = ∓10 N), nothing else."""
    problem = two_arm_pyramid(normal_min=10.0, weight=0.0)
    allocation = allocate_with_limits(problem, cache=StreamCache())
    assert allocation.status == "optimal" and allocation.wrenches is not None
    expected = np.zeros((2, 6))
    expected[:, 1] = [-10.0, 10.0]
    np.testing.assert_allclose(allocation.wrenches, expected, rtol=0, atol=1e-7)
    assert allocation.active_limits == (("normal_min",), ("normal_min",))


def test_the_stream_cache_tells_grasps_of_the_same_shape_apart() -> None:
    """Two problems alike but for where the arms hold the load: each gets its own answer."""
    cache = StreamCache()
    near, far = two_arm_pyramid(), two_arm_pyramid()
    far = AllocationProblem(
        grasp_blocks=grasp_blocks(np.array([[0.3, 0.2, 0.0], [-0.1, -0.2, 0.0]]), np.zeros(3)),
        cost_blocks=far.cost_blocks,
        required_wrench=np.array([0.0, 0.0, WEIGHT, 0.0, 1.0, 0.0]),
        arm_names=far.arm_names,
        limits=far.limits,
    )
    allocate_with_limits(near, cache=cache)
    shared = allocate_with_limits(far, cache=cache)
    alone = allocate_with_limits(far, cache=StreamCache())
    assert shared.wrenches is not None and alone.wrenches is not None
    np.testing.assert_array_equal(shared.wrenches, alone.wrenches)
    np.testing.assert_allclose(
        far.grasp @ shared.wrenches.reshape(-1), far.required_wrench, atol=1e-9 * WEIGHT
    )


# --- the fast path's and the active limits' scale --------------------------------------------


def box_at(margin: float, weight: float) -> AllocationProblem:
    """One arm carrying f_z = weight with force_max.z = weight + margin (task frame)."""
    return AllocationProblem(
        grasp_blocks=grasp_blocks(np.zeros((1, 3)), np.zeros(3)),
        cost_blocks=np.eye(6)[None],
        required_wrench=np.array([0.0, 0.0, weight, 0.0, 0.0, 0.0]),
        arm_names=("a",),
        limits=(ArmLimits(frame="task", force_max=np.array([np.inf, np.inf, weight + margin])),),
    )


@pytest.mark.parametrize("weight", [1e-3, 1.0, 100.0])
@pytest.mark.parametrize(("factor", "active"), [(0.3, True), (3.0, False)])
def test_a_limit_is_active_within_its_tolerance_relative_to_the_answer(
    weight: float, factor: float, active: bool
) -> None:
    """The closed form f_z = weight stands (no limit broken); force_max.z is reported active
    when its slack is 0.3 × ACTIVE_TOLERANCE · weight, not at 3 ×, at every size."""
    problem = box_at(factor * ACTIVE_TOLERANCE * weight, weight)
    allocation = allocate_with_limits(problem, cache=StreamCache())
    assert (allocation.status, allocation.method) == ("optimal", "closed_form")
    assert allocation.active_limits == ((("force_max.z",) if active else ()),)


def test_the_fast_path_measures_a_violation_against_the_squeezed_answer() -> None:
    """h = 1 mN but a commanded squeeze of 1000 N: the closed form breaks force_max.y by
    1e-8 N, within FAST_PATH_TOLERANCE of max|φ| (1e-7 N), far beyond that of max|h| (1e-13 N):
    the closed form stands."""
    squeeze = 1000.0
    grasp = grasp_blocks(np.array([[0.0, 0.2, 0.0], [0.0, -0.2, 0.0]]), np.zeros(3))
    internal = np.array([0.0, -squeeze, 0.0, 0.0, 0.0, 0.0, 0.0, squeeze, 0.0, 0.0, 0.0, 0.0])
    h = np.array([0.0, 0.0, 1e-3, 0.0, 0.0, 0.0])
    free = AllocationProblem(grasp, np.stack([np.eye(6)] * 2), h, ("l", "r"), internal)
    closed = allocate_with_limits(
        AllocationProblem(grasp, free.cost_blocks, h, ("l", "r"), internal,
                          limits=(ArmLimits(frame="task"), ArmLimits(frame="task"))),
        cache=StreamCache(),
    )  # fmt: skip
    assert closed.wrenches is not None
    top = float(closed.wrenches[1, 1])
    assert top == pytest.approx(squeeze, rel=1e-9)
    violation = 0.1 * FAST_PATH_TOLERANCE * squeeze
    bound = ArmLimits(frame="task", force_max=np.array([np.inf, top - violation, np.inf]))
    problem = AllocationProblem(
        grasp, free.cost_blocks, h, ("l", "r"), internal, limits=(ArmLimits(frame="task"), bound)
    )
    allocation = allocate_with_limits(problem, cache=StreamCache())
    assert (allocation.status, allocation.method) == ("optimal", "closed_form")
    np.testing.assert_array_equal(allocation.wrenches, closed.wrenches)
    assert allocation.active_limits == ((), ("force_max.y",))


# --- polishing ---------------------------------------------------------------------------------


@dataclass
class Nudged:
    """DAQP's answer moved off A x = b by 1e-9 (relative) along Aᵀ: within every tolerance
    of the checks, but above the polishing threshold."""

    name: str = "nudged"
    supports_cones: bool = False

    def solve(self, program: QuadraticProgram) -> QPSolution:
        solution = SOLVERS["daqp"].solve(program)
        assert solution.x is not None and program.A is not None and program.b is not None
        lift = np.zeros(program.A.shape[0])
        lift[2] = 1e-9 * float(np.abs(program.b).max())
        step = program.A.T @ np.linalg.solve(program.A @ program.A.T, lift)
        return QPSolution(self.name, solution.x + step, True, "solved", 0.0, duals=solution.duals)


def test_an_answer_off_b_phi_h_by_more_than_round_off_is_returned_polished(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """C = I, so the polish φ + D(h − Bφ) removes a step along Bᵀ exactly: the reply is the
    optimum with a residual at round-off, not the solver's nudged answer."""
    monkeypatch.setitem(SOLVERS, "nudged", Nudged())
    problem = two_arm_pyramid()
    allocation = allocate_with_limits(problem, SolveOptions(solver="nudged"), cache=StreamCache())
    assert (allocation.status, allocation.method) == ("optimal", "nudged")
    assert allocation.residual is not None and allocation.residual <= 1e-13 * WEIGHT
    assert_optimum(problem, allocation.wrenches)


@pytest.mark.parametrize("weight", [1e-3, 100.0])
@pytest.mark.parametrize(("factor", "active"), [(0.3, True), (3.0, False)])
def test_on_the_wire_a_standing_closed_form_reports_its_active_limits_at_every_size(
    weight: float, factor: float, active: bool
) -> None:
    """The codec's own fast path (the kernel's closed form, checked against the limits): the
    same rule as `allocate_with_limits`, slack ≤ ACTIVE_TOLERANCE · max(max|h|, max|φ|)."""
    margin = factor * ACTIVE_TOLERANCE * weight
    request = {
        "load": {},
        "required_wrench": {"force": [0.0, 0.0, weight], "torque": [0.0, 0.0, 0.0]},
        "arms": [
            {
                "name": "a",
                "grapple": {},
                "limits": {"frame": "task", "force_max": [None, None, weight + margin]},
            }
        ],
    }
    outcome = handle_payload("solve", json.dumps(request).encode(), OperationContext())
    reply = json.loads(outcome.body)
    assert (reply["status"], reply["method"]) == ("optimal", "closed_form")
    assert reply["active_limits"] == [{"name": "a", "limits": ["force_max.z"] if active else []}]
