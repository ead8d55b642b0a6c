"""Limited solves on paths the other limits tests leave: limits that admit no wrench at all, the
active limits at an infeasible closest wrench measured against the size of h, an answer whose
polish would break a bound its raw form keeps, bounds stated in the task frame on a turned
grapple, the refusal of a negative normal minimum, the stream cache's counters after a clear,
and (through the codec, arms with robot models) a closed form that keeps every limit with none
active. Each case is solved by hand; a backend that misbehaves is a stand-in registered under a
name of its own, wrapping DAQP.
"""

from __future__ import annotations

import copy
import json
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import pytest

from allocsvc.allocation import SolveOptions
from allocsvc.allocation.limits import ArmLimits, FrictionLimits, allocate_with_limits
from allocsvc.allocation.limits.constraints import limit_constraints
from allocsvc.allocation.limits.stream_cache import StreamCache
from allocsvc.core.distribution import distribution_blocks
from allocsvc.core.grasp import grasp_blocks
from allocsvc.core.problem import AllocationProblem
from allocsvc.errors import InvalidRequest
from allocsvc.solvers import SOLVERS
from allocsvc.solvers.quadratic_program import QuadraticProgram
from allocsvc.solvers.solution import QPSolution
from allocsvc.tolerances import ACTIVE_TOLERANCE, LIMIT_TOLERANCE, RESIDUAL_TOLERANCE

from .test_limits_outcomes_behaviour import LEAST_SQUARES, NoAnswer, no_sessions, one_arm_box


def test_limits_that_admit_no_wrench_are_reported_so() -> None:
    """A grapple-z force bound of 5 N below a normal minimum of 10 N: no φ satisfies the limits
    at all, so there is no closest wrench either; the report says why, with no wrenches."""
    problem = AllocationProblem(
        grasp_blocks=grasp_blocks(np.zeros((1, 3)), np.zeros(3)),
        cost_blocks=np.eye(6)[None],
        required_wrench=np.array([0.0, 0.0, 20.0, 0.0, 0.0, 0.0]),
        arm_names=("a",),
        limits=(
            ArmLimits(
                frame="grapple",
                force_max=np.array([math.inf, math.inf, 5.0]),
                friction=FrictionLimits(mu=0.5, normal_min=10.0, model="pyramid"),
            ),
        ),
    )
    allocation = allocate_with_limits(problem, LEAST_SQUARES, cache=StreamCache())
    assert (allocation.status, allocation.wrenches, allocation.unallocated_wrench) == (
        "infeasible", None, None,
    )  # fmt: skip
    assert [(d.code, d.message) for d in allocation.diagnostics] == [
        (
            "infeasible",
            "no phi satisfies B phi = h: the limits alone admit no wrench (e.g. a bound that "
            "contradicts normal_min)",
        )
    ]


def test_at_an_infeasible_closest_wrench_limits_are_active_relative_to_the_size_of_h() -> None:
    """One arm asked for 1000 N along z with each force component within 1 N and |f| ≤ 1.0002
    N: the closest wrench is f ≈ (0, 0, 1) (the interior-point answer within a few µN); the z
    bound binds, and the norm bound's slack of about 2e-4 N is within ACTIVE_TOLERANCE ·
    max(|h|, |φ|) = 1e-3 N (not within 1e-6 · max|φ|), so it is named too."""
    slack = 2e-4
    assert ACTIVE_TOLERANCE * 1.0 < slack < ACTIVE_TOLERANCE * 1000.0
    base = one_arm_box(force_max=1.0, weight=1000.0)
    (box,) = base.limits or ()
    problem = AllocationProblem(
        grasp_blocks=base.grasp_blocks,
        cost_blocks=base.cost_blocks,
        required_wrench=base.required_wrench,
        arm_names=base.arm_names,
        limits=(ArmLimits(frame="task", force_max=box.force_max, force_norm_max=1.0 + slack),),
    )
    allocation = allocate_with_limits(problem, LEAST_SQUARES, cache=StreamCache())
    assert allocation.status == "infeasible" and allocation.wrenches is not None
    np.testing.assert_allclose(allocation.wrenches[0, :3], [0.0, 0.0, 1.0], atol=2e-3)
    assert allocation.active_limits == (("force_max.z", "force_norm_max"),)


@pytest.mark.usefixtures(no_sessions.__name__)
def test_the_least_squares_answer_names_the_solver_that_minimised_its_cost(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """DAQP gives up on everything: a conic solver finds the closest wrench f = (0, 0, 10), and
    stage 2 (the chain: DAQP, then quadprog) minimises the cost within its band of it by
    quadprog: the answer's method, not the chain's first solver."""
    monkeypatch.setitem(SOLVERS, "daqp", NoAnswer("daqp", supports_cones=False))
    allocation = allocate_with_limits(one_arm_box(), LEAST_SQUARES, cache=StreamCache())
    assert (allocation.status, allocation.method) == ("infeasible", "quadprog")
    assert allocation.wrenches is not None
    np.testing.assert_allclose(allocation.wrenches[0, :3], [0.0, 0.0, 10.0], atol=1e-3)
    assert [d.code for d in allocation.diagnostics] == ["infeasible"]


@dataclass
class TorqueNudged:
    """DAQP's answer with one variable (the second arm's torque about x) moved by `nudge` of
    the program's size: B x = h then misses by that much, within the residual tolerance."""

    nudge: float
    name: str = "torque_nudged"
    supports_cones: bool = False

    def solve(self, program: QuadraticProgram) -> QPSolution:
        solution = SOLVERS["daqp"].solve(program)
        assert solution.x is not None and program.b is not None
        x = solution.x.copy()
        x[9] += self.nudge * float(np.abs(program.b).max())
        return QPSolution(self.name, x, True, "solved", 0.0, duals=solution.duals)


def _lever_pair(bound: float, weight: float) -> AllocationProblem:
    """Two arms at y = ±0.05 m lifting `weight` along z, torques 10⁴ times dearer than forces
    (so B φ = h is met through the forces, whose lever is short), the left arm's lift bounded
    by `bound` in the task frame: the optimum presses that bound."""
    return AllocationProblem(
        grasp_blocks=grasp_blocks(np.array([[0.0, 0.05, 0.0], [0.0, -0.05, 0.0]]), np.zeros(3)),
        cost_blocks=np.stack([np.diag([1.0, 1.0, 1.0, 1e3, 1e3, 1e3])] * 2),
        required_wrench=np.array([0.0, 0.0, weight, 0.0, 0.0, 0.0]),
        arm_names=("l", "r"),
        limits=(
            ArmLimits(frame="task", force_max=np.array([math.inf, math.inf, bound])),
            None,
        ),
    )


@pytest.mark.parametrize(("sign", "kept_raw"), [(-1.0, True), (1.0, False)])
def test_an_answer_whose_polish_breaks_a_bound_is_kept_raw(
    sign: float, kept_raw: bool, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The solver misses B φ = h by 4e-8 · |h| in the right arm's torque about x, within the
    residual tolerance. Polishing (φ + D(h − Bφ)) meets that torque mostly through the forces
    (torques cost 10³ times more, the lever is 5 cm), moving the left arm's bounded lift by about
    seven times the miss. Missed one way, that lift would pass its bound by more than the limit
    tolerance: the raw answer, which keeps the bound, is returned. Missed the other way, the
    polish moves the lift inside the bound and the polished answer is returned."""
    weight, bound, nudge = 100.0, 40.0, 4e-8
    problem = _lever_pair(bound, weight)
    monkeypatch.setitem(SOLVERS, "torque_nudged", TorqueNudged(sign * nudge))
    allocation = allocate_with_limits(
        problem, SolveOptions(solver="torque_nudged"), cache=StreamCache()
    )
    assert (allocation.status, allocation.method) == ("optimal", "torque_nudged")
    assert allocation.wrenches is not None and allocation.residual is not None
    phi = allocation.wrenches.reshape(-1)
    grasp = np.concatenate(list(problem.grasp_blocks), axis=1)
    gap = problem.required_wrench - grasp @ phi
    constraints = limit_constraints(problem.limits or ())
    assert constraints.max_violation(phi) <= LIMIT_TOLERANCE * weight
    if kept_raw:
        assert allocation.residual == pytest.approx(nudge * weight, rel=1e-6)
        assert allocation.residual <= RESIDUAL_TOLERANCE * weight
        assert phi[2] == pytest.approx(bound, abs=1e-9 * weight)
        blocks = distribution_blocks(problem.grasp_blocks, problem.cost_blocks)
        polished = phi + (np.concatenate(list(blocks)) @ gap).reshape(-1)
        assert constraints.max_violation(polished) > LIMIT_TOLERANCE * weight
    else:
        assert allocation.residual <= 1e-12 * weight
        assert bound - phi[2] > 3.0 * nudge * weight


def test_task_frame_bounds_on_a_turned_grapple_are_in_task_axes() -> None:
    """Bounds stated in the task frame need no rotation of their own: they are read in task
    axes whatever the grapple's rotation (the grapple frame's bounds turn with it)."""
    turn = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    task = ArmLimits(frame="task", rotation_grapple_to_task=turn, force_max=np.full(3, 1.0))
    grapple = ArmLimits(frame="grapple", rotation_grapple_to_task=turn, force_max=np.full(3, 1.0))
    np.testing.assert_array_equal(task.rotation_frame_to_task, np.eye(3))
    np.testing.assert_array_equal(grapple.rotation_frame_to_task, turn)


@pytest.mark.parametrize("normal_min", [-1.0, math.nan, math.inf])
def test_a_normal_minimum_below_zero_or_not_finite_is_refused_at_its_field(
    normal_min: float,
) -> None:
    with pytest.raises(InvalidRequest) as refused:
        FrictionLimits(mu=0.5, normal_min=normal_min)
    assert str(refused.value.args[0]) == "normal_min must be a finite number >= 0 [N]"
    assert refused.value.path == "/normal_min"


def test_a_cleared_stream_cache_counts_from_zero() -> None:
    cache = StreamCache()
    problem = one_arm_box()
    for _ in range(2):
        allocate_with_limits(problem, cache=cache)
    assert (cache.hits, cache.misses, len(cache)) == (1, 1, 1)
    cache.clear()
    assert (cache.hits, cache.misses, len(cache)) == (0, 0, 0)
    allocate_with_limits(problem, cache=cache)
    assert (cache.hits, cache.misses, len(cache)) == (0, 1, 1)


def test_a_closed_form_within_every_limit_with_none_active_stands_with_robots() -> None:
    """The worked example's two UR5s with loose arm limits (bounds and norms far from the
    closed form): the closed form stands, no limit is named, the wrenches are the unlimited
    ones (through the codec's packed rows, `LimitRowBuilder.standing`)."""
    from allocsvc.codec.dispatch import handle_payload
    from allocsvc.codec.operations import OperationContext
    from tests.robots.scenes import two_ur5_box

    def solve(request: dict[str, Any]) -> dict[str, Any]:
        outcome = handle_payload("solve", json.dumps(request).encode(), OperationContext())
        assert outcome.ok, outcome.body
        reply: dict[str, Any] = json.loads(outcome.body)
        return reply

    request = two_ur5_box(mass=12.0)
    free = solve(request)
    limited = copy.deepcopy(request)
    for arm in limited["arms"]:
        arm["limits"] = {
            "frame": "task", "force_max": [500.0, 500.0, 500.0], "force_norm_max": 900.0,
        }  # fmt: skip
    reply = solve(limited)
    assert (reply["status"], reply["method"]) == ("optimal", "closed_form")
    assert reply["active_limits"] == [{"name": arm["name"], "limits": []} for arm in free["arms"]]
    assert [a["force"] for a in reply["arms"]] == [a["force"] for a in free["arms"]]
    assert [a["torque"] for a in reply["arms"]] == [a["torque"] for a in free["arms"]]


def test_with_robots_a_standing_limit_is_active_relative_to_the_size_of_h() -> None:
    """The two UR5s share the 12 kg box's weight: max|h| = m g is twice each arm's lift. The
    left arm's lift bound sits 0.75 · ACTIVE_TOLERANCE · max|h| above its lift (active: within
    the tolerance of the larger of h and φ, though not of max|φ| alone), the right arm's 1.5
    times that (not active)."""
    from allocsvc.codec.dispatch import handle_payload
    from allocsvc.codec.operations import OperationContext
    from tests.robots.scenes import two_ur5_box

    def solve(request: dict[str, Any]) -> dict[str, Any]:
        outcome = handle_payload("solve", json.dumps(request).encode(), OperationContext())
        assert outcome.ok, outcome.body
        reply: dict[str, Any] = json.loads(outcome.body)
        return reply

    request = two_ur5_box(mass=12.0)
    free = solve(request)
    size_h = max(
        abs(v) for v in free["required_wrench"]["force"] + free["required_wrench"]["torque"]
    )
    lifts = [arm["force"][2] for arm in free["arms"]]
    assert size_h == pytest.approx(2.0 * max(lifts))
    limited = copy.deepcopy(request)
    for arm, lift, margin in zip(limited["arms"], lifts, (0.75, 1.5), strict=True):
        arm["limits"] = {
            "frame": "task",
            "force_max": [None, None, lift + margin * ACTIVE_TOLERANCE * size_h],
        }
    reply = solve(limited)
    assert (reply["status"], reply["method"]) == ("optimal", "closed_form")
    assert [a["limits"] for a in reply["active_limits"]] == [["force_max.z"], []]


@pytest.mark.parametrize("field", ["force_norm_max", "torque_norm_max"])
@pytest.mark.parametrize("value", [0.0, -1.0, math.nan, math.inf])
def test_a_norm_bound_that_is_not_finite_and_positive_is_refused_at_its_field(
    field: str, value: float
) -> None:
    with pytest.raises(InvalidRequest) as refused:
        ArmLimits(**{field: value})  # type: ignore[arg-type]
    assert str(refused.value.args[0]) == f"{field} must be a finite number > 0"
    assert refused.value.path == f"/{field}"


@pytest.mark.parametrize("weight", [0.5, 4.0])
def test_the_rows_route_reports_the_cost_of_its_answer(weight: float) -> None:
    """Two arms of cost weight·I, the left arm's lift bounded below the closed form's: the rows
    route (DAQP from the packed rows) answers with the cost φᵀCφ = weight·|φ|² of the wrenches
    it returns."""
    problem = _lever_pair(40.0, 100.0)
    problem = AllocationProblem(
        grasp_blocks=problem.grasp_blocks,
        cost_blocks=np.stack([weight * np.eye(6)] * 2),
        required_wrench=problem.required_wrench,
        arm_names=problem.arm_names,
        limits=problem.limits,
    )
    allocation = allocate_with_limits(problem, cache=StreamCache())
    assert (allocation.status, allocation.method) == ("optimal", "daqp")
    assert allocation.wrenches is not None and allocation.cost is not None
    phi = allocation.wrenches.reshape(-1)
    assert allocation.cost == pytest.approx(weight * float(phi @ phi), rel=1e-12)


def test_a_violation_of_exactly_the_limit_tolerance_passes_and_a_non_finite_answer_fails() -> None:
    """One arm with f_z ≤ 0 asked for h = (0, 0, 1): φ with f_z = LIMIT_TOLERANCE · s (s = 1)
    breaks the bound by exactly the tolerance, which still passes; a φ with a NaN fails both
    checks, measured as infinite."""
    from allocsvc.allocation.limits.verification import check_answer

    limits = (ArmLimits(frame="task", force_max=np.array([math.inf, math.inf, 0.0])),)
    constraints = limit_constraints(limits)
    grasp = np.eye(6)
    h = np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0])
    phi = np.array([0.0, 0.0, LIMIT_TOLERANCE, 0.0, 0.0, 0.0])
    assert constraints.max_violation(phi) == LIMIT_TOLERANCE
    assert check_answer(constraints, grasp, h, phi).limits_ok
    broken = check_answer(constraints, grasp, h, np.full(6, math.nan))
    assert (broken.ok, broken.limits_ok, broken.residual_ok) == (False, False, False)
    assert broken.describe() == "limit violation inf, residual inf"
