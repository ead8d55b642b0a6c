"""The request kernel's one compiled call with the cross-check (DAQP's C library called from the
kernel), through the codec: it decides the default cross-checks of a whole payload, and nothing
fails on the way.

It runs only where numba compiles (mutation runs and machines without numba use the kernel
and the cross-check apart, which `tests/codec/test_solve_routes_behaviour.py` covers). The
oracle: each request answered alone with the cross-check solver named, which never takes the
one call.
"""

from __future__ import annotations

import copy
import logging
from typing import Any

import pytest

from allocsvc.codec import solve as codec_solve
from allocsvc.codec.solve import solve_items
from allocsvc.kernels import programs, requests
from allocsvc.kernels.batched import HAVE_NUMBA
from allocsvc.solvers import default_cross_check_solver, get_solver
from allocsvc.solvers.solve import _route

pytestmark = pytest.mark.skipif(not HAVE_NUMBA, reason="the one call is compiled only")

PLAIN: dict[str, Any] = {
    "required_wrench": {"force": [1.0, -2.0, 20.0], "torque": [0.5, 1.0, 0.0]},
    "load": {},
    "arms": [
        {"name": "a", "grapple": {"position": [0.3, 0.1, 0.0]}},
        {"name": "b", "grapple": {"position": [-0.3, 0.0, 0.1]}},
    ],
}


def test_the_compiled_one_call_decides_a_payloads_default_cross_checks(
    monkeypatch: pytest.MonkeyPatch, caplog: pytest.LogCaptureFixture
) -> None:
    requests.warm_up()  # what a service's warm-up does (loaded from numba's cache)
    programs.install()
    default = default_cross_check_solver()
    if default is None or _route(get_solver(default)).with_requests is None:
        pytest.skip("the default cross-check solver has no compiled call here")
    payload = [copy.deepcopy(PLAIN) for _ in range(3)]
    for index, request in enumerate(payload):
        request["required_wrench"]["force"][2] += index
    expected = [
        solve_items([dict(request, options={"cross_check_solver": default})], True, 16)[0]
        for request in payload
    ]
    gathered: list[int] = []
    real = codec_solve.cross_check_closed_forms

    def counted(*args: Any, **kwargs: Any) -> Any:
        gathered.append(1)
        return real(*args, **kwargs)

    monkeypatch.setattr(codec_solve, "cross_check_closed_forms", counted)
    with caplog.at_level(logging.WARNING, logger="allocsvc"):
        replies = solve_items(payload, True, 16)
    assert caplog.records == []
    assert gathered == []  # every check came from the one call
    assert replies == expected
