"""The service freezes its heap once its kernels are in: the objects held after start (modules,
compiled kernels) are never walked by a later collection, which would stall every query
waiting meanwhile (figures: docs/performance.md)."""

from __future__ import annotations

import re
from collections.abc import Callable

from allocsvc_bench.problems import solve_request

from .conftest import RunningService

FROZEN_MIN = 10_000
"""Fewer objects than the modules the service imports alone hold: a freeze that ran."""
WARM_UP_TIMEOUT = 300.0
"""Longest wait for the freeze [s]: seconds when numba's cache is warm (the suite fills it
first under xdist), minutes when the service has to compile its kernels on a loaded machine."""


def test_the_heap_is_frozen_once_the_kernels_are_in_and_queries_still_answer(
    start_service: Callable[..., RunningService],
) -> None:
    service = start_service(log_level="DEBUG")
    line = service.wait_for_line("objects frozen", timeout=WARM_UP_TIMEOUT)
    match = re.search(r"kernels loaded: (\d+) objects frozen", line)
    assert match is not None, line
    assert int(match.group(1)) >= FROZEN_MIN
    with service.client(timeout=60.0) as client:
        for seed in range(3):  # objects made after the freeze are collected as before
            reply = client.query("solve", solve_request(2, seed=seed))
            assert reply["status"] == "optimal", reply
