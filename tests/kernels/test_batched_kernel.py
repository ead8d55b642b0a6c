"""The compiled kernels (serial, parallel, single problem, D·h) and their numpy fallback agree
with the reference closed form (eq. 19b/24b) on small inputs: the fast subset sees a kernel fault.

The serial and the parallel batch kernel are called directly, so that the parallel one is
checked on a batch far below the size from which `solve_batch` picks it; `tests/perf` keeps
only what needs large inputs (the dispatch to the parallel kernel, chunk boundaries).
"""

from __future__ import annotations

import numpy as np
import pytest
from numpy.typing import NDArray

from allocsvc.core.distribution import solve_closed_form
from allocsvc.core.grasp import grasp_blocks
from allocsvc.core.problem import AllocationProblem
from allocsvc.kernels import batched, fast

needs_numba = pytest.mark.skipif(not batched.HAVE_NUMBA, reason="numba is off or missing")

Array = NDArray[np.float64]
RTOL = 1e-12


def _random(rng: np.random.Generator, k: int, n: int) -> tuple[Array, Array, Array, Array]:
    com = rng.normal(size=(k, 3)) * 0.3
    pos = com[:, None, :] + rng.normal(size=(k, n, 3))
    h = rng.normal(size=(k, 6)) * 50.0
    cost = rng.uniform(0.2, 5.0, size=(k, n, 6))
    return pos, com, h, cost


def _reference(pos: Array, com: Array, h: Array, cost: Array | None) -> Array:
    n = pos.shape[0]
    blocks = np.zeros((n, 6, 6))
    blocks[:, np.arange(6), np.arange(6)] = 1.0 if cost is None else cost
    problem = AllocationProblem(grasp_blocks(pos, com), blocks, h, tuple(f"a{i}" for i in range(n)))
    return solve_closed_form(problem).wrenches


def _rel(a: Array, b: Array) -> float:
    return float(np.max(np.abs(a - b)) / max(1e-300, float(np.max(np.abs(b)))))


def _net(pos: Array, com: Array, wrenches: Array) -> Array:
    """B·φ for a batch: (K, 6)."""
    lever = pos - com[:, None, :]
    force, torque = wrenches[..., :3], wrenches[..., 3:]
    return np.concatenate([force.sum(1), (torque + np.cross(lever, force)).sum(1)], axis=1)


@pytest.mark.parametrize("n", range(1, 9))
@pytest.mark.parametrize("with_cost", [True, False])
def test_batched_kernel_matches_solve_closed_form(n: int, with_cost: bool) -> None:
    rng = np.random.default_rng(100 + n)
    pos, com, h, cost = _random(rng, 40, n)
    c = cost if with_cost else None
    wrenches, residual = batched.solve_batch(pos, com, h, c)
    for k in range(len(pos)):
        expected = _reference(pos[k], com[k], h[k], None if c is None else c[k])
        assert _rel(wrenches[k], expected) <= RTOL
    np.testing.assert_allclose(_net(pos, com, wrenches), h, rtol=0, atol=1e-10)
    assert np.all(residual <= 1e-10)


@pytest.mark.parametrize("n", [1, 2, 3, 5, 8])
@pytest.mark.parametrize("with_cost", [True, False])
def test_numpy_fallback_matches_kernel(n: int, with_cost: bool) -> None:
    rng = np.random.default_rng(200 + n)
    pos, com, h, cost = _random(rng, 50, n)
    c = cost if with_cost else None
    kernel, kernel_res = batched.solve_batch(pos, com, h, c)
    numpy_, numpy_res = batched.solve_batch_numpy(pos, com, h, c)
    scale = np.max(np.abs(kernel), axis=(1, 2))
    assert np.max(np.max(np.abs(kernel - numpy_), axis=(1, 2)) / scale) <= RTOL
    np.testing.assert_allclose(numpy_res, kernel_res, rtol=0, atol=1e-10)


@needs_numba
@pytest.mark.parametrize("n", [1, 2, 5])
@pytest.mark.parametrize("with_cost", [True, False])
def test_serial_and_parallel_kernels_match_solve_closed_form(n: int, with_cost: bool) -> None:
    rng = np.random.default_rng(400 + n)
    pos, com, h, cost = _random(rng, 9, n)
    c = cost if with_cost else None
    # The arguments as `solve_batch` passes them (read-only inputs, the stand-in cost), so the
    # signature checked is the one the warm-up compiles and requests call.
    cost_arg = batched._read_only(cost) if with_cost else batched._dummy_cost(9)
    inputs = [batched._read_only(array) for array in (pos, com, h)]
    compiled = batched.kernels()
    for kernel in (compiled.batch_serial, compiled.batch_parallel):
        wrenches, residual = np.full((9, n, 6), np.nan), np.full(9, np.nan)
        kernel(*inputs, cost_arg, with_cost, wrenches, residual)
        for k in range(len(pos)):
            expected = _reference(pos[k], com[k], h[k], None if c is None else c[k])
            assert _rel(wrenches[k], expected) <= RTOL
        np.testing.assert_allclose(residual, np.max(np.abs(_net(pos, com, wrenches) - h), 1),
                                   rtol=0, atol=1e-12)  # fmt: skip
        assert np.all(residual <= 1e-10)


def test_chunked_batches_equal_one_chunk() -> None:
    rng = np.random.default_rng(3)
    pos, com, h, cost = _random(rng, 23, 2)
    whole, _ = batched.solve_batch(pos, com, h, cost)
    done: list[int] = []
    chunked, _ = batched.solve_batch(pos, com, h, cost, chunk=5, progress=done.append)
    assert done == [5, 5, 5, 5, 3]
    np.testing.assert_array_equal(whole, chunked)


def test_zero_wrench_gives_zero_and_empty_batch_works() -> None:
    rng = np.random.default_rng(4)
    pos, com, _h, cost = _random(rng, 10, 3)
    wrenches, residual = batched.solve_batch(pos, com, np.zeros((10, 6)), cost)
    assert np.all(wrenches == 0.0) and np.all(residual == 0.0)
    empty, res = batched.solve_batch(np.zeros((0, 2, 3)), np.zeros((0, 3)), np.zeros((0, 6)))
    assert empty.shape == (0, 2, 6) and res.shape == (0,)


def test_paper_example_two_arms_at_the_com() -> None:
    # docs/design.md §2: two arms at the CoM, C_1 = I, C_2 = 2·I: arm 1 takes 2/3 of h, arm 2 1/3.
    h = np.array([[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]])
    cost = np.stack([np.ones(6), 2 * np.ones(6)])[None]
    wrenches, _ = batched.solve_batch(np.zeros((1, 2, 3)), np.zeros((1, 3)), h, cost)
    np.testing.assert_allclose(wrenches[0, 0], 2 / 3 * h[0], rtol=1e-14)
    np.testing.assert_allclose(wrenches[0, 1], 1 / 3 * h[0], rtol=1e-14)


@pytest.mark.parametrize(
    ("array", "args"),
    [
        ("grapple_positions", (np.zeros((4, 2, 2)), np.zeros((4, 3)), np.zeros((4, 6)), None)),
        ("com", (np.zeros((4, 2, 3)), np.zeros((3, 3)), np.zeros((4, 6)), None)),
        ("required_wrench", (np.zeros((4, 2, 3)), np.zeros((4, 3)), np.zeros((4, 3)), None)),
        (
            "cost_diagonal",
            (np.zeros((4, 2, 3)), np.zeros((4, 3)), np.zeros((4, 6)), np.ones((4, 3, 6))),
        ),
        (
            "cost_diagonal",
            (np.zeros((4, 2, 3)), np.zeros((4, 3)), np.zeros((4, 6)), np.zeros((4, 2, 6))),
        ),
    ],
)
def test_wrong_shapes_name_the_array(array: str, args: tuple[object, ...]) -> None:
    with pytest.raises(ValueError, match=array):
        batched.solve_batch(*args)  # type: ignore[arg-type]


@pytest.mark.parametrize("n", range(1, 9))
def test_fast_paths_match_solve_closed_form(n: int) -> None:
    rng = np.random.default_rng(300 + n)
    pos, com, h, cost = _random(rng, 12, n)
    for k in range(len(pos)):
        for c in (cost[k], None):
            expected = _reference(pos[k], com[k], h[k], c)
            assert _rel(fast.solve_one(pos[k], com[k], h[k], c), expected) <= RTOL
            wrenches, residual = fast.solve_one_with_residual(pos[k], com[k], h[k], c)
            assert _rel(wrenches, expected) <= RTOL and residual <= 1e-10
            cached = fast.CachedDistribution(pos[k], com[k], c)
            assert _rel(cached.solve(h[k]), expected) <= RTOL
            out = np.empty((n, 6))
            assert cached.solve(h[k], out) is out and _rel(out, expected) <= RTOL


def test_fast_path_converts_lists_and_other_dtypes() -> None:
    pos = [[0.3, 0.0, 0.0], [-0.3, 0.0, 0.0]]
    got = fast.solve_one(pos, [0, 0, 0], np.arange(6, dtype=np.float32))
    expected = _reference(np.array(pos), np.zeros(3), np.arange(6.0), None)
    assert _rel(got, expected) <= 1e-12


def test_cached_distribution_accepts_full_cost_blocks() -> None:
    rng = np.random.default_rng(5)
    pos, com, h, cost = _random(rng, 1, 3)
    blocks = np.zeros((3, 6, 6))
    blocks[:, np.arange(6), np.arange(6)] = cost[0]
    blocks[:, 0, 1] = blocks[:, 1, 0] = 0.05
    problem = AllocationProblem(grasp_blocks(pos[0], com[0]), blocks, h[0], ("a", "b", "c"))
    expected = solve_closed_form(problem).wrenches
    cached = fast.CachedDistribution(pos[0], com[0], blocks)
    assert _rel(cached.solve(h[0]), expected) <= RTOL
    with pytest.raises(ValueError, match="cost"):
        fast.CachedDistribution(pos[0], com[0], np.ones((3, 5)))
