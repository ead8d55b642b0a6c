"""Every tolerance of `allocsvc.tolerances`, pinned from both sides.

Each test puts an input a factor 3 inside and a factor 3 outside the documented value (the
numbers are written here, not read from the module), so the test passes at the value and fails
if the value moves by 10× either way: a 10× looser tolerance accepts the case outside, a 10×
tighter one refuses the case inside. `python3 -m tests.mutation --tolerances` checks exactly
that, by running this file with each value × 10 and ÷ 10 (docs/testing.md).

The per-solver tables are pinned entry by entry through the function that reads them, with the
solver's real answer moved by a known amount.
"""

from __future__ import annotations

import json
from dataclasses import replace
from typing import Any

import numpy as np
import pytest

from allocsvc.allocation import SolveOptions
from allocsvc.allocation.limits import ArmLimits, allocate_with_limits
from allocsvc.allocation.limits.constraints import limit_constraints
from allocsvc.allocation.limits.verification import check_answer
from allocsvc.codec.dispatch import handle_payload
from allocsvc.codec.operations import OperationContext
from allocsvc.core.cost import check_spd
from allocsvc.core.distribution import accuracy_diagnostics, solve_closed_form
from allocsvc.core.grasp import grasp_blocks
from allocsvc.core.problem import AllocationProblem
from allocsvc.core.spatial import rotation_from_quaternion
from allocsvc.errors import AllocError, SolverFailed
from allocsvc.solvers import SOLVERS, equality_qp
from allocsvc.solvers.certificate import certify
from allocsvc.solvers.cross_check import cross_check
from allocsvc.solvers.quadratic_program import QuadraticProgram
from allocsvc.tolerances import (
    certificate_tolerance,
    cross_check_tolerance,
    limits_cross_check_tolerance,
)

LIBRARY = OperationContext(single=True, cross_check_single=False)
INSIDE, OUTSIDE = 1.0 / 3.0, 3.0
"""Where the two cases sit, as factors of the documented value."""

DOCUMENTED_CROSS_CHECK = {
    "daqp": 1e-8, "quadprog": 1e-8, "highs": 1e-6, "clarabel": 1e-6, "clarabel_socp": 1e-8,
    "piqp": 1e-6, "proxqp": 1e-6, "osqp": 1e-6, "scs": 1e-4, "cvxpy": 1e-6,
}  # fmt: skip
"""docs/numerics.md and the module's comments: what each backend meets on the equality QP."""
DOCUMENTED_LIMITS_CROSS_CHECK = {
    "daqp": 1e-8, "quadprog": 1e-8, "proxqp": 1e-8, "highs": 1e-6, "osqp": 1e-6, "piqp": 1e-6,
    "clarabel": 3e-5, "clarabel_socp": 2e-5, "cvxpy": 1e-4, "scs": 1e-4,
}  # fmt: skip
DOCUMENTED_CERTIFICATE = {
    "daqp": 1e-9, "quadprog": 1e-9, "proxqp": 1e-7, "piqp": 1e-7, "clarabel": 1e-6,
    "clarabel_socp": 1e-8, "osqp": 1e-6, "highs": 1e-6, "cvxpy": 1e-6, "scs": 1e-4,
}  # fmt: skip


def _reply(request: dict[str, Any]) -> dict[str, Any]:
    outcome = handle_payload("solve", json.dumps(request).encode(), LIBRARY)
    body: dict[str, Any] = json.loads(outcome.body)
    return body if outcome.ok else {"error": body["error"]}


def _two_arms(**arm_fields: Any) -> dict[str, Any]:
    arm = {"grapple": {"position": [0.3, 0.0, 0.0]}, **arm_fields}
    return {
        "load": {"mass": 5.0, "inertia": np.eye(3).tolist()},
        "arms": [{"name": "a", **arm}, {"name": "b", "grapple": {"position": [-0.3, 0.1, 0.0]}}],
    }


def _off_unit(off: float) -> list[float]:
    """A quaternion whose norm is 1 + off."""
    q = np.array([0.1, -0.2, 0.3, 0.9])
    return (q / np.linalg.norm(q) * (1.0 + off)).tolist()


# -- the model ------------------------------------------------------------------------------------


@pytest.mark.parametrize("where", ["load", "grapple"])
def test_quaternion_norm_tolerance_is_1e_6(where: str) -> None:
    for off, accepted in ((1e-6 * INSIDE, True), (1e-6 * OUTSIDE, False), (-3e-6, False)):
        request = _two_arms()
        if where == "load":
            request["load"]["pose"] = {"orientation": _off_unit(off)}
            pointer = "/load/pose/orientation"
        else:
            request["arms"][0]["grapple"]["orientation"] = _off_unit(off)
            pointer = "/arms/0/grapple/orientation"
        body = _reply(request)
        if accepted:
            assert body.get("status") == "optimal", body
        else:
            assert body["error"]["code"] == "invalid_request"
            assert body["error"]["path"] == pointer
    rotation_from_quaternion(np.array(_off_unit(1e-6 * INSIDE)))
    with pytest.raises(AllocError):
        rotation_from_quaternion(np.array(_off_unit(1e-6 * OUTSIDE)))


def _asymmetric(relative: float) -> np.ndarray:
    matrix = np.diag([2.0, 2.0, 2.0, 1.0, 1.0, 1.0])
    matrix[0, 1] += relative * 2.0  # |C − Cᵀ| = relative · max|C|
    return matrix


def test_symmetry_tolerance_is_1e_9_relative() -> None:
    for relative, accepted in ((1e-9 * INSIDE, True), (1e-9 * OUTSIDE, False)):
        for scale in (1e-6, 1.0, 1e6):  # relative to the matrix's size, at every size
            matrix = _asymmetric(relative) * scale
            body = _reply(_two_arms(cost={"matrix": matrix.tolist()}))
            if accepted:
                assert body.get("status") == "optimal", body
                check_spd(matrix, "cost")
            else:
                assert body["error"]["code"] == "invalid_request"
                assert body["error"]["path"] == "/arms/0/cost/matrix"
                with pytest.raises(AllocError):
                    check_spd(matrix, "cost")
        inertia = _two_arms()
        inertia["load"]["inertia"] = _asymmetric(relative)[:3, :3].tolist()
        body = _reply(inertia)
        assert ("status" in body) == accepted, body


def test_an_asymmetry_of_exactly_the_tolerance_is_accepted() -> None:
    """ "Above which a cost matrix is rejected": at |C − Cᵀ| = 1e-9 · max|C| exactly, accepted."""
    matrix = np.diag([2.0, 2.0, 2.0, 1.0, 1.0, 1.0])
    matrix[0, 1] = 1e-9 * 2.0  # the kernel's own product: |C01 − C10| == symmetry · max|C|
    assert _reply(_two_arms(cost={"matrix": matrix.tolist()})).get("status") == "optimal"
    check_spd(matrix, "cost")
    matrix[0, 1] = np.nextafter(matrix[0, 1], 1.0)
    assert _reply(_two_arms(cost={"matrix": matrix.tolist()}))["error"]["code"] == "invalid_request"


def _one_arm_with_torque_cost(torque_cost: float) -> dict[str, Any]:
    return {
        "load": {"mass": 2.0, "inertia": np.eye(3).tolist()},
        "arms": [
            {
                "name": "a",
                "grapple": {"position": [1.0, 0.5, 0.2]},
                "cost": {"diagonal": [1.0, 1.0, 1.0, torque_cost, torque_cost, torque_cost]},
            }
        ],
        "task_wrench": {"force": [1.0, 2.0, 3.0], "torque": [0.5, 0.1, 0.2]},
    }


def _scaled_condition(request: dict[str, Any]) -> float:
    """cond(S M S), S = diag(M)^-½, M = B C⁻¹ Bᵀ — computed here from B and C."""
    from ..oracle import oracle_problem

    problem = oracle_problem(request)
    m = problem.grasp @ np.linalg.solve(problem.cost, problem.grasp.T)
    s = 1.0 / np.sqrt(np.diag(m))
    return float(np.linalg.cond(m * s[:, None] * s[None, :]))


def _torque_cost_for(condition: float) -> float:
    """The torque cost that puts the scaled condition number at `condition` (it grows ∝ cost)."""
    cost = condition
    for _ in range(6):
        cost *= condition / _scaled_condition(_one_arm_with_torque_cost(cost))
    return cost


def test_ill_conditioned_threshold_is_1e10_near_the_gate() -> None:
    """The warning appears between 1e10/3 and 3e10 and reports the condition number."""
    for factor, warned in ((INSIDE, False), (OUTSIDE, True)):
        request = _one_arm_with_torque_cost(_torque_cost_for(1e10 * factor))
        expected = _scaled_condition(request)
        assert expected == pytest.approx(1e10 * factor, rel=1e-3)
        body = _reply(request)
        codes = [warning["code"] for warning in body["warnings"]]
        assert codes == (["ill_conditioned"] if warned else []), body["warnings"]
        if warned:
            assert body["warnings"][0]["condition_number"] == pytest.approx(expected, rel=1e-4)


def test_relative_residual_threshold_is_1e_9() -> None:
    h = np.array([10.0, 0.0, -40.0, 1.0, 2.0, 0.0])
    assert accuracy_diagnostics(1e-9 * INSIDE * 40.0, h, 1.0) == ()
    (warning,) = accuracy_diagnostics(1e-9 * OUTSIDE * 40.0, h, 1.0)
    assert warning.code == "ill_conditioned"


# -- allocation by a solver --------------------------------------------------------------------


def _problem(h: np.ndarray) -> AllocationProblem:
    positions = np.array([[0.3, 0.0, 0.1], [-0.3, 0.1, 0.0], [0.0, 0.4, -0.1]])
    costs = np.stack([np.diag([1.0, 2.0, 1.5, 3.0, 3.0, 4.0])] * 3)
    return AllocationProblem(grasp_blocks(positions, np.zeros(3)), costs, h, ("a", "b", "c"))


H = np.array([10.0, -20.0, 49.0, 1.0, -2.0, 0.5])


def test_feasibility_tolerance_is_1e_6_of_h() -> None:
    """A solver's φ that misses B φ = h by 3e-7 max|h| is accepted, by 3e-6 refused."""
    from allocsvc.allocation.allocator import _verified_solution

    problem = _problem(H)
    for factor, accepted in ((INSIDE, True), (OUTSIDE, False)):
        moved = H + np.array([0, 0, 1e-6 * factor * np.abs(H).max(), 0, 0, 0])
        program = equality_qp(replace(problem, required_wrench=moved))  # the real solver's φ
        if accepted:
            _verified_solution(problem, program, ["daqp"])
        else:
            with pytest.raises(SolverFailed, match="violates"):
                _verified_solution(problem, program, ["daqp"])


def _boxed(problem: AllocationProblem, force_max_x: float) -> AllocationProblem:
    limits = ArmLimits(force_max=np.array([force_max_x, np.inf, np.inf]), frame="task")
    return replace(problem, limits=(limits, None, None))


def test_fast_path_tolerance_is_1e_10_and_active_tolerance_is_1e_6() -> None:
    """A bound the closed form breaks by 3e-11 s keeps the closed form, by 3e-10 s calls the
    solver; a slack of 3e-7 s is reported active, of 3e-6 s not."""
    problem = _problem(H)
    closed = solve_closed_form(problem).phi
    s = float(np.abs(np.concatenate([H, closed])).max())
    for violation, method in ((1e-10 * INSIDE, "closed_form"), (1e-10 * OUTSIDE, "daqp")):
        assert allocate_with_limits(_boxed(problem, closed[0] - violation * s)).method == method
    for slack, active in ((1e-6 * INSIDE, True), (1e-6 * OUTSIDE, False)):
        allocation = allocate_with_limits(_boxed(problem, closed[0] + slack * s))
        assert allocation.method == "closed_form"
        assert allocation.active_limits is not None
        assert ("force_max.x" in allocation.active_limits[0]) == active


def test_limit_and_residual_tolerances_are_1e_7() -> None:
    problem = _boxed(_problem(H), 2.0)
    constraints = limit_constraints(list(problem.limits or ()))
    phi = allocate_with_limits(problem).wrenches.reshape(-1)  # type: ignore[union-attr]
    s = float(np.abs(np.concatenate([H, phi])).max())
    for factor, ok in ((INSIDE, True), (OUTSIDE, False)):
        beyond = phi.copy()
        beyond[0] += 1e-7 * factor * s  # past force_max.x = 2 (active at the optimum)
        assert check_answer(constraints, problem.grasp, H, beyond).limits_ok == ok
        missed = phi + np.concatenate([[0.0, 0.0, 1e-7 * factor * np.abs(H).max()], [0.0] * 15])
        assert check_answer(constraints, problem.grasp, H, missed).residual_ok == ok


def test_polish_threshold_is_1e_12() -> None:
    """A residual of 3e-13 s is left alone (bit for bit), one of 3e-12 s is polished away."""
    from allocsvc.allocation.limits.allocate import _polished
    from allocsvc.allocation.limits.stream_cache import prepare

    problem = _boxed(_problem(H), 2.0)
    prepared = prepare(problem)
    phi = allocate_with_limits(problem).wrenches.reshape(-1)  # type: ignore[union-attr]
    s = float(np.abs(np.concatenate([H, phi])).max())
    for factor in (INSIDE, OUTSIDE):
        missed = phi.copy()
        missed[2] += 1e-12 * factor * s  # f_z of arm a: B φ − h moves by that much
        polished = _polished(prepared, H, missed)
        if factor == INSIDE:
            assert polished is missed
        else:
            assert np.max(np.abs(problem.grasp @ polished - H)) <= 1e-13 * s


# -- cross-checks and certificates ---------------------------------------------------------------


def test_the_cross_check_tolerance_is_relative_to_the_answer_at_every_size() -> None:
    """No absolute floor: at max|φ| = 1e-6 and 1e6 alike, a φ off by 1/3 of tol · max|φ| agrees
    and one off by 3× disagrees (daqp re-solves exactly, to round-off)."""
    for size in (1e-6, 1.0, 1e6):
        problem = _problem(H * size / 50.0)
        program = equality_qp(problem)
        phi = solve_closed_form(problem).phi
        unit = float(np.abs(phi).max())
        for factor, agrees in ((INSIDE, True), (OUTSIDE, False)):
            moved = phi.copy()
            moved[4] += 1e-8 * factor * unit
            check = cross_check(program, moved, "daqp")
            assert check.agrees == agrees, (size, factor, check)
            assert check.tolerance == pytest.approx(1e-8 * unit, rel=1e-12)


@pytest.mark.parametrize("solver", sorted(DOCUMENTED_CROSS_CHECK))
def test_each_solvers_cross_check_tolerance(solver: str) -> None:
    """Each table entry through a real re-solve: φ moved by 1/3 of the documented tolerance
    agrees, by 3× disagrees (each backend's own error is far below both)."""
    if solver not in SOLVERS:
        pytest.skip(f"{solver} is not installed")
    problem = _problem(H)
    phi = solve_closed_form(problem).phi
    unit = float(np.abs(phi).max())
    for factor, agrees in ((INSIDE, True), (OUTSIDE, False)):
        moved = phi.copy()
        moved[1] += DOCUMENTED_CROSS_CHECK[solver] * factor * unit
        check = cross_check(equality_qp(problem), moved, solver)
        assert check.agrees == agrees, (solver, factor, check)


@pytest.mark.parametrize("solver", sorted(DOCUMENTED_LIMITS_CROSS_CHECK))
def test_each_solvers_limits_cross_check_tolerance(solver: str) -> None:
    """A limited answer's cross-check applies the looser of the two solvers' entries."""
    from allocsvc.allocation.limits.allocate import _tolerance

    documented = DOCUMENTED_LIMITS_CROSS_CHECK[solver]
    assert documented * INSIDE < _tolerance("closed_form", solver) < documented * OUTSIDE
    loosest = max(DOCUMENTED_LIMITS_CROSS_CHECK.values())
    assert loosest * INSIDE < _tolerance(solver, "cvxpy") < loosest * OUTSIDE


def test_the_limits_cross_check_applies_its_tolerance_times_the_scale() -> None:
    """daqp's limited answer, re-solved by quadprog: tolerance 1e-8 · max(max|h|, max|φ|)."""
    problem = _boxed(_problem(H), 2.0)
    allocation = allocate_with_limits(
        problem, SolveOptions(cross_check=True, cross_check_solver="quadprog")
    )
    assert allocation.method == "daqp" and allocation.cross_check is not None
    phi = allocation.wrenches.reshape(-1)  # type: ignore[union-attr]
    s = float(np.abs(np.concatenate([H, phi])).max())
    assert 1e-8 * s * INSIDE < allocation.cross_check.tolerance < 1e-8 * s * OUTSIDE
    assert allocation.cross_check.agrees and allocation.status == "optimal"


@pytest.mark.parametrize("solver", sorted(DOCUMENTED_CERTIFICATE))
def test_each_solvers_certificate_tolerance(solver: str) -> None:
    """An equality program's exact x moved so that A x − b is 1/3 or 3 × the tolerance: the
    certificate passes, then fails (the move is along Aᵀ, so stationarity stays exact)."""
    documented = DOCUMENTED_CERTIFICATE[solver]
    tolerance = certificate_tolerance(solver)
    a = np.array([[1.0, 1.0, 0.0], [0.0, 1.0, 1.0]])
    b = np.array([0.5, -0.25])
    program = QuadraticProgram(P=np.eye(3), q=np.zeros(3), A=a, b=b)
    x = a.T @ np.linalg.solve(a @ a.T, b)  # min ½‖x‖² s.t. A x = b
    direction = a.T @ np.array([1.0, 0.0])
    direction /= np.abs(a @ direction).max()
    for factor, ok in ((INSIDE, True), (OUTSIDE, False)):
        moved = x + documented * factor * direction
        assert certify(program, moved, None, tolerance).ok == ok, (solver, factor)


def test_unknown_solvers_get_the_default_tolerances() -> None:
    assert cross_check_tolerance("no-such-solver") == pytest.approx(1e-6)
    assert certificate_tolerance("no-such-solver") == pytest.approx(1e-6)
    assert limits_cross_check_tolerance("no-such-solver") == pytest.approx(1e-6)


def test_the_remainder_cross_check_tolerance_is_1e_3() -> None:
    """An infeasible answer's cross-check compares the remainder h − Bφ within 1e-3 max|h|."""
    problem = _problem(H)
    weak = replace(problem, limits=(ArmLimits(force_norm_max=1.0),) * 3)
    allocation = allocate_with_limits(
        weak, SolveOptions(cross_check=True, on_infeasible="least_squares")
    )
    assert allocation.status == "infeasible" and allocation.cross_check is not None
    s = float(np.abs(H).max())
    assert 1e-3 * s * INSIDE < allocation.cross_check.tolerance < 1e-3 * s * OUTSIDE
    assert allocation.cross_check.agrees


# -- robots --------------------------------------------------------------------------------------


def test_grasp_mismatch_thresholds_are_1_mm_and_0_01_rad() -> None:
    """The held frame off its grasp by 1/3 and 3 × each threshold, one at a time (the position
    through frame_in_grapple's offset, the angle through its turn about the grapple's z)."""
    from allocsvc.codec.operations import solve_operation

    from ..robots.scenes import two_ur5_box

    def mismatched(frame_in_grapple: dict[str, Any]) -> list[str]:
        request = two_ur5_box()
        request["arms"][1]["robot"]["frame_in_grapple"] = frame_in_grapple
        reply = solve_operation(request, OperationContext())
        return [w["arm"] for w in reply["warnings"] if w["code"] == "grasp_mismatch"]

    for factor, warned in ((INSIDE, []), (OUTSIDE, ["right"])):
        assert mismatched({"position": [0.0, 0.0, 1e-3 * factor]}) == warned
        half = 0.5 * 1e-2 * factor
        turn = [0.0, 0.0, float(np.sin(half)), float(np.cos(half))]
        assert mismatched({"orientation": turn}) == warned
