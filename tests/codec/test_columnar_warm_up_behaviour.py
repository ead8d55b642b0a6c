"""The columnar kernel's warm-up: the seconds it reports."""

from __future__ import annotations

import time

import pytest

from allocsvc.codec import columnar

pytestmark = pytest.mark.fast


def test_the_warm_up_takes_no_time_without_numba_and_its_own_time_with_it() -> None:
    from allocsvc.kernels.batched import HAVE_NUMBA

    start = time.perf_counter()
    seconds = columnar.warm_up()
    elapsed = time.perf_counter() - start
    if HAVE_NUMBA:
        assert 0.0 < seconds <= elapsed
    else:
        assert seconds == 0.0
