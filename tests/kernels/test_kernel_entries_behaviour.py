"""The closed form's small entry points as a library caller uses them (`kernels.fast`,
`kernels.batched`, the program kernels' array helpers), on small inputs, numba on or off.

The oracle is D = C⁻¹Bᵀ(BC⁻¹Bᵀ)⁻¹ written here with numpy from the grapple positions relative
to the CoM; the helpers' outputs are checked against what their docstrings promise.
"""

from __future__ import annotations

import time

import numpy as np
import pytest

from allocsvc.kernels import batched, fast, program_rows, programs

POSITIONS = np.array([[0.4, 0.1, 0.0], [-0.3, 0.2, 0.1], [0.1, -0.35, -0.05]])
COM = np.array([0.05, -0.02, 0.1])
COST = np.array([[1.0, 2.0, 3.0, 0.5, 0.7, 0.9], [2.0, 1.0, 1.0, 1.0, 1.0, 1.0],
                 [0.5, 0.5, 4.0, 2.0, 3.0, 1.0]])  # fmt: skip
H = np.array([3.0, -2.0, 40.0, 0.5, -1.5, 0.25])


def oracle(cost: np.ndarray | None = None) -> np.ndarray:
    """φ = C⁻¹Bᵀ(BC⁻¹Bᵀ)⁻¹h, per arm (n, 6)."""
    blocks = []
    for r in POSITIONS - COM:
        cross = np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])
        blocks.append(np.block([[np.eye(3), np.zeros((3, 3))], [cross, np.eye(3)]]))
    b = np.hstack(blocks)
    c_inv = np.diag(1.0 / (np.ones(18) if cost is None else cost.reshape(-1)))
    return np.asarray(c_inv @ b.T @ np.linalg.solve(b @ c_inv @ b.T, H)).reshape(3, 6)


@pytest.mark.parametrize("cost", [None, COST])
def test_solve_one_is_the_closed_form_about_the_com(cost: np.ndarray | None) -> None:
    np.testing.assert_allclose(fast.solve_one(POSITIONS, COM, H, cost), oracle(cost),
                               rtol=1e-10, atol=1e-12)  # fmt: skip
    wrenches, residual = fast.solve_one_with_residual(POSITIONS, COM, H, cost)
    np.testing.assert_allclose(wrenches, oracle(cost), rtol=1e-10, atol=1e-12)
    assert 0.0 <= residual < 1e-12


@pytest.mark.parametrize("shape", [(18,), (3, 6)])
def test_a_cached_distribution_solves_into_a_given_array(shape: tuple[int, ...]) -> None:
    cached = fast.CachedDistribution(POSITIONS, COM, COST)
    out = np.full(shape, np.nan)
    assert cached.solve(H, out) is out
    np.testing.assert_allclose(out.reshape(3, 6), oracle(COST), rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(cached.solve(H), oracle(COST), rtol=1e-10, atol=1e-12)


def test_the_fast_paths_warm_up_runs_and_says_how_long_it_took() -> None:
    """Each warm-up returns the seconds it took (within the time the call took), and with
    numba it leaves both batch kernels compiled."""
    for warm_up in (fast.warm_up, batched.warm_up):
        started = time.perf_counter()
        seconds = warm_up()
        elapsed = time.perf_counter() - started
        assert isinstance(seconds, float) and 0.0 < seconds <= elapsed
    if batched.HAVE_NUMBA:
        compiled = batched.kernels()
        assert compiled.batch_serial.signatures and compiled.batch_parallel.signatures


def test_a_batch_solves_into_given_outputs_and_refuses_misfits() -> None:
    pos, com, h = POSITIONS[None].repeat(2, 0), COM[None].repeat(2, 0), H[None].repeat(2, 0)
    out, residual = np.full((2, 3, 6), np.nan), np.full(2, np.nan)
    got, got_residual = batched.solve_batch(pos, com, h, COST[None].repeat(2, 0), out=out,
                                            residual=residual)  # fmt: skip
    assert got is out and got_residual is residual
    np.testing.assert_allclose(out[1], oracle(COST), rtol=1e-10, atol=1e-12)
    assert np.all(residual < 1e-12)
    with pytest.raises(ValueError) as raised:
        batched.solve_batch(pos, com, h, out=np.empty((2, 3, 5)))
    assert str(raised.value) == "out must be a C-contiguous float64 array of shape (2, 3, 6)"


@pytest.mark.skipif(batched.HAVE_NUMBA, reason="numba serves: the engine is available")
def test_the_numba_engine_asked_for_without_numba_is_refused() -> None:
    with pytest.raises(ValueError) as raised:
        batched.solve_batch(POSITIONS[None], COM[None], H[None], engine="numba")
    assert str(raised.value) == "engine 'numba' asked for, but numba is not available"


def test_each_engine_runs_the_kernel_its_docstring_names() -> None:
    """`uses_numba`: ``numba`` and ``auto`` run the compiled kernel whenever numba serves,
    ``auto-process`` only from NUMBA_MIN_PROBLEMS_PER_PROCESS problems on, ``numpy`` never; an
    unknown engine is refused by name."""
    least = batched.NUMBA_MIN_PROBLEMS_PER_PROCESS
    for k in (1, least - 1, least):
        assert batched.uses_numba("auto", k) is batched.HAVE_NUMBA
        assert batched.uses_numba("numpy", k) is False
        assert batched.uses_numba("auto-process", k) is (batched.HAVE_NUMBA and k >= least)
        if batched.HAVE_NUMBA:
            assert batched.uses_numba("numba", k) is True
    with pytest.raises(ValueError) as raised:
        batched.uses_numba("Numba", 1)
    assert str(raised.value) == "unknown engine 'Numba'"


def test_the_program_kernels_array_helpers() -> None:
    rows, rhs = programs.rows_of(None, None, 4)
    assert rows.shape == (0, 4) and rhs.shape == (0,)
    lower, upper = programs.bounds_of(np.array([1.0, -2.0]), None, 2)
    assert lower.tolist() == [1.0, -2.0] and upper.tolist() == [np.inf, np.inf]
    lower, upper = programs.bounds_of(None, np.array([3.0, 4.0]), 2)
    assert lower.tolist() == [-np.inf, -np.inf] and upper.tolist() == [3.0, 4.0]
    assert programs.bounds_of(None, None, 2)[0].shape == (0,)
    layout, work = programs.equality_batch_layout([6, 12, 6])
    per_request = layout[program_rows.SECTIONS :].reshape(-1, 2).tolist()
    assert per_request == [[0, 0], [6, 36], [18, 180]]
    assert work.shape[0] == layout[program_rows.SECTIONS - 1] + 3  # the last section: 3 flags


@pytest.mark.parametrize("seed", range(4))
def test_the_kernels_condition_bound_is_gershgorin_times_the_trace_of_the_inverse(
    seed: int,
) -> None:
    """OUT_CONDITION_BOUND = max row sum of |A| · ‖L⁻¹‖_F², A = S M S (S = diag(M)^-½),
    L L^T = A; ‖L⁻¹‖_F² = trace(A⁻¹). Computed here with numpy from B and C: an upper bound of
    cond(A), and the reply's cheap filter for the accuracy warning."""
    from allocsvc.codec.solve import decode_request
    from allocsvc.kernels import request_rows as rows
    from allocsvc.kernels.requests import solve_packed

    from ..oracle import oracle_problem
    from ..random_problems import random_request

    rng = np.random.default_rng(seed)
    request = random_request(rng, 2 + seed % 3, ("matrix", "diagonal")[seed % 2], "load")
    _, load_row, arm_rows = decode_request(0, request, False, 16)
    loads = np.array(load_row, dtype=float).reshape(1, rows.LOAD_FIELDS)
    arms = np.array(arm_rows, dtype=float).reshape(-1, rows.ARM_FIELDS)
    _, summary = solve_packed(loads, arms, np.array([0, arms.shape[0]], dtype=np.int64))
    assert summary[0, rows.OUT_STATUS] == rows.SOLVED
    problem = oracle_problem(request)
    m = problem.grasp @ np.linalg.solve(problem.cost, problem.grasp.T)
    s = 1.0 / np.sqrt(np.diag(m))
    a = m * s[:, None] * s[None, :]
    bound = float(np.abs(a).sum(axis=1).max() * np.trace(np.linalg.inv(a)))
    assert summary[0, rows.OUT_CONDITION_BOUND] == pytest.approx(bound, rel=1e-9)
    assert np.linalg.cond(a) <= bound
