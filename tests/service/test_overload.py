"""A full service refuses at once with ``overloaded`` instead of queueing without bound.

The service holds at most ``--max-queued`` queries (received, not answered yet) and at most
`allocsvc.service.DEFAULT_MAX_QUEUED_BYTES` payload bytes waiting for its pool; one more gets the
JSON error reply ``overloaded`` on arrival, and is served again once the service has room.
"""

from __future__ import annotations

import json
import threading
import time
from collections.abc import Callable, Iterator
from typing import Any

import pytest
import zenoh

from allocsvc import service as service_module
from allocsvc.client import Client
from allocsvc.errors import ERROR_CODES, InternalError, Overloaded
from allocsvc.service import Service, build_config
from allocsvc_bench.problems import solve_request

from .conftest import RunningService, free_port
from .test_service import _batch_taking

pytestmark = pytest.mark.timeout(180)


def _send_in_background(client: Client, payload: Any) -> tuple[threading.Thread, dict[str, Any]]:
    """Send `payload` on ``solve`` from another thread; its reply or exception lands in the dict."""
    result: dict[str, Any] = {}

    def send() -> None:
        try:
            result["reply"] = client.solve(payload)
        except Exception as exc:  # noqa: BLE001 - reported by the caller's assertions
            result["error"] = exc

    sender = threading.Thread(target=send)
    sender.start()
    return sender, result


def test_a_query_beyond_max_queued_is_refused_with_overloaded(
    start_service: Callable[..., RunningService],
) -> None:
    instance = start_service("--max-queued", "1", log_level="DEBUG")
    with instance.client(timeout=120.0) as client:
        batch = _batch_taking(client, 1.5)
        size = len(json.dumps(batch, separators=(",", ":")).encode())
        sender, result = _send_in_background(client, batch)
        instance.wait_for_line(f"query on allocsvc/solve: {size} bytes")  # being served
        with pytest.raises(Overloaded) as refused:
            client.solve(solve_request())
        sender.join(120)
        assert "error" not in result, result.get("error")
        assert len(result["reply"]) == len(batch)  # the held query was not disturbed
        assert client.solve(solve_request())["status"] == "optimal"  # room again: served
    assert refused.value.code == "overloaded" and refused.value.code in ERROR_CODES
    assert "1 queries" in refused.value.message, refused.value.message
    assert refused.value.path is None
    assert instance.wait_for_line("overloaded: refused a query on allocsvc/solve")


@pytest.fixture
def one_worker_service() -> Iterator[tuple[Service, str]]:
    """A `Service` in this process on a real Zenoh session: one pool worker, and room for the
    bytes of one waiting payload only."""
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    session = zenoh.open(build_config(listen=[endpoint]))
    service = Service(session, workers=1, max_queued_bytes=1, warm_up=False)
    service.start()
    try:
        yield service, endpoint
    finally:
        service.stop()
        session.close()


def test_payload_bytes_waiting_for_the_pool_are_bounded(
    one_worker_service: tuple[Service, str],
) -> None:
    service, endpoint = one_worker_service
    clients = [Client([endpoint], timeout=120.0) for _ in range(3)]
    try:
        batch = _batch_taking(clients[0], 1.5)
        first, first_result = _send_in_background(clients[0], batch)  # served by the one worker
        deadline = time.monotonic() + 60
        # Taken by the worker, not only received: while it still waits in the queue its bytes
        # count, and the second payload would be refused instead of waiting.
        pool = service._pool
        assert pool is not None
        while pool.long_busy < 1 and time.monotonic() < deadline:
            time.sleep(0.005)
        second, second_result = _send_in_background(clients[1], batch[:2000])  # waits
        while service.in_flight < 2 and time.monotonic() < deadline:
            time.sleep(0.005)
        assert service.in_flight == 2  # both held: one served, one waiting for the worker
        with pytest.raises(Overloaded) as refused:
            clients[2].solve(batch[:2000])  # more waiting bytes than the service holds
        assert "payload bytes waiting" in refused.value.message, refused.value.message
        assert clients[2].solve(solve_request())["status"] == "optimal"  # lone: not the pool's
        first.join(120)
        second.join(120)
        for result, size in ((first_result, len(batch)), (second_result, 2000)):
            assert "error" not in result, result.get("error")
            assert len(result["reply"]) == size
        assert service.refused == 1
        assert clients[2].solve(batch[:2000])[0]["status"] == "optimal"  # room again
    finally:
        for client in clients:
            client.close()


def test_a_query_that_cannot_be_taken_is_answered_and_frees_its_slot(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Fault injection: taking one lone solve raises on the receiving thread (as a failed
    payload copy would). That query gets ``internal`` at once instead of no reply, and its slot
    is released: with ``max_queued`` 1 the next query is served, not refused as overloaded."""
    failures = [MemoryError("injected: the payload copy failed")]
    lone = service_module._lone

    def lone_failing_once(*arguments: Any) -> Any:
        if failures:
            raise failures.pop()
        return lone(*arguments)

    monkeypatch.setattr(service_module, "_lone", lone_failing_once)
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    session = zenoh.open(build_config(listen=[endpoint]))
    service = Service(session, workers=1, max_queued=1, warm_up=False)
    service.start()
    try:
        with Client([endpoint], timeout=3.0) as client:
            with pytest.raises(InternalError):
                client.solve(solve_request())
            assert not failures  # the injected fault was met
            deadline = time.monotonic() + 10  # counted just after the reply is sent
            while service.in_flight and time.monotonic() < deadline:
                time.sleep(0.005)
            assert service.in_flight == 0
            assert client.solve(solve_request())["status"] == "optimal"
    finally:
        service.stop()
        session.close()
