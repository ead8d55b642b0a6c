"""Scale invariance of every answer: the mathematics guarantees it, so every solve path keeps it.

For min φᵀCφ s.t. Bφ = h and the limits:

- a uniform cost factor k (C → kC) leaves φ unchanged;
- scaling h, the squeeze and every limit bound by k (a heavier load, newtons → kilonewtons)
  scales φ by k (friction coefficients and torsion lengths are scale-free).

Checked for the closed form, every QP backend (``method: qp`` and with binding linear limits),
the exact cone and torsion (conic backends), least squares on infeasible problems and the
stream cache, over costs k ∈ [1e-12, 1e12] and loads k ∈ [1e-6, 1e6], with seeded hypothesis
examples. The tolerance is `scale_invariance_tolerance(method)` (allocsvc/tolerances.py).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from allocsvc.allocation import Allocation, SolveOptions, allocate
from allocsvc.allocation.limits import ArmLimits, FrictionLimits, StreamCache, allocate_with_limits
from allocsvc.core.problem import AllocationProblem
from allocsvc.solvers import available_solvers
from allocsvc.tolerances import scale_invariance_tolerance

from ..limits.problems import random_limited_problem
from ..random_problems import random_problem

SEEDS = st.integers(min_value=0, max_value=2**16)
COST_EXPONENTS = st.floats(min_value=-12.0, max_value=12.0)
LOAD_EXPONENTS = st.floats(min_value=-6.0, max_value=6.0)
EXAMPLES = settings(derandomize=True, max_examples=12, deadline=None)

QP_BACKENDS = [s for s in available_solvers() if s not in ("clarabel_socp", "cvxpy")]
CONE_BACKENDS = [s for s in ("clarabel_socp", "cvxpy") if s in available_solvers()]
LINEAR_FAMILIES = ("force_box_grapple", "torque_box", "pyramid")
CONE_FAMILIES = ("cone", "torsion", "force_norm", "mixed")


def with_cost_factor(problem: AllocationProblem, factor: float) -> AllocationProblem:
    """C → factor · C."""
    return replace(problem, cost_blocks=problem.cost_blocks * factor)


def _scaled_friction(friction: FrictionLimits | None, factor: float) -> FrictionLimits | None:
    if friction is None:
        return None
    return replace(
        friction,
        normal_min=friction.normal_min * factor,
        normal_max=None if friction.normal_max is None else friction.normal_max * factor,
    )


def _times(value: np.ndarray | float | None, factor: float) -> object:
    return None if value is None else value * factor


def with_load_factor(problem: AllocationProblem, factor: float) -> AllocationProblem:
    """h, φ_int and every bound → factor · (the same): the same problem in other force units."""
    limits = None
    if problem.limits is not None:
        limits = tuple(
            None
            if lim is None
            else replace(
                lim,
                force_min=_times(lim.force_min, factor),
                force_max=_times(lim.force_max, factor),
                torque_min=_times(lim.torque_min, factor),
                torque_max=_times(lim.torque_max, factor),
                force_norm_max=_times(lim.force_norm_max, factor),
                torque_norm_max=_times(lim.torque_norm_max, factor),
                friction=_scaled_friction(lim.friction, factor),
            )
            for lim in problem.limits
        )
    return replace(
        problem,
        required_wrench=problem.required_wrench * factor,
        internal_wrench=_times(problem.internal_wrench, factor),  # type: ignore[arg-type]
        limits=limits,
    )


def wrenches_of(allocation: Allocation) -> np.ndarray:
    assert allocation.wrenches is not None, allocation
    return allocation.wrenches.reshape(-1)


def assert_same_phi(expected: np.ndarray, actual: np.ndarray, method: str) -> None:
    scale = float(np.max(np.abs(expected)))
    error = float(np.max(np.abs(actual - expected)))
    assert error <= scale_invariance_tolerance(method) * scale, (method, error / scale)


@given(seed=SEEDS, exponent=COST_EXPONENTS)
@EXAMPLES
def test_closed_form_ignores_a_uniform_cost_factor(seed: int, exponent: float) -> None:
    problem = random_problem(np.random.default_rng(seed), 1 + seed % 6)
    reference = wrenches_of(allocate(problem))
    scaled = allocate(with_cost_factor(problem, 10.0**exponent), SolveOptions(cross_check=True))
    assert scaled.status == "optimal", scaled.cross_check
    assert_same_phi(reference, wrenches_of(scaled), "closed_form")


@given(seed=SEEDS, exponent=LOAD_EXPONENTS)
@EXAMPLES
def test_closed_form_scales_with_the_load(seed: int, exponent: float) -> None:
    problem = random_problem(np.random.default_rng(seed), 1 + seed % 6)
    squeeze = np.random.default_rng(seed).normal(size=6 * problem.n_arms)
    problem = replace(problem, internal_wrench=squeeze)
    factor = 10.0**exponent
    reference = wrenches_of(allocate(problem))
    scaled = allocate(with_load_factor(problem, factor), SolveOptions(cross_check=True))
    assert scaled.status == "optimal", scaled.cross_check
    assert_same_phi(reference, wrenches_of(scaled) / factor, "closed_form")


@pytest.mark.parametrize("solver", QP_BACKENDS + CONE_BACKENDS)
@given(seed=SEEDS, cost=COST_EXPONENTS, load=LOAD_EXPONENTS)
@settings(derandomize=True, max_examples=6, deadline=None)
def test_every_backend_on_the_equality_qp(solver: str, seed: int, cost: float, load: float) -> None:
    """method qp with a named backend, at any cost and load scale: the closed form's φ."""
    problem = random_problem(np.random.default_rng(seed), 2 + seed % 4)
    reference = wrenches_of(allocate(problem))
    factor = 10.0**load
    scaled = with_load_factor(with_cost_factor(problem, 10.0**cost), factor)
    answer = allocate(scaled, SolveOptions(method="qp", solver=solver))
    assert answer.method == solver
    assert_same_phi(reference, wrenches_of(answer) / factor, solver)


def _limited(seed: int, family: str) -> AllocationProblem:
    rng = np.random.default_rng(seed)
    problem, _ = random_limited_problem(rng, 2 + seed % 3, family, internal=seed % 2 == 1)
    return problem


LIMITED_CASES = [(family, solver, False) for family in LINEAR_FAMILIES for solver in QP_BACKENDS]
LIMITED_CASES += [(family, solver, True) for family in CONE_FAMILIES for solver in CONE_BACKENDS]
"""Binding boxes and pyramids on every QP backend; cones, torsion and norm bounds on both conic
backends, cross-checked."""


@pytest.mark.parametrize(("family", "solver", "cones"), LIMITED_CASES)
@given(seed=SEEDS, cost=COST_EXPONENTS, load=LOAD_EXPONENTS)
@settings(derandomize=True, max_examples=4, deadline=None)
def test_binding_limits_at_any_scale(
    family: str, solver: str, cones: bool, seed: int, cost: float, load: float
) -> None:
    problem = _limited(seed, family)
    options = SolveOptions(solver=solver, cross_check=cones)
    reference = allocate_with_limits(problem, options, cache=StreamCache(0))
    factor = 10.0**load
    scaled = with_load_factor(with_cost_factor(problem, 10.0**cost), factor)
    answer = allocate_with_limits(scaled, options, cache=StreamCache(0))
    assert reference.status == answer.status == "optimal", answer.cross_check
    if not cones:  # exact active sets: the same limits bind at every scale
        assert answer.active_limits == reference.active_limits
    assert_same_phi(wrenches_of(reference), wrenches_of(answer) / factor, solver)


def _overloaded(seed: int) -> AllocationProblem:
    """A friction grasp with normal_max, asked to lift 200 N more than it was built for."""
    problem = _limited(seed, "normal_max")
    lift = np.array([0.0, 0.0, 200.0, 0.0, 0.0, 0.0])
    return replace(problem, required_wrench=problem.required_wrench + lift, internal_wrench=None)


@given(seed=SEEDS, cost=COST_EXPONENTS, load=LOAD_EXPONENTS)
@settings(derandomize=True, max_examples=8, deadline=None)
def test_least_squares_at_any_scale(seed: int, cost: float, load: float) -> None:
    """Infeasible: the closest achievable wrench and the remainder scale with the load."""
    problem = _overloaded(seed)
    options = SolveOptions(on_infeasible="least_squares")
    reference = allocate_with_limits(problem, options, cache=StreamCache(0))
    factor = 10.0**load
    scaled = with_load_factor(with_cost_factor(problem, 10.0**cost), factor)
    answer = allocate_with_limits(scaled, options, cache=StreamCache(0))
    assert reference.status == answer.status == "infeasible"
    assert reference.unallocated_wrench is not None and answer.unallocated_wrench is not None
    tolerance = scale_invariance_tolerance(answer.method)
    remainder = reference.unallocated_wrench
    np.testing.assert_allclose(
        answer.unallocated_wrench / factor, remainder, atol=tolerance * np.abs(remainder).max()
    )
    assert_same_phi(wrenches_of(reference), wrenches_of(answer) / factor, answer.method)


@given(seed=SEEDS, load=LOAD_EXPONENTS)
@settings(derandomize=True, max_examples=8, deadline=None)
def test_the_stream_cache_answers_every_scale_as_a_fresh_solve(seed: int, load: float) -> None:
    """One cached geometry, h (and the squeeze) at another scale: the cached solver sessions,
    set up on the scaled program, answer exactly what a fresh solve does."""
    cache = StreamCache()
    base = _limited(seed, ("cone", "pyramid", "mixed")[seed % 3])
    allocate_with_limits(base, cache=cache)  # fills the entry and its sessions
    factor = 10.0**load
    # h and φ_int only: the limits stay, so the cache entry (keyed on B, C and the limits) hits.
    moved = replace(
        base,
        required_wrench=base.required_wrench * factor,
        internal_wrench=_times(base.internal_wrench, factor),  # type: ignore[arg-type]
    )
    cached = allocate_with_limits(moved, cache=cache)
    assert cache.hits >= 1
    fresh = allocate_with_limits(moved, cache=StreamCache(0))
    assert cached.status == fresh.status
    assert cached.method == fresh.method
    if fresh.wrenches is not None:
        assert_same_phi(wrenches_of(fresh), wrenches_of(cached), fresh.method)


def test_limits_of_an_unlimited_arm_stay_none() -> None:
    """The helper keeps arms without limits as they are (guards the helper itself)."""
    problem = replace(
        random_problem(np.random.default_rng(0), 2),
        limits=(None, ArmLimits(force_norm_max=5.0)),
    )
    scaled = with_load_factor(problem, 10.0)
    assert scaled.limits is not None and scaled.limits[0] is None
    assert scaled.limits[1] is not None and scaled.limits[1].force_norm_max == 50.0
