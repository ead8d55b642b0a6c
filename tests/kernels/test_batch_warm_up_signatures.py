"""The batch kernels' warm-ups compile the signatures that every caller's batches call.

numba compiles one machine-code version per argument-type signature: a read-only array, or a
non-contiguous one, is another type. `solve_batch` hands the kernels read-only inputs and a
stand-in cost of one layout, whoever calls it — the library and the CLI with arrays of their
own, the service with views of a received payload, a columnar batch whose h comes from the
load state — so that the warm-ups (`batched.warm_up`, `columnar.warm_up`) leave nothing to
compile inside a request. Before, a batch of 2 to 63 problems without costs, a received batch
with h from the load state and a direct call on writable arrays each compiled a signature of
their own at their first call.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from allocsvc.codec import columnar
from allocsvc.codec.npz import npz_bytes, read_npz
from allocsvc.kernels import batched

pytestmark = pytest.mark.skipif(not batched.HAVE_NUMBA, reason="numba is off or missing")


def _signatures() -> dict[str, tuple[Any, ...]]:
    compiled = batched.kernels()
    return {
        name: tuple(getattr(compiled, name).signatures)
        for name in ("batch_serial", "batch_parallel")
    }


def _batch(k: int, seed: int) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    return {
        "grapple_positions": rng.normal(size=(k, 2, 3)),
        "com": rng.normal(size=(k, 3)) * 0.1,
        "required_wrench": rng.normal(size=(k, 6)),
        "cost_diagonal": rng.uniform(0.5, 2.0, size=(k, 2, 6)),
    }


def _load_state(k: int, seed: int) -> dict[str, np.ndarray]:
    arrays = _batch(k, seed)
    del arrays["required_wrench"]
    arrays["mass"] = np.full(k, 3.0)
    return arrays


def test_every_callers_batches_add_no_signature_to_the_warm_ups() -> None:
    batched.warm_up()
    columnar.warm_up()
    warmed = _signatures()
    assert all(warmed.values()), warmed  # the warm-ups compiled both kernels
    sizes = (1, 2, 5, batched.PARALLEL_MIN_PROBLEMS, batched.PARALLEL_MIN_PROBLEMS + 3)
    for seed, k in enumerate(sizes):
        own = _batch(k, seed)
        for cost in (own["cost_diagonal"], None):  # the library's and the CLI's own arrays
            batched.solve_batch(own["grapple_positions"], own["com"], own["required_wrench"], cost)
        for arrays in (own, _load_state(k, seed)):
            for names in (tuple(arrays), tuple(n for n in arrays if n != "cost_diagonal")):
                received = read_npz(bytes(npz_bytes({n: arrays[n] for n in names})))
                answer = columnar.solve_columnar(received, 10**6, 16)
                assert np.all(answer["status"] == 0), (k, names)
    assert _signatures() == warmed


def test_an_empty_batch_calls_no_kernel() -> None:
    batched.warm_up()
    warmed = _signatures()
    wrenches, residual = batched.solve_batch(
        np.zeros((0, 2, 3)), np.zeros((0, 3)), np.zeros((0, 6)), None
    )
    assert wrenches.shape == (0, 2, 6) and residual.shape == (0,)
    assert _signatures() == warmed
