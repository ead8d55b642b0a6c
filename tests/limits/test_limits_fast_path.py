"""The fast path: the closed form is returned exactly when it satisfies every limit.

If φ* = D h satisfies the limits it minimises the cost over a superset of the feasible set, so
it is the constrained optimum; allocsvc then answers ``closed_form`` without calling a solver.
Threshold: a violation ≤ 1e-10 · max(1, max|h|, max|φ*|) counts as satisfied (round-off of a
limit that φ* touches); anything above goes to a solver.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from allocsvc.allocation import SolveOptions
from allocsvc.allocation.limits import (
    ArmLimits,
    FrictionLimits,
    allocate_with_limits,
    solver_choice,
)
from allocsvc.allocation.limits import allocate as limits_allocate
from allocsvc.allocation.limits.stream_cache import PreparedProblem
from allocsvc.core.distribution import solve_closed_form
from allocsvc.core.problem import AllocationProblem

from .problems import arm_slacks, random_limited_problem


def _limits_around(
    problem: AllocationProblem, phi: np.ndarray, offsets: np.ndarray
) -> tuple[ArmLimits, ...]:
    """Grapple-frame force/torque boxes at φ's components shifted outward by `offsets`.

    offsets has shape (n, 12): [force_max, −force_min, torque_max, −torque_min] slack per arm;
    a negative entry puts φ outside by that much.
    """
    out = []
    for i, lim in enumerate(problem.limits or ()):
        assert lim is not None
        rotation = lim.rotation_grapple_to_task
        f = rotation.T @ phi[6 * i : 6 * i + 3]
        t = rotation.T @ phi[6 * i + 3 : 6 * i + 6]
        o = offsets[i]
        out.append(
            ArmLimits(
                rotation_frame_to_task=rotation,
                rotation_grapple_to_task=rotation,
                force_max=f + o[0:3],
                force_min=f - o[3:6],
                torque_max=t + o[6:9],
                torque_min=t - o[9:12],
            )
        )
    return tuple(out)


class NoSolver:
    """Stands in for every solver entry point: any call fails the test."""

    def __call__(self, *args: object, **kwargs: object) -> None:
        raise AssertionError("the fast path must not call a solver")


def test_fast_path_iff_the_closed_form_satisfies_every_limit(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    rng = np.random.default_rng(11)
    taken = skipped = 0
    for trial in range(40):
        base, _ = random_limited_problem(rng, int(rng.integers(2, 7)), "cone")
        closed = solve_closed_form(base).phi
        offsets = rng.uniform(0.01, 5.0, (base.n_arms, 12))
        violate = trial % 2 == 1
        if violate:
            arm, component = rng.integers(base.n_arms), rng.integers(12)
            amount = float(rng.choice([1e-6, 1e-3, 1.0]))
            offsets[arm, component] = -amount
            # Keep min ≤ max: the opposite bound of the same component moves out as far.
            paired = component + 3 if component % 6 < 3 else component - 3
            offsets[arm, paired] = amount + 1.0
        problem = replace(base, limits=_limits_around(base, closed, offsets))
        slacks = [
            min(arm_slacks(lim, closed[6 * i : 6 * i + 6]).values())
            for i, lim in enumerate(problem.limits or ())
            if lim is not None
        ]
        satisfied = min(slacks) >= 0.0
        assert satisfied == (not violate)
        with monkeypatch.context() as patch:
            if satisfied:
                patch.setattr(limits_allocate, "solve_program", NoSolver())
                patch.setattr(solver_choice, "solve_program", NoSolver())
                patch.setattr(PreparedProblem, "solve", NoSolver())
            allocation = allocate_with_limits(problem)
        assert allocation.status == "optimal"
        assert (allocation.method == "closed_form") == satisfied
        assert allocation.wrenches is not None
        if satisfied:
            taken += 1
            np.testing.assert_allclose(allocation.wrenches.reshape(-1), closed, atol=1e-12)
            assert allocation.active_limits == tuple(() for _ in range(base.n_arms))
        else:
            skipped += 1
            assert np.max(np.abs(allocation.wrenches.reshape(-1) - closed)) > 0.0
    assert taken >= 15 and skipped >= 15


def test_a_limit_touching_the_closed_form_keeps_the_fast_path_and_is_active() -> None:
    rng = np.random.default_rng(12)
    base, _ = random_limited_problem(rng, 3, "cone")
    closed = solve_closed_form(base).phi
    offsets = np.full((3, 12), 2.0)
    offsets[1, 2] = 0.0  # arm 1's force_max.z passes through φ*
    problem = replace(base, limits=_limits_around(base, closed, offsets))
    allocation = allocate_with_limits(problem)
    assert allocation.method == "closed_form"
    assert allocation.active_limits is not None
    assert allocation.active_limits[1] == ("force_max.z",)
    assert allocation.active_limits[0] == allocation.active_limits[2] == ()


def test_a_violation_just_above_the_threshold_goes_to_the_solver() -> None:
    rng = np.random.default_rng(13)
    base, _ = random_limited_problem(rng, 3, "cone")
    closed = solve_closed_form(base).phi
    scale = max(1.0, float(np.max(np.abs(closed))), float(np.max(np.abs(base.required_wrench))))
    for violation, expected in ((1e-11 * scale, "closed_form"), (1e-8 * scale, "daqp")):
        offsets = np.full((3, 12), 2.0)
        offsets[0, 0] = -violation
        problem = replace(base, limits=_limits_around(base, closed, offsets))
        assert allocate_with_limits(problem).method == expected


def test_fast_path_with_friction_and_cross_check() -> None:
    """A friction contact the closed form already satisfies; the cross-check is separate."""
    rng = np.random.default_rng(14)
    base, _ = random_limited_problem(rng, 2, "cone")
    closed = solve_closed_form(base).phi
    limits = []
    for i, lim in enumerate(base.limits or ()):
        assert lim is not None
        f_grapple = lim.rotation_grapple_to_task.T @ closed[6 * i : 6 * i + 3]
        # Flip the grapple so that its +z follows the closed form's push: then μ can cover it.
        rotation = lim.rotation_grapple_to_task @ np.diag(
            [1.0, np.sign(f_grapple[2]), np.sign(f_grapple[2])]
        )
        f_grapple = rotation.T @ closed[6 * i : 6 * i + 3]
        mu = 1.5 * float(np.linalg.norm(f_grapple[:2])) / abs(float(f_grapple[2]))
        limits.append(ArmLimits(rotation_grapple_to_task=rotation, friction=FrictionLimits(mu=mu)))
    problem = replace(base, limits=tuple(limits))
    allocation = allocate_with_limits(problem, SolveOptions(cross_check=True))
    assert allocation.method == "closed_form" and allocation.status == "optimal"
    assert allocation.cross_check is not None
    assert allocation.cross_check.solver == "clarabel_socp"
    assert allocation.cross_check.agrees
    assert allocation.cross_check.max_abs_diff < 1e-6 * np.max(np.abs(closed))
