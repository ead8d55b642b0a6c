"""Concurrent lone requests: each client gets its own replies, bit for bit what the codec gives
each request alone.

The service answers the lone ``solve`` requests that arrive together in one pass
(`allocsvc.codec.lone`); eight clients, each with its own session, send distinct requests at
once, and every reply body must equal the bytes that `allocsvc.codec.dispatch.handle_payload`
returns for that payload by itself in this process (the same defaults: cross-checked).
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from typing import Any

import orjson
import pytest

from allocsvc.codec.dispatch import handle_payload
from allocsvc.codec.operations import OperationContext
from allocsvc.kernels import requests as request_kernel
from allocsvc_bench.problems import solve_request

from .conftest import RunningService

pytestmark = pytest.mark.timeout(300)

CLIENTS = 8
REQUESTS = 25


def payloads(client: int) -> list[bytes]:
    """Distinct requests of one client: ids, poses, accelerations; some invalid, some not
    cross-checked, one a small batch."""
    out = []
    for number in range(REQUESTS):
        request: dict[str, Any] = solve_request(2 + number % 3, seed=client, index=number)
        request["id"] = f"client{client}-{number}"
        if number % 5 == 1:
            request["options"] = {"cross_check": False}
        if number % 7 == 3:
            request["load"]["mass"] = -1.0  # refused: its own error
        out.append(orjson.dumps(request))
    out.append(orjson.dumps([solve_request(2, seed=client, index=99)]))  # a batch of one
    out.append(b'{"load": ')  # not JSON
    return out


def test_each_client_gets_its_own_replies_bit_for_bit(
    start_service: Callable[..., RunningService],
) -> None:
    service = start_service(log_level="DEBUG")  # its stderr says when requests were gathered
    request_kernel.warm_up()  # compiled, as the service's: both give the same bits anyway
    context = OperationContext(cross_check_single=True)
    expected = {
        (client, number): handle_payload("solve", payload, context)
        for client in range(CLIENTS)
        for number, payload in enumerate(payloads(client))
    }
    received: dict[tuple[int, int], tuple[bool, bytes]] = {}
    failures: list[str] = []
    barrier = threading.Barrier(CLIENTS)

    def work(client: int) -> None:
        try:
            with service.client(timeout=60.0) as mine:
                barrier.wait()
                for number, payload in enumerate(payloads(client)):
                    received[(client, number)] = mine.query_raw("solve", payload)
        except Exception as exc:  # noqa: BLE001 - reported below
            failures.append(f"client {client}: {exc!r}")

    threads = [threading.Thread(target=work, args=(client,)) for client in range(CLIENTS)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join(240)
    assert failures == []
    assert received.keys() == expected.keys()
    for where, outcome in expected.items():
        assert received[where] == (outcome.ok, outcome.body), where
    gathered = [line for line in service.lines if "lone requests together" in line]
    assert gathered, "no two requests were ever answered in one pass"
