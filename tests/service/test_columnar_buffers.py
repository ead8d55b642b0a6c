"""The columnar answer written where it is sent from: the reply's ``.npz`` laid out before the
kernel runs (`allocsvc.codec.npz.PreparedNpz`), the status codes, and the process's malloc
keeping large blocks (`allocsvc.transport.keep_large_blocks`)."""

from __future__ import annotations

import io
import subprocess
import sys
import zipfile

import numpy as np
import pytest

from allocsvc.codec import columnar, npz
from allocsvc.kernels import batched
from allocsvc.tolerances import RELATIVE_RESIDUAL_THRESHOLD

from ..random_problems import random_columnar_batch


def _batch(k: int, n: int = 2, seed: int = 3) -> dict[str, np.ndarray]:
    return random_columnar_batch(k, n, seed)


@pytest.mark.parametrize("k", [0, 1, 5, 3000])
def test_prepared_npz_is_the_archive_write_npz_writes(
    k: int, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(npz, "_dos_stamp", lambda: (0x6000, 0x5A91))  # both: the same stamp
    rng = np.random.default_rng(k)
    arrays = {
        "wrenches": rng.normal(size=(k, 3, 6)),
        "residual": rng.normal(size=k),
        "status": rng.integers(0, 2, k).astype(np.int8),
    }
    prepared = npz.PreparedNpz({name: (a.shape, a.dtype) for name, a in arrays.items()})
    for name, array in arrays.items():
        prepared.arrays[name][...] = array
    sealed = bytes(prepared.seal())
    assert sealed == bytes(npz.npz_bytes(arrays))
    with zipfile.ZipFile(io.BytesIO(sealed)) as archive:
        assert archive.testzip() is None  # every CRC-32 checks
    with np.load(io.BytesIO(sealed)) as loaded:
        for name, array in arrays.items():
            np.testing.assert_array_equal(loaded[name], array)


def test_the_service_answer_is_the_kernel_output_in_an_npz() -> None:
    arrays = _batch(2000)
    payload = bytes(npz.npz_bytes(arrays))
    outcome = columnar.handle_columnar("solve", payload, 10_000, 4)
    assert outcome.ok
    wrenches, residual = batched.solve_batch_numpy(
        arrays["grapple_positions"],
        arrays["com"],
        arrays["required_wrench"],
        arrays["cost_diagonal"],
    )
    with np.load(io.BytesIO(bytes(outcome.body))) as answer:
        assert answer.files == list(columnar.OUTPUT_ARRAYS)
        np.testing.assert_allclose(answer["wrenches"], wrenches, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(answer["residual"], residual, atol=1e-9)
        assert answer["status"].dtype == np.int8
        np.testing.assert_array_equal(answer["status"], np.zeros(2000, np.int8))


def test_problem_status_against_the_max_abs_h_oracle() -> None:
    rng = np.random.default_rng(8)
    k = 400
    h = rng.normal(size=(k, 6)) * rng.choice([0.0, 1e-3, 1.0, 1e4], size=(k, 1))
    scale = np.abs(h).max(axis=1)  # the oracle: max|h| per problem, 1 for h = 0
    scale[scale == 0.0] = 1.0
    limit = RELATIVE_RESIDUAL_THRESHOLD * scale
    residual = limit * rng.choice([0.5, 1.0, 2.0], size=k)  # below, at and above the limit
    expected = (residual > limit).astype(np.int8)
    assert 0 < expected.sum() < k
    np.testing.assert_array_equal(columnar.problem_status(h, residual), expected)
    into = np.full(k, 7, np.int8)
    assert columnar.problem_status(h, residual, out=into) is into
    np.testing.assert_array_equal(into, expected)


FAULTS_PER_ROUND = """
import resource, sys
from allocsvc import transport
size = 22 << 20  # a 10⁵-problem request
if sys.argv[1] == "keep" and not transport.keep_large_blocks():
    print("untaken"); sys.exit()

def round_trip():  # a payload, and its copy while it lives (as to_bytes and the answer)
    first = bytearray(size)
    second = bytes(first)
    del first, second

round_trip()  # the heap grows once
before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
for _ in range(4):
    round_trip()
print((resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before) / 4)
"""


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc's malloc")
def test_large_blocks_are_reused_without_page_faults() -> None:
    pages = 2 * (22 << 20) // 4096

    def faults_per_round(mode: str) -> str:
        done = subprocess.run(
            [sys.executable, "-c", FAULTS_PER_ROUND, mode],
            capture_output=True,
            text=True,
            check=True,
        )
        return done.stdout.strip()

    kept = faults_per_round("keep")
    if kept == "untaken":
        pytest.skip("this libc takes no mallopt")
    assert float(faults_per_round("default")) > pages / 2  # fresh mappings: a fault per page
    assert float(kept) < pages / 50
