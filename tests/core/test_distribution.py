"""Properties of the closed-form distribution (§ IV.4): the paper's examples, random problems."""

from __future__ import annotations

import numpy as np
import pytest

from allocsvc.core import (
    AllocationProblem,
    distribution_blocks,
    distribution_matrix,
    solve_closed_form,
)
from allocsvc.core.cost import block_diagonal
from allocsvc.core.distribution import (
    accuracy_diagnostics,
    scaled_condition_number,
    wrench_scale,
)
from allocsvc.core.grasp import grasp_blocks, grasp_matrix
from allocsvc.core.spatial import grasp_block
from allocsvc.errors import OutOfRange
from allocsvc.tolerances import ILL_CONDITIONED_THRESHOLD, RELATIVE_RESIDUAL_THRESHOLD

from ..random_problems import random_problem, random_spd

SEEDS = range(12)
ARM_COUNTS = (1, 2, 3, 5, 8, 16)


def test_paper_one_axis_example() -> None:
    """§ IV.4: one axis, two effectors, B = (1, 1), C = diag(1, 2) ⇒ D = (2/3, 1/3)ᵀ."""
    d = distribution_matrix(np.array([[1.0, 1.0]]), np.diag([1.0, 2.0]))
    np.testing.assert_allclose(d, [[2 / 3], [1 / 3]], rtol=0, atol=1e-15)


def test_paper_six_d_example_at_the_com() -> None:
    """Two arms at the CoM with C_1 = I, C_2 = 2I: arm 1 takes 2/3 of h, arm 2 takes 1/3."""
    h = np.array([3.0, -1.0, 9.81, 0.4, -0.2, 0.7])
    problem = AllocationProblem(
        grasp_blocks(np.zeros((2, 3)), np.zeros(3)),
        np.stack([np.eye(6), 2 * np.eye(6)]),
        h,
        ("one", "two"),
    )
    result = solve_closed_form(problem)
    np.testing.assert_allclose(result.wrenches[0], 2 / 3 * h, atol=1e-14)
    np.testing.assert_allclose(result.wrenches[1], 1 / 3 * h, atol=1e-14)


def test_paper_six_d_example_at_a_common_point_off_the_com() -> None:
    """Same grapple point p ≠ c: φ_1 = 2·φ_2 = (2/3)·B_0⁻¹·h."""
    point = np.array([0.4, -0.3, 0.2])
    com = np.array([0.05, 0.1, -0.1])
    h = np.array([1.0, 2.0, 3.0, -0.5, 0.25, 1.5])
    problem = AllocationProblem(
        grasp_blocks(np.stack([point, point]), com),
        np.stack([np.eye(6), 2 * np.eye(6)]),
        h,
        ("one", "two"),
    )
    result = solve_closed_form(problem)
    b0_inverse_h = np.linalg.solve(grasp_block(point - com), h)
    np.testing.assert_allclose(result.wrenches[0], 2 / 3 * b0_inverse_h, atol=1e-13)
    np.testing.assert_allclose(result.wrenches[0], 2 * result.wrenches[1], atol=1e-13)


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("n_arms", ARM_COUNTS)
def test_d_is_a_rank_six_right_inverse(seed: int, n_arms: int) -> None:
    """B·D = I and rank D = 6, whatever the geometry and SPD costs."""
    problem = random_problem(np.random.default_rng(seed), n_arms)
    d = solve_closed_form(problem).distribution
    np.testing.assert_allclose(problem.grasp @ d, np.eye(6), atol=1e-10)
    assert np.linalg.matrix_rank(d) == 6


@pytest.mark.parametrize("seed", SEEDS)
def test_no_static_internal_forces(seed: int) -> None:
    """h = 0 ⇒ φ = 0."""
    base = random_problem(np.random.default_rng(seed), 4)
    problem = AllocationProblem(base.grasp_blocks, base.cost_blocks, np.zeros(6), base.arm_names)
    assert np.array_equal(solve_closed_form(problem).wrenches, np.zeros((4, 6)))


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("n_arms", ARM_COUNTS)
def test_block_form_equals_general_form(seed: int, n_arms: int) -> None:
    """Eq. 24b (block-diagonal C) equals eq. 19b on the full 6n × 6n matrices."""
    problem = random_problem(np.random.default_rng(seed), n_arms)
    general = distribution_matrix(problem.grasp, problem.cost)
    blocks = distribution_blocks(problem.grasp_blocks, problem.cost_blocks).reshape(-1, 6)
    np.testing.assert_allclose(blocks, general, rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("n_arms", (1, 2, 4, 9))
def test_agrees_with_a_plain_kkt_solve(seed: int, n_arms: int) -> None:
    """[[2C, Bᵀ], [B, 0]]·[φ; λ] = [0; h] gives the same φ."""
    problem = random_problem(np.random.default_rng(seed), n_arms)
    size = 6 * n_arms
    kkt = np.block([[2 * problem.cost, problem.grasp.T], [problem.grasp, np.zeros((6, 6))]])
    rhs = np.concatenate([np.zeros(size), problem.required_wrench])
    phi = np.linalg.solve(kkt, rhs)[:size]
    result = solve_closed_form(problem)
    np.testing.assert_allclose(result.phi, phi, rtol=1e-9, atol=1e-10)
    assert result.residual < 1e-10


@pytest.mark.parametrize("seed", SEEDS)
def test_general_coupled_cost(seed: int) -> None:
    """Eq. 19b for a non-block-diagonal SPD C: feasible and stationary (C·φ ∈ range Bᵀ)."""
    rng = np.random.default_rng(seed)
    b = grasp_matrix(rng.normal(size=(3, 3)), np.zeros(3))
    c = random_spd(rng, 18)
    h = rng.normal(size=6)
    phi = distribution_matrix(b, c) @ h
    np.testing.assert_allclose(b @ phi, h, atol=1e-10)
    multipliers, *_ = np.linalg.lstsq(b.T, c @ phi, rcond=None)
    np.testing.assert_allclose(b.T @ multipliers, c @ phi, atol=1e-10)


@pytest.mark.parametrize("seed", SEEDS)
def test_single_arm_is_the_unique_inverse(seed: int) -> None:
    """n = 1: φ = B⁻¹·h whatever the cost."""
    problem = random_problem(np.random.default_rng(seed), 1)
    expected = np.linalg.solve(problem.grasp, problem.required_wrench)
    np.testing.assert_allclose(solve_closed_form(problem).phi, expected, rtol=1e-10, atol=1e-10)


@pytest.mark.parametrize("seed", SEEDS)
def test_optimality_against_feasible_perturbations(seed: int) -> None:
    """Every φ* + δ with δ ∈ null B costs more than φ*."""
    rng = np.random.default_rng(seed)
    problem = random_problem(rng, 3)
    result = solve_closed_form(problem)
    _, _, vt = np.linalg.svd(problem.grasp)
    for _ in range(20):
        delta = vt[6:].T @ rng.normal(size=12) * rng.uniform(1e-3, 10)
        perturbed = result.phi + delta
        assert perturbed @ problem.cost @ perturbed > result.cost


@pytest.mark.parametrize("seed", SEEDS)
def test_internal_wrench_keeps_the_net_wrench(seed: int) -> None:
    """φ = D·h + (I − D·B)·φ_int: same B·φ = h, and exactly that formula."""
    rng = np.random.default_rng(seed)
    base = random_problem(rng, 3)
    squeeze = rng.normal(size=18) * 20
    problem = AllocationProblem(
        base.grasp_blocks,
        base.cost_blocks,
        base.required_wrench,
        base.arm_names,
        internal_wrench=squeeze,
    )
    result = solve_closed_form(problem)
    d, b = result.distribution, problem.grasp
    expected = d @ problem.required_wrench + (np.eye(18) - d @ b) @ squeeze
    np.testing.assert_allclose(result.phi, expected, rtol=1e-10, atol=1e-9)
    assert result.residual < 1e-9
    assert not np.allclose(result.phi, solve_closed_form(base).phi)


def test_cost_and_residual_are_reported() -> None:
    problem = random_problem(np.random.default_rng(3), 2)
    result = solve_closed_form(problem)
    assert result.cost == pytest.approx(
        float(result.phi @ block_diagonal(problem.cost_blocks) @ result.phi), rel=1e-12
    )
    # B·φ summed in another order (the full B here, the blocks there): equal to round-off of h.
    round_off = 16 * np.finfo(float).eps * float(np.max(np.abs(problem.required_wrench)))
    assert result.residual == pytest.approx(
        float(np.max(np.abs(problem.grasp @ result.phi - problem.required_wrench))), abs=round_off
    )


def test_ill_conditioned_geometry_is_refined_to_accuracy() -> None:
    """Arms 1 µm apart, 1e4 m from the CoM, cost ratio 1e12: the plain solve misses h by ≈ 2e-5
    relative; iterative refinement brings it under 1e-9, so no warning is owed."""
    positions = np.array([[1e4, 0.0, 0.0], [1e4, 1e-6, 0.0]])
    problem = AllocationProblem(
        grasp_blocks(positions, np.zeros(3)),
        np.stack([np.eye(6), 1e12 * np.eye(6)]),
        np.array([1.0, 2.0, 3.0, 4.0, 5.0, 6.0]),
        ("a", "b"),
    )
    result = solve_closed_form(problem)
    assert result.residual / 6.0 <= 1e-9
    assert 1e8 < result.condition_number < 1e10  # large, but under the warning threshold
    assert result.diagnostics == ()


def test_condition_number_above_threshold_is_flagged() -> None:
    """1 nm apart at 1e6 m: scaled cond(M) ≈ 4e12 > 1e10 — the answer carries the warning."""
    positions = np.array([[1e6, 0.0, 0.0], [1e6, 1e-9, 0.0]])
    problem = AllocationProblem(
        grasp_blocks(positions, np.zeros(3)),
        np.stack([np.eye(6), np.eye(6)]),
        np.array([1.0, 2.0, 3.0, 4.0, 5.0, 6.0]),
        ("a", "b"),
    )
    result = solve_closed_form(problem)
    assert result.condition_number > 1e10
    assert [d.code for d in result.diagnostics] == ["ill_conditioned"]
    assert result.diagnostics[0].condition_number == result.condition_number


def test_well_conditioned_problem_has_no_warning() -> None:
    assert solve_closed_form(random_problem(np.random.default_rng(0), 2)).diagnostics == ()


def kkt_squeeze_oracle(problem: AllocationProblem) -> np.ndarray:
    """min (φ − φ_int)ᵀC(φ − φ_int) subject to B·φ = h, by one dense KKT solve in long double."""
    b = problem.grasp.astype(np.longdouble)
    c = block_diagonal(problem.cost_blocks).astype(np.longdouble)
    squeeze = np.asarray(problem.internal_wrench, dtype=np.longdouble)
    n = c.shape[0]
    kkt = np.block([[2 * c, b.T], [b, np.zeros((6, 6), dtype=np.longdouble)]])
    rhs = np.concatenate([2 * c @ squeeze, problem.required_wrench.astype(np.longdouble)])
    # numpy's solve has no long-double LAPACK: refine a double solve in long double instead.
    solution = np.linalg.solve(kkt.astype(float), rhs.astype(float)).astype(np.longdouble)
    for _ in range(3):
        solution += np.linalg.solve(kkt.astype(float), (rhs - kkt @ solution).astype(float))
    return np.asarray(solution[:n], dtype=float)


def test_a_squeeze_on_an_ill_conditioned_grasp_is_refined_to_accuracy() -> None:
    """Arms 1 µm apart, 1e4 m from the CoM, cost ratio 1e12, and a commanded squeeze: the
    answer meets B·φ = h to 1e-9 with no warning and is the KKT solution of the squeezed cost
    (the squeeze's null-B part, computed here without D)."""
    positions = np.array([[1e4, 0.0, 0.0], [1e4, 1e-6, 0.0]])
    squeeze = np.array([30.0, -20.0, 5.0, 1.0, 2.0, -3.0, -30.0, 20.0, -5.0, 0.5, -1.0, 2.0])
    problem = AllocationProblem(
        grasp_blocks(positions, np.zeros(3)),
        np.stack([np.eye(6), 1e12 * np.eye(6)]),
        np.array([1.0, 2.0, 3.0, 4.0, 5.0, 6.0]),
        ("a", "b"),
        internal_wrench=squeeze,
    )
    result = solve_closed_form(problem)
    assert result.residual <= 1e-9 * 30.0
    assert result.diagnostics == ()
    expected = kkt_squeeze_oracle(problem)
    np.testing.assert_allclose(result.phi, expected, rtol=0, atol=1e-6 * np.max(np.abs(expected)))


def test_wrenches_out_of_float_range_are_out_of_range_not_an_answer() -> None:
    """A squeeze of 1.5e308 N on two arms at the CoM: B·φ_int = 3e308 is not a float."""
    squeeze = np.zeros(12)
    squeeze[0] = squeeze[6] = 1.5e308
    problem = AllocationProblem(
        grasp_blocks(np.zeros((2, 3)), np.zeros(3)),
        np.stack([np.eye(6), np.eye(6)]),
        np.zeros(6),
        ("a", "b"),
        internal_wrench=squeeze,
    )
    with np.errstate(all="ignore"), pytest.raises(OutOfRange) as raised:
        solve_closed_form(problem)
    assert raised.value.quantity == "wrenches"
    assert str(raised.value) == "the wrenches overflow the floating-point range"


def test_finite_wrenches_whose_net_overflows_are_out_of_range() -> None:
    """Two arms 1e9 m either side of the CoM share 1e300 N: each arm's φ is finite, the lever
    arms' moments (±5e308 N m) of B·φ are not."""
    problem = AllocationProblem(
        grasp_blocks(np.array([[0.0, 1e9, 0.0], [0.0, -1e9, 0.0]]), np.zeros(3)),
        np.stack([np.eye(6), np.eye(6)]),
        np.array([1e300, 0.0, 0.0, 0.0, 0.0, 0.0]),
        ("a", "b"),
    )
    phi = distribution_blocks(problem.grasp_blocks, problem.cost_blocks) @ problem.required_wrench
    assert np.all(np.isfinite(phi))  # the wrenches themselves are floats
    with np.errstate(all="ignore"), pytest.raises(OutOfRange) as raised:
        solve_closed_form(problem)
    assert raised.value.quantity == "wrenches"


def test_a_cost_that_overflows_is_out_of_range_with_its_reason() -> None:
    """Two arms share 1e10 N at weight 1e300: φ (5e9 N each) and D are floats, φᵀCφ ≈ 5e319
    is not."""
    problem = AllocationProblem(
        grasp_blocks(np.array([[0.0, 1.0, 0.0], [0.0, -1.0, 0.0]]), np.zeros(3)),
        np.stack([1e300 * np.eye(6), 1e300 * np.eye(6)]),
        np.array([1e10, 0.0, 0.0, 0.0, 0.0, 0.0]),
        ("a", "b"),
    )
    phi = distribution_blocks(problem.grasp_blocks, problem.cost_blocks) @ problem.required_wrench
    np.testing.assert_allclose(phi.reshape(2, 6)[:, 0], [5e9, 5e9], rtol=1e-12)
    with np.errstate(all="ignore"), pytest.raises(OutOfRange) as raised:
        solve_closed_form(problem)
    assert raised.value.quantity == "cost"
    assert str(raised.value) == (
        "the cost phi^T C phi overflows the floating-point range: the required wrench and "
        "the costs are too large together; state them in other units"
    )


def test_the_accuracy_warning_starts_strictly_beyond_its_thresholds() -> None:
    """At exactly the conditioning threshold, or a relative residual of exactly its threshold,
    the answer is not flagged; the next float above either is."""
    h = np.array([0.0, 2.0, 0.0, 0.0, -4.0, 0.0])  # wrench scale 4 (a power of two: exact)
    at_residual = RELATIVE_RESIDUAL_THRESHOLD * 4.0
    assert accuracy_diagnostics(at_residual, h, ILL_CONDITIONED_THRESHOLD) == ()
    beyond_condition = np.nextafter(ILL_CONDITIONED_THRESHOLD, np.inf)
    beyond_residual = np.nextafter(at_residual, np.inf)
    for residual, condition in ((at_residual, beyond_condition), (beyond_residual, 1.0)):
        (warning,) = accuracy_diagnostics(residual, h, condition)
        assert warning.code == "ill_conditioned" and warning.condition_number == condition


def test_the_accuracy_warning_says_what_it_measured() -> None:
    h = np.array([0.0, 0.0, 8.0, 0.0, 0.0, 0.0])
    (warning,) = accuracy_diagnostics(8e-6, h, 2.5e11)
    assert warning.message == (
        "M = B C^-1 B^T is ill-conditioned (scaled condition number 2.5e+11); "
        "relative residual 1e-06"
    )


@pytest.mark.parametrize(
    ("m", "message"),
    [
        (np.array([[1.0, 0.0], [0.0, np.inf]]), "M = B C^-1 B^T is not finite: the lever arms or "
         "the costs are out of floating-point range"),
        (np.diag([1.0, 0.0]), "M = B C^-1 B^T is not finite: the lever arms or the costs are "
         "out of floating-point range"),
        (np.ones((2, 2)), "M = B C^-1 B^T is numerically singular: the lever arms or the costs "
         "span more than floating-point precision"),
    ],
    ids=["inf", "zero-diagonal", "singular"],
)  # fmt: skip
def test_an_unusable_m_is_out_of_range_with_its_reason(m: np.ndarray, message: str) -> None:
    with np.errstate(all="ignore"), pytest.raises(OutOfRange) as raised:
        scaled_condition_number(m)
    assert (str(raised.value), raised.value.quantity) == (message, "distribution")


def test_a_singular_cost_block_is_out_of_range_not_a_crash() -> None:
    """A zero cost block (C_i not invertible) from a library caller: a refusal naming D."""
    blocks = grasp_blocks(np.array([[0.0, 1.0, 0.0], [0.0, -1.0, 0.0]]), np.zeros(3))
    with pytest.raises(OutOfRange) as raised:
        distribution_blocks(blocks, np.stack([np.eye(6), np.zeros((6, 6))]))
    assert raised.value.quantity == "distribution"
    assert str(raised.value) == (
        "M = B C^-1 B^T is numerically singular: the lever arms or the costs are out of "
        "floating-point range"
    )


def test_the_wrench_scale_has_no_absolute_floor() -> None:
    """Relative residuals are relative to the task's own size, however small (1 only when
    everything is zero)."""
    tiny = np.full(6, 1e-6)
    assert wrench_scale(tiny) == 1e-6
    assert wrench_scale(tiny, np.array([0.0, -3e-6])) == 3e-6
    assert wrench_scale(np.zeros(6), np.zeros(12)) == 1.0


def test_no_arms_give_an_empty_grasp_matrix() -> None:
    assert grasp_matrix(np.zeros((0, 3)), np.zeros(3)).shape == (6, 0)
