"""Constrained allocation against an independent cvxpy formulation, one family per limit kind.

Seeded random problems where the limits bind (the closed form violates them, checked). What is
compared, and to what tolerance:

- φ against cvxpy (Clarabel at 1e-10, V-representation pyramids): ≤ PHI_TOLERANCE[kind] ·
  max(1, max|φ|). Linear families: both sides are exact to ≈ 1e-9 (measured ≤ 3e-8 relative,
  the cvxpy side being the less accurate). Cone families: two interior-point answers on a cone
  boundary agree to ≈ 2e-6 relative (measured; cvxpy's answer has the *higher* cost), hence 2e-5.
- the cost φᵀCφ: ours is never above cvxpy's by more than 1e-8 relative (ours is the optimum).
- every limit margin, computed here from the fields: ≥ −1e-7 · max(1, max|φ|).
- B φ = h: residual ≤ 1e-9 · max(1, max|h|) (answers are polished onto B φ = h).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from allocsvc.allocation import SolveOptions
from allocsvc.allocation.limits import STREAM_CACHE, allocate_with_limits, limit_constraints

from .problems import (
    CONE_KINDS,
    KINDS,
    arm_slacks,
    cvxpy_reference,
    margins,
    random_limited_problem,
)

LINEAR_PHI_TOLERANCE = 1e-7
CONE_PHI_TOLERANCE = 2e-5
COST_TOLERANCE = 1e-8
MARGIN_TOLERANCE = 1e-7
RESIDUAL_TOLERANCE = 1e-9
ACTIVE_TOLERANCE = 1e-6

TRIALS = 6


@pytest.mark.parametrize("kind", KINDS)
def test_binding_limits_match_cvxpy(kind: str) -> None:
    rng = np.random.default_rng(KINDS.index(kind) + 100)
    phi_tolerance = CONE_PHI_TOLERANCE if kind in CONE_KINDS else LINEAR_PHI_TOLERANCE
    for trial in range(TRIALS):
        n = int(rng.integers(2, 9))
        problem, phi_f = random_limited_problem(rng, n, kind, internal=trial % 3 == 2)
        constraints = limit_constraints(list(problem.limits or ()))
        assert constraints.max_violation(phi_f) == 0.0, "the generator's φ_f must be feasible"

        allocation = allocate_with_limits(problem)
        assert allocation.status == "optimal"
        assert allocation.method != "closed_form", "the limits must bind in these families"
        assert allocation.wrenches is not None
        phi = allocation.wrenches.reshape(-1)
        reference = cvxpy_reference(problem)
        assert reference is not None
        scale = max(1.0, float(np.max(np.abs(phi))))

        assert np.max(np.abs(phi - reference)) <= phi_tolerance * scale, (kind, trial)
        cost = float(phi @ problem.cost @ phi)
        reference_cost = float(reference @ problem.cost @ reference)
        if problem.internal_wrench is None:
            assert cost <= reference_cost * (1 + COST_TOLERANCE) + COST_TOLERANCE
        assert min(margins(problem, phi).values()) >= -MARGIN_TOLERANCE * scale
        h = problem.required_wrench
        residual = float(np.max(np.abs(problem.grasp @ phi - h)))
        assert residual <= RESIDUAL_TOLERANCE * max(1.0, float(np.max(np.abs(h))))
        assert allocation.residual == pytest.approx(residual, abs=1e-12)


@pytest.mark.parametrize("kind", KINDS)
def test_active_limits_are_the_ones_with_zero_slack(kind: str) -> None:
    """Reported active ⇔ the independently computed slack is ≤ 1e-6 · scale; ≥ 1 binds."""
    rng = np.random.default_rng(KINDS.index(kind) + 200)
    for _ in range(3):
        problem, _ = random_limited_problem(rng, int(rng.integers(2, 6)), kind)
        allocation = allocate_with_limits(problem)
        assert allocation.wrenches is not None and allocation.active_limits is not None
        scale = max(1.0, float(np.max(np.abs(allocation.wrenches))))
        for limits, wrench, active in zip(
            problem.limits or (), allocation.wrenches, allocation.active_limits, strict=True
        ):
            assert limits is not None
            slacks = arm_slacks(limits, wrench)
            expected = {name for name, slack in slacks.items() if slack <= 1e-9 * scale}
            # Everything clearly at zero slack is reported; nothing clearly slack is.
            assert expected <= set(active), (slacks, active)
            for name in active:
                assert slacks[name] <= ACTIVE_TOLERANCE * scale * 1.01, (name, slacks)
        assert any(allocation.active_limits), "a binding family must report an active limit"


def test_the_stream_cache_does_not_change_answers() -> None:
    """The same problem answered from a warm cache (sessions updated in place) and cold."""
    rng = np.random.default_rng(5)
    for kind in ("cone", "pyramid", "mixed"):
        problem, _ = random_limited_problem(rng, 4, kind)
        STREAM_CACHE.clear()
        cold = allocate_with_limits(problem)
        for scale in (0.9, 1.1, 1.0):
            warm = allocate_with_limits(
                replace(problem, required_wrench=problem.required_wrench * scale)
            )
        assert STREAM_CACHE.hits >= 3
        assert cold.wrenches is not None and warm.wrenches is not None
        tolerance = 1e-6 if kind in CONE_KINDS else 1e-9
        assert np.max(np.abs(cold.wrenches - warm.wrenches)) <= tolerance * np.max(
            np.abs(cold.wrenches)
        )


def test_method_qp_skips_the_fast_path_but_agrees_with_it() -> None:
    rng = np.random.default_rng(9)
    problem, _ = random_limited_problem(rng, 3, "force_box_task")
    loose = tuple(
        None
        if lim is None
        else type(lim)(
            rotation_frame_to_task=lim.rotation_frame_to_task,
            rotation_grapple_to_task=lim.rotation_grapple_to_task,
            frame=lim.frame,
            force_max=np.full(3, 1e4),
        )
        for lim in problem.limits or ()
    )
    loose_problem = replace(problem, limits=loose)
    fast = allocate_with_limits(loose_problem)
    solved = allocate_with_limits(loose_problem, SolveOptions(method="qp"))
    assert fast.method == "closed_form" and solved.method == "daqp"
    assert fast.wrenches is not None and solved.wrenches is not None
    assert np.max(np.abs(fast.wrenches - solved.wrenches)) <= 1e-9 * np.max(np.abs(fast.wrenches))
