"""Co-/counter-active splits (§ IV.4 points 2–4, eq. 25–28)."""

from __future__ import annotations

import numpy as np
import pytest

from allocsvc.core import counteractive_basis, euclidean_split, physical_split, solve_closed_form
from allocsvc.core.problem import AllocationProblem

from ..random_problems import random_problem

SEEDS = range(10)


def _setup(seed: int, n_arms: int = 3, weight: float | None = None):  # type: ignore[no-untyped-def]
    rng = np.random.default_rng(seed)
    problem = random_problem(rng, n_arms)
    if weight is not None:
        problem = AllocationProblem(
            problem.grasp_blocks,
            np.stack([weight * np.eye(6)] * n_arms),
            problem.required_wrench,
            problem.arm_names,
        )
    d = solve_closed_form(problem).distribution
    phi = rng.normal(size=6 * n_arms) * 30
    return rng, problem, d, phi


@pytest.mark.parametrize("seed", SEEDS)
def test_physical_counteractive_part_moves_nothing(seed: int) -> None:
    _, problem, d, phi = _setup(seed)
    split = physical_split(phi, problem.grasp, d)
    np.testing.assert_allclose(problem.grasp @ split.counteractive, 0, atol=1e-10)
    np.testing.assert_allclose(split.coactive + split.counteractive, phi, atol=1e-12)
    np.testing.assert_allclose(split.net, problem.grasp @ phi, atol=1e-12)


@pytest.mark.parametrize("seed", SEEDS)
def test_physical_split_is_c_orthogonal(seed: int) -> None:
    """⟨φ⁺, φ⁻⟩_C = 0, and D·B is a projector."""
    _, problem, d, phi = _setup(seed)
    split = physical_split(phi, problem.grasp, d)
    c = problem.cost
    assert abs(split.coactive @ c @ split.counteractive) < 1e-8 * (phi @ c @ phi)
    projector = d @ problem.grasp
    np.testing.assert_allclose(projector @ projector, projector, atol=1e-10)


@pytest.mark.parametrize("seed", SEEDS)
def test_optimal_wrench_has_no_counteractive_part(seed: int) -> None:
    _, problem, d, _ = _setup(seed)
    optimal = solve_closed_form(problem).phi
    for splitter in (physical_split, euclidean_split):
        np.testing.assert_allclose(splitter(optimal, problem.grasp, d).counteractive, 0, atol=1e-9)


@pytest.mark.parametrize("seed", SEEDS)
def test_split_is_relative_to_the_nominal(seed: int) -> None:
    rng, problem, d, phi = _setup(seed)
    nominal = rng.normal(size=phi.shape)
    split = physical_split(phi, problem.grasp, d, nominal)
    np.testing.assert_allclose(
        split.counteractive,
        physical_split(phi - nominal, problem.grasp, d).counteractive,
        atol=1e-10,
    )
    np.testing.assert_allclose(
        physical_split(nominal, problem.grasp, d, nominal).counteractive, 0, atol=1e-12
    )


@pytest.mark.parametrize("seed", SEEDS)
def test_euclidean_counteractive_part_is_orthogonal_to_range_d(seed: int) -> None:
    """Dᵀ·φ⁻ = 0, and φ⁻ lies in S⁻ = C·null B (eq. 27–28)."""
    _, problem, d, phi = _setup(seed)
    split = euclidean_split(phi, problem.grasp, d)
    np.testing.assert_allclose(d.T @ split.counteractive, 0, atol=1e-9)
    basis = counteractive_basis(problem.grasp, problem.cost)
    np.testing.assert_allclose(
        basis @ (basis.T @ split.counteractive), split.counteractive, atol=1e-9
    )


@pytest.mark.parametrize("seed", SEEDS)
def test_counteractive_basis(seed: int) -> None:
    """A has 6n − 6 orthonormal columns with Dᵀ·A = 0."""
    _, problem, d, _ = _setup(seed, n_arms=4)
    basis = counteractive_basis(problem.grasp, problem.cost)
    assert basis.shape == (24, 18)
    np.testing.assert_allclose(basis.T @ basis, np.eye(18), atol=1e-12)
    np.testing.assert_allclose(d.T @ basis, 0, atol=1e-10)


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("weight", [1.0, 3.5])
def test_splits_coincide_for_c_equal_a_identity(seed: int, weight: float) -> None:
    """Eq. 25: for C = a·I the physical and the Euclidean split are the same."""
    _, problem, d, phi = _setup(seed, weight=weight)
    physical = physical_split(phi, problem.grasp, d)
    euclidean = euclidean_split(phi, problem.grasp, d)
    np.testing.assert_allclose(physical.counteractive, euclidean.counteractive, atol=1e-9)


@pytest.mark.parametrize("seed", SEEDS)
def test_splits_differ_for_anisotropic_costs(seed: int) -> None:
    """For C ≠ a·I the Euclidean counter-active part generally has B·φ⁻ ≠ 0."""
    _, problem, d, phi = _setup(seed)
    physical = physical_split(phi, problem.grasp, d)
    euclidean = euclidean_split(phi, problem.grasp, d)
    assert np.max(np.abs(physical.counteractive - euclidean.counteractive)) > 1e-3
    assert np.max(np.abs(problem.grasp @ euclidean.counteractive)) > 1e-3
