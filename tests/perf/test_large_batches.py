"""What needs large inputs: the dispatch to the parallel kernel and the numpy fallback's chunks.

The kernels' agreement with the reference closed form on small inputs is in
`tests/kernels/test_batched_kernel.py` (the fast subset).
"""

from __future__ import annotations

import numpy as np

from allocsvc.kernels import batched

from ..kernels.test_batched_kernel import RTOL, _random


def test_parallel_and_chunked_batches_equal_serial() -> None:
    rng = np.random.default_rng(3)
    pos, com, h, cost = _random(rng, 3 * batched.PARALLEL_MIN_PROBLEMS + 17, 2)
    serial, _ = batched.solve_batch(pos, com, h, cost, parallel=False)
    done: list[int] = []
    chunked, _ = batched.solve_batch(pos, com, h, cost, chunk=1000, progress=done.append)
    parallel, _ = batched.solve_batch(pos, com, h, cost)
    assert sum(done) == len(pos) and max(done) == 1000
    np.testing.assert_array_equal(serial, chunked)
    np.testing.assert_array_equal(serial, parallel)


def test_numpy_fallback_across_its_chunks_matches_kernel() -> None:
    rng = np.random.default_rng(201)
    pos, com, h, cost = _random(rng, 2 * batched.NUMPY_CHUNK + 5, 3)
    kernel, kernel_res = batched.solve_batch(pos, com, h, cost)
    numpy_, numpy_res = batched.solve_batch_numpy(pos, com, h, cost)
    scale = np.max(np.abs(kernel), axis=(1, 2))
    assert np.max(np.max(np.abs(kernel - numpy_), axis=(1, 2)) / scale) <= RTOL
    np.testing.assert_allclose(numpy_res, kernel_res, rtol=0, atol=1e-10)
