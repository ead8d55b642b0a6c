"""Effort-limited allocations against an independent cvxpy model.

The model here builds everything itself: B and h from the Pinocchio-based decoding of the
request (`tests.oracle`), and each arm's torques as an affine map found by calling ``rnea`` with
external forces (τ₀ with none, one column per unit wrench): then min φᵀCφ subject to B φ = h and
−limit ≤ τ₀ + A φ ≤ limit, solved by cvxpy (Clarabel, tolerances 1e-10).

Tolerances: φ within 1e-6 · max(1, max|φ|) (two exact QP answers on a vertex; measured ≤ 1e-8);
the torques within their limits up to 1e-7 · limit; the cost never above cvxpy's by more than
1e-8 relative.
"""

from __future__ import annotations

from typing import Any

import cvxpy as cp
import numpy as np
import pytest

from allocsvc.codec.operations import OperationContext, solve_batch, solve_operation
from tests.oracle import oracle_problem

from .scenes import arm_pose, grapple_in_task, oracle_model, rnea_with_fext, two_ur5_box

PHI_TOLERANCE = 1e-6
LIMIT_TOLERANCE = 1e-7
COST_TOLERANCE = 1e-8


def _torque_map(request: dict[str, Any], arm: dict[str, Any]) -> tuple[np.ndarray, np.ndarray]:
    """τ₀ and A of an arm by rnea with external forces (τ = τ₀ + A φ)."""
    robot = arm["robot"]
    nv = oracle_model(robot["model"]).nv
    arguments = (
        robot["model"],
        np.array(robot["q"], dtype=float),
        np.array(robot.get("dq", np.zeros(nv)), dtype=float),
        np.array(robot.get("ddq", np.zeros(nv)), dtype=float),
        arm_pose(arm, "base"),
        np.array(request.get("gravity", [0, 0, -9.81]), dtype=float),
        grapple_in_task(request, arm).translation,
    )
    bias = rnea_with_fext(*arguments, np.zeros(6))
    matrix = np.column_stack([rnea_with_fext(*arguments, np.eye(6)[k]) - bias for k in range(6)])
    return bias, matrix


def _limit(arm: dict[str, Any]) -> np.ndarray:
    override = arm["robot"].get("effort_limit")
    if override is not None:
        return np.array([np.inf if v is None else v for v in override], dtype=float)
    return np.asarray(oracle_model(arm["robot"]["model"]).effortLimit, dtype=float)


def _cvxpy_model(request: dict[str, Any]) -> tuple[cp.Problem, cp.Variable, np.ndarray]:
    problem = oracle_problem(request)
    n = problem.n_arms
    phi = cp.Variable(6 * n)
    constraints = [problem.grasp @ phi == problem.required_wrench]
    for index, arm in enumerate(request["arms"]):
        bias, matrix = _torque_map(request, arm)
        limit = _limit(arm)
        finite = np.isfinite(limit)
        tau = bias[finite] + matrix[finite] @ phi[6 * index : 6 * index + 6]
        constraints += [tau <= limit[finite], tau >= -limit[finite]]
    cost = problem.cost
    return cp.Problem(cp.Minimize(cp.quad_form(phi, cp.psd_wrap(cost))), constraints), phi, cost


def _solve_cvxpy(model: cp.Problem) -> None:
    model.solve(solver=cp.CLARABEL, tol_gap_abs=1e-10, tol_gap_rel=1e-10, tol_feas=1e-10)


def _random_binding_request(rng: np.random.Generator) -> dict[str, Any]:
    request = two_ur5_box(
        mass=float(rng.uniform(28, 45)),
        com=(float(rng.uniform(-0.1, 0.1)), float(rng.uniform(0.05, 0.15)), 0.0),
        acceleration=tuple(rng.normal(size=3) * 0.5),
    )
    for arm in request["arms"]:
        arm["cost"] = {"diagonal": rng.uniform(0.5, 2.0, 6).tolist()}
    return request


@pytest.mark.parametrize("seed", range(6))
def test_binding_effort_limits_match_cvxpy(seed: int) -> None:
    rng = np.random.default_rng(seed)
    request = _random_binding_request(rng)
    reply = solve_operation(request, OperationContext())
    assert reply["status"] == "optimal"
    assert reply["method"] != "closed_form", "the generator's limits must bind"
    model, phi_variable, cost_matrix = _cvxpy_model(request)
    _solve_cvxpy(model)
    assert model.status == cp.OPTIMAL
    expected = np.asarray(phi_variable.value).reshape(-1)
    phi = np.array([[*a["force"], *a["torque"]] for a in reply["arms"]]).reshape(-1)
    scale = max(1.0, float(np.abs(expected).max()))
    assert np.abs(phi - expected).max() <= PHI_TOLERANCE * scale
    assert phi @ cost_matrix @ phi <= (1 + COST_TOLERANCE) * float(model.value)
    # Active limits name exactly the joints at their limit.
    for arm, answer, active in zip(
        request["arms"], reply["arms"], reply["active_limits"], strict=True
    ):
        bias, matrix = _torque_map(request, arm)
        tau = bias + matrix @ np.array([*answer["force"], *answer["torque"]])
        limit = _limit(arm)
        assert np.all(np.abs(tau) <= limit * (1 + LIMIT_TOLERANCE))
        assert np.allclose(answer["joint_torques"], tau, rtol=0, atol=1e-9 * np.abs(tau).max())
        joints = oracle_model(arm["robot"]["model"]).names[1:]
        at_limit = {
            f"effort:{joints[j]}:{'max' if tau[j] > 0 else 'min'}"
            for j in range(len(tau))
            if abs(abs(tau[j]) - limit[j]) <= 1e-6 * scale
        }
        assert set(active["limits"]) == at_limit
    assert any(active["limits"] for active in reply["active_limits"])


def test_slack_effort_limits_keep_the_closed_form() -> None:
    request = two_ur5_box(mass=12.0)
    reply = solve_operation(request, OperationContext())
    assert reply["method"] == "closed_form" and reply["status"] == "optimal"
    assert all(0.0 < arm["effort_ratio"] < 1.0 for arm in reply["arms"])
    assert [a["limits"] for a in reply["active_limits"]] == [[], []]
    unlimited = two_ur5_box(mass=12.0)
    for arm in unlimited["arms"]:
        arm["robot"]["enforce_effort_limit"] = False
    # The same closed form (the limits' fast path and the kernel agree to round-off).
    unlimited_reply = solve_operation(unlimited, OperationContext())
    for left, right in zip(unlimited_reply["arms"], reply["arms"], strict=True):
        for key in ("force", "torque", "joint_torques"):
            assert np.allclose(left[key], right[key], rtol=1e-12, atol=1e-12)


def test_infeasible_effort_limits_with_the_least_squares_fallback() -> None:
    request = two_ur5_box(mass=60.0, com=(0.0, 0.15, 0.0))
    model, _, _ = _cvxpy_model(request)
    _solve_cvxpy(model)
    assert model.status == cp.INFEASIBLE
    reply = solve_operation(request, OperationContext())
    assert reply["status"] == "infeasible" and reply["arms"] == []
    request["options"] = {"on_infeasible": "least_squares"}
    reply = solve_operation(request, OperationContext())
    assert reply["status"] == "infeasible"
    remainder = np.array(
        [*reply["unallocated_wrench"]["force"], *reply["unallocated_wrench"]["torque"]]
    )
    # The closest achievable wrench, by cvxpy: min |B phi - h| within the effort limits.
    problem = oracle_problem(request)
    phi = cp.Variable(12)
    constraints = []
    for index, arm in enumerate(request["arms"]):
        bias, matrix = _torque_map(request, arm)
        limit = _limit(arm)
        tau = bias + matrix @ phi[6 * index : 6 * index + 6]
        constraints += [tau <= limit, tau >= -limit]
    closest = cp.Problem(
        cp.Minimize(cp.sum_squares(problem.grasp @ phi - problem.required_wrench)), constraints
    )
    _solve_cvxpy(closest)
    expected = problem.required_wrench - problem.grasp @ phi.value
    assert np.linalg.norm(remainder) > 1.0
    assert np.abs(remainder - expected).max() <= 1e-4 * np.abs(problem.required_wrench).max()
    for answer, arm in zip(reply["arms"], request["arms"], strict=True):
        assert answer["effort_ratio"] <= 1 + 1e-6
        assert len(answer["joint_torques"]) == len(_limit(arm))


def test_an_effort_limit_override_and_unbounded_joints() -> None:
    """The request's effort_limit replaces the URDF's; null joints are unbounded."""
    request = two_ur5_box(mass=12.0, effort_limit=[None, None, None, 5.0, 5.0, 5.0])
    reply = solve_operation(request, OperationContext())
    assert reply["status"] == "optimal" and reply["method"] != "closed_form"
    for answer in reply["arms"]:
        tau = np.array(answer["joint_torques"])
        assert np.all(np.abs(tau[3:]) <= 5.0 * (1 + LIMIT_TOLERANCE))
        assert answer["effort_ratio"] == pytest.approx(float(np.abs(tau[3:]).max() / 5.0))
    model, phi_variable, _ = _cvxpy_model(request)
    _solve_cvxpy(model)
    phi = np.array([[*a["force"], *a["torque"]] for a in reply["arms"]]).reshape(-1)
    assert np.abs(phi - phi_variable.value).max() <= PHI_TOLERANCE * max(1, np.abs(phi).max())


def test_effort_rows_are_the_normalised_torque_bounds_built_once() -> None:
    """EffortLimits' rows, joint by joint from their definition (A_j φ ≤ limit_j − τ₀_j and
    −A_j φ ≤ limit_j + τ₀_j, over ‖A_j‖; none for an unbounded or unmovable joint), and the
    same read-only arrays on every call: the fast path and the solver share them."""
    from allocsvc.allocation.limits.effort import EffortLimits

    rng = np.random.default_rng(7)
    matrix = rng.normal(size=(5, 6))
    matrix[2] = 0.0  # a joint the hand's wrench cannot move
    bias = rng.normal(size=5)
    limit = np.array([3.0, np.inf, 2.0, 4.0, 1.5])
    effort = EffortLimits(bias, matrix, limit, ("a", "b", "c", "d", "e"))
    rows, rhs, names = effort.rows()
    kept = [0, 3, 4]
    expected_rows = [matrix[j] / np.linalg.norm(matrix[j]) for j in kept]
    expected_rows += [-matrix[j] / np.linalg.norm(matrix[j]) for j in kept]
    expected_rhs = [(limit[j] - bias[j]) / np.linalg.norm(matrix[j]) for j in kept]
    expected_rhs += [(limit[j] + bias[j]) / np.linalg.norm(matrix[j]) for j in kept]
    np.testing.assert_allclose(rows, np.array(expected_rows), rtol=1e-15, atol=0)
    np.testing.assert_allclose(rhs, np.array(expected_rhs), rtol=1e-15, atol=0)
    assert names == tuple(f"effort:{j}:{side}" for side in ("max", "min") for j in "ade")
    again = effort.rows()
    assert again[0] is rows and again[1] is rhs
    assert not rows.flags.writeable and not rhs.flags.writeable


def test_an_effort_limited_closed_form_is_cross_checked_in_the_payloads_batch() -> None:
    """With a cross-check asked for, a request whose closed form keeps every joint within its
    effort limits gets the equality QP's cross-check (the same as with the limits off), in a
    batch as alone; a binding one gets its solver's answer cross-checked."""
    slack, binding = two_ur5_box(), two_ur5_box(mass=40.0, com=(0.0, 0.15, 0.0))
    unenforced = two_ur5_box()
    for request in (slack, binding, unenforced):
        request["options"] = {"cross_check": True}
    for arm in unenforced["arms"]:
        arm["robot"]["enforce_effort_limit"] = False
    context = OperationContext()
    alone = [solve_operation(request, context) for request in (slack, binding, unenforced)]
    together = [
        result if isinstance(result, dict) else {}
        for result in solve_batch([slack, binding, unenforced], context)
    ]
    assert together == alone
    assert alone[0]["method"] == "closed_form" and alone[1]["method"] != "closed_form"
    for reply in alone:
        assert reply["status"] == "optimal" and reply["cross_check"]["agrees"] is True
    assert alone[0]["cross_check"] == alone[2]["cross_check"]
    assert alone[0]["arms"] == alone[2]["arms"]
