"""Infeasible problems: detected, never answered with a wrong φ; least squares and its remainder.

The least-squares answer (min ‖Bφ − h‖ over the limits, then the cheapest φ there) is checked
against cvxpy without trusting either side's vector, s = max(1, max|h|):

- the distance ‖u‖, u = h − Bφ, which both minimise directly: ours ≤ cvxpy's + 1e-7 s;
- the remainder vector through its optimality condition: uᵀB(φ' − φ) ≤ 0 for all feasible φ'
  (computed in cvxpy as a normalised gap): ≤ 1e-9 for linear limits (DAQP solves the QP form
  exactly; measured ≤ 2e-12), ≤ 1e-5 with cones (interior point, measured ≤ 5e-7). Comparing u
  with cvxpy's vector would test cvxpy: a wrench sliding along the achievable set's boundary by
  d costs only d²/(2‖u‖), so its u is loose by ≈ √(2‖u‖ε) (measured gaps 1e-4);
- stage 2: the cost is at most cvxpy's cheapest φ reaching the same net wrench (same band),
  × (1 + 1e-7) for linear limits, × (1 + 1e-4) with cones (band 1e-8 s after an interior-point
  stage 1, within which the cost may move by ≈ 1e-5);
- the analytic cases to 1e-6 N.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, replace

import numpy as np
import pytest

from allocsvc.allocation import SolveOptions
from allocsvc.allocation.limits import (
    ArmLimits,
    FrictionLimits,
    allocate_with_limits,
    limit_constraints,
)
from allocsvc.allocation.limits.least_squares import BAND, EXACT_BAND
from allocsvc.allocation.limits.stream_cache import PreparedProblem
from allocsvc.codec.dispatch import handle_payload
from allocsvc.codec.operations import OperationContext
from allocsvc.core.grasp import grasp_blocks
from allocsvc.core.problem import AllocationProblem
from allocsvc.errors import SolverFailed
from allocsvc.solvers import SOLVERS
from allocsvc.solvers.quadratic_program import QuadraticProgram
from allocsvc.solvers.solution import QPSolution

from .problems import (
    CONE_KINDS,
    closest_wrench_gap,
    cvxpy_cheapest_at,
    cvxpy_closest_distance,
    cvxpy_reference,
    margins,
    random_limited_problem,
)

WEIGHT = 10.0 * 9.81

LEAST_SQUARES = SolveOptions(on_infeasible="least_squares")


def squeeze_grasp(mu: float, normal_max: float, model: str = "cone") -> AllocationProblem:
    """Two arms at y = ±0.2 m pushing horizontally on a 10 kg load (grapple +z towards it)."""
    rotations = []
    for side in (1.0, -1.0):
        z = np.array([0.0, -side, 0.0])  # into the load
        x = np.array([1.0, 0.0, 0.0])
        rotations.append(np.stack([x, np.cross(z, x), z], axis=1))
    limits = tuple(
        ArmLimits(
            rotation_grapple_to_task=r,
            friction=FrictionLimits(mu=mu, normal_max=normal_max, model=model),  # type: ignore[arg-type]
        )
        for r in rotations
    )
    return AllocationProblem(
        grasp_blocks=grasp_blocks(np.array([[0.0, 0.2, 0.0], [0.0, -0.2, 0.0]]), np.zeros(3)),
        cost_blocks=np.stack([np.eye(6)] * 2),
        required_wrench=np.array([0.0, 0.0, WEIGHT, 0.0, 0.0, 0.0]),
        arm_names=("left", "right"),
        limits=limits,
    )


def test_friction_that_cannot_hold_the_weight_is_infeasible() -> None:
    problem = squeeze_grasp(mu=0.5, normal_max=50.0)
    allocation = allocate_with_limits(problem)
    assert allocation.status == "infeasible"
    assert allocation.wrenches is None and allocation.cost is None
    assert allocation.unallocated_wrench is None
    assert any(d.code == "infeasible" for d in allocation.diagnostics)


def test_least_squares_gives_the_closest_wrench_and_its_remainder() -> None:
    """Each arm can lift at most μ·normal_max = 25 N: 50 N of the 98.1 N stay unallocated."""
    problem = squeeze_grasp(mu=0.5, normal_max=50.0)
    allocation = allocate_with_limits(problem, LEAST_SQUARES)
    assert allocation.status == "infeasible"
    assert allocation.wrenches is not None and allocation.unallocated_wrench is not None
    np.testing.assert_allclose(
        allocation.unallocated_wrench, [0, 0, WEIGHT - 50.0, 0, 0, 0], atol=1e-6
    )
    np.testing.assert_allclose(allocation.wrenches[:, 2], [25.0, 25.0], atol=1e-6)
    np.testing.assert_allclose(np.abs(allocation.wrenches[:, 1]), [50.0, 50.0], atol=1e-6)
    assert allocation.active_limits is not None
    for active in allocation.active_limits:
        assert {"friction_cone", "normal_max"} <= set(active)
    phi = allocation.wrenches.reshape(-1)
    assert min(margins(problem, phi).values()) >= -1e-7 * WEIGHT
    remainder = problem.required_wrench - problem.grasp @ phi
    np.testing.assert_allclose(remainder, allocation.unallocated_wrench, atol=1e-12)


def test_enough_normal_force_makes_it_feasible_and_squeezing() -> None:
    """μ f_n ≥ W/2 per arm: f_n = 98.1 N; the optimum squeezes although h has no squeeze."""
    allocation = allocate_with_limits(squeeze_grasp(mu=0.5, normal_max=200.0))
    assert allocation.status == "optimal" and allocation.wrenches is not None
    np.testing.assert_allclose(np.abs(allocation.wrenches[:, 1]), [WEIGHT, WEIGHT], rtol=1e-7)


def test_limits_that_admit_no_wrench_at_all() -> None:
    """force_max.z (grapple) = 5 N below normal_min = 10 N: nothing to approximate either."""
    base = squeeze_grasp(mu=0.5, normal_max=50.0)
    first = base.limits[0] if base.limits else None
    assert first is not None
    broken = replace(
        first,
        force_max=np.array([np.inf, np.inf, 5.0]),
        friction=FrictionLimits(mu=0.5, normal_min=10.0),
    )
    problem = replace(base, limits=(broken, base.limits[1] if base.limits else None))
    for options in (SolveOptions(), LEAST_SQUARES):
        allocation = allocate_with_limits(problem, options)
        assert allocation.status == "infeasible"
        assert allocation.wrenches is None and allocation.unallocated_wrench is None


@pytest.mark.parametrize("kind", ["normal_max", "force_box_grapple", "pyramid", "mixed"])
def test_least_squares_matches_cvxpy_on_random_infeasible_problems(kind: str) -> None:
    rng = np.random.default_rng(["normal_max", "force_box_grapple", "pyramid", "mixed"].index(kind))
    for _ in range(4):
        feasible, _ = random_limited_problem(rng, int(rng.integers(2, 6)), kind)
        h = feasible.required_wrench
        direction = rng.normal(size=6)
        direction[3:] *= 0.2
        problem = replace(
            feasible, required_wrench=h + 200.0 * direction / np.linalg.norm(direction)
        )
        if kind != "pyramid":
            assert cvxpy_reference(problem) is None, "the push must make it infeasible"
        allocation = allocate_with_limits(problem, LEAST_SQUARES)
        if kind == "pyramid" and allocation.status == "optimal":
            continue  # a pyramid is a cone: every direction may stay achievable
        assert allocation.status == "infeasible"
        assert allocation.wrenches is not None and allocation.unallocated_wrench is not None
        phi = allocation.wrenches.reshape(-1)
        scale = max(1.0, float(np.max(np.abs(problem.required_wrench))))
        assert min(margins(problem, phi).values()) >= -1e-7 * max(scale, np.max(np.abs(phi)))
        exact = kind not in CONE_KINDS  # DAQP's exact stage 1 for linear limits
        length = float(np.linalg.norm(allocation.unallocated_wrench))
        assert length <= cvxpy_closest_distance(problem) + 1e-7 * scale
        gap = closest_wrench_gap(problem, phi, radius=scale)
        assert gap <= (1e-9 if exact else 1e-5), gap
        band = (EXACT_BAND if exact else BAND) * scale
        cheapest = cvxpy_cheapest_at(problem, problem.grasp @ phi, band=band)
        cost = float(phi @ problem.cost @ phi)
        assert cost <= float(cheapest @ problem.cost @ cheapest) * (1 + (1e-7 if exact else 1e-4))


def test_strict_turns_infeasible_into_an_error_on_the_wire() -> None:
    request = {
        "load": {},
        "required_wrench": {"force": [0, 0, 100.0], "torque": [0, 0, 0]},
        "arms": [
            {"name": "a", "grapple": {}, "limits": {"frame": "task", "force_max": [10, 10, 10]}},
        ],
        "options": {"strict": True},
    }
    outcome = handle_payload("solve", json.dumps(request).encode(), OperationContext())
    assert not outcome.ok
    assert json.loads(outcome.body)["error"]["code"] == "infeasible"
    request["options"] = {"strict": False}
    outcome = handle_payload("solve", json.dumps(request).encode(), OperationContext())
    reply = json.loads(outcome.body)
    assert outcome.ok and reply["status"] == "infeasible" and reply["arms"] == []
    request["options"] = {"on_infeasible": "least_squares"}
    reply = json.loads(
        handle_payload("solve", json.dumps(request).encode(), OperationContext()).body
    )
    assert reply["status"] == "infeasible"
    assert reply["arms"][0]["force"] == pytest.approx([0, 0, 10.0], abs=1e-7)
    assert reply["unallocated_wrench"]["force"] == pytest.approx([0, 0, 90.0], abs=1e-6)
    assert reply["active_limits"] == [{"name": "a", "limits": ["force_max.z"]}]


def test_infeasible_cross_check_compares_the_remainder() -> None:
    allocation = allocate_with_limits(
        squeeze_grasp(mu=0.5, normal_max=50.0), SolveOptions(cross_check=True)
    )
    assert allocation.status == "infeasible" and allocation.cross_check is not None
    assert allocation.cross_check.solver == "cvxpy"
    assert allocation.cross_check.agrees


@dataclass
class LyingBackend:
    """Claims success with an answer that breaks the limits (shifted off the optimum)."""

    name: str = "daqp"
    supports_cones: bool = False

    def solve(self, program: QuadraticProgram) -> QPSolution:
        true = SOLVERS["clarabel_socp"].solve(program)
        if true.x is None:
            return true
        return QPSolution(self.name, true.x + 5.0, True, "solved", 0.0)


def test_a_solver_that_lies_is_caught_and_the_next_one_answers(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    rng = np.random.default_rng(21)
    problem, _ = random_limited_problem(rng, 3, "pyramid")
    monkeypatch.setitem(SOLVERS, "daqp", LyingBackend())
    monkeypatch.setattr(PreparedProblem, "solve", lambda self, kind, solver, program: None)
    allocation = allocate_with_limits(problem)
    assert allocation.status == "optimal" and allocation.method == "quadprog"
    assert any(d.code == "solver_fallback" for d in allocation.diagnostics)
    assert allocation.wrenches is not None
    constraints = limit_constraints(list(problem.limits or ()))
    assert constraints.max_violation(allocation.wrenches.reshape(-1)) <= 1e-9
    # Named explicitly, the liar is not replaced: solver_failed.
    with pytest.raises(SolverFailed):
        allocate_with_limits(problem, SolveOptions(solver="daqp"))


def test_the_answer_is_never_off_the_limits_near_infeasibility() -> None:
    """Sweep normal_max across the feasibility edge (98.1 N): optimal ⇔ feasible, else no φ."""
    for normal_max in (97.0, 98.0, 98.09, 98.11, 99.0, 120.0):
        allocation = allocate_with_limits(squeeze_grasp(mu=0.5, normal_max=normal_max))
        feasible = 0.5 * normal_max * 2 >= WEIGHT
        assert allocation.status == ("optimal" if feasible else "infeasible"), normal_max
        if feasible:
            assert allocation.wrenches is not None
            phi = allocation.wrenches.reshape(-1)
            problem = squeeze_grasp(mu=0.5, normal_max=normal_max)
            assert min(margins(problem, phi).values()) >= -1e-7 * WEIGHT
            assert math.isclose(float(np.sum(allocation.wrenches[:, 2])), WEIGHT, rel_tol=1e-9)
