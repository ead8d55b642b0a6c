"""Faults: the service restarted mid-stream; one `Client` reports it clearly, then recovers.

A client thread sends solve requests back to back while the service is stopped (SIGTERM: clean
shutdown; SIGKILL: the process vanishes with queries in flight) and started again on the same
port. What must hold:

- every query either gets its own reply (matched by ``id``) or raises `ServiceUnavailable` — no
  other exception, no wrong reply — and none takes longer than the client's timeout (no hang);
- every failure message says what happened: not connected to the endpoint (the session is
  reconnecting), no service answering the key, or no reply within the timeout;
- the same `Client` object is answered again by the new instance (its ``instance_id`` in
  ``info``), without being re-created: Zenoh's client mode reconnects on its own. The recovery
  time (new instance ready → first reply) is printed.

Plus the start-up side of it: a `Client` created before any service listens retries the
connection (``connect_retries``, ``retry_delay``) and is served once one starts.
"""

from __future__ import annotations

import re
import signal
import threading
import time
from dataclasses import dataclass, field
from typing import Any

import pytest

from allocsvc.client import Client, ServiceUnavailable

from ..service.conftest import RunningService, free_port

CLIENT_TIMEOUT_S = 5.0
RECOVERY_BOUND_S = 60.0
"""Longest accepted wait for the first reply from the restarted instance [s] (generous:
the machine is shared; Zenoh's reconnection back-off is a few seconds at most)."""

CLEAR_MESSAGES = re.compile(
    r"not connected to tcp/127\.0\.0\.1:\d+: the service \(or router\) is down or restarting"
    r"|no allocsvc service answers allocsvc/solve"
    r"|no reply from allocsvc/solve within"
)


def solve_request(number: int) -> dict[str, Any]:
    return {
        "id": number,
        "load": {"mass": 2.0, "inertia": [[0.1, 0, 0], [0, 0.1, 0], [0, 0, 0.1]]},
        "arms": [
            {"name": "a", "grapple": {"position": [0.2, 0, 0]}},
            {"name": "b", "grapple": {"position": [-0.2, 0, 0]}},
        ],
        "options": {"cross_check": False},
    }


@dataclass
class Stream:
    """Outcomes of the back-to-back queries: ``(sent_at, took_s, reply id or None, message)``."""

    outcomes: list[tuple[float, float, int | None, str]] = field(default_factory=list)
    unexpected: list[BaseException] = field(default_factory=list)
    stop: threading.Event = field(default_factory=threading.Event)

    def run(self, client: Client) -> None:
        number = 0
        while not self.stop.is_set():
            number += 1
            sent = time.monotonic()
            try:
                reply = client.solve(solve_request(number))
                assert reply["id"] == number, reply.get("id")
                self.outcomes.append((sent, time.monotonic() - sent, number, ""))
            except ServiceUnavailable as exc:
                self.outcomes.append((sent, time.monotonic() - sent, None, exc.message))
                time.sleep(0.01)
            except BaseException as exc:  # noqa: BLE001 - the test reports anything else
                self.unexpected.append(exc)
                return
            time.sleep(0.002)

    def successes_after(self, moment: float) -> list[tuple[float, float, int | None, str]]:
        return [o for o in list(self.outcomes) if o[2] is not None and o[0] >= moment]

    def wait_success_after(self, moment: float, bound: float) -> float | None:
        """When the first query sent after `moment` was answered, or None within `bound`."""
        deadline = time.monotonic() + bound
        while time.monotonic() < deadline and not self.unexpected:
            done = self.successes_after(moment)
            if done:
                return done[0][0] + done[0][1]
            time.sleep(0.01)
        return None


@pytest.mark.parametrize("stop_signal", [signal.SIGTERM, signal.SIGKILL], ids=["term", "kill"])
def test_client_recovers_from_a_restart(stop_signal: signal.Signals) -> None:
    first = RunningService("--no-cross-check", "--no-warm-up")
    second: RunningService | None = None
    stream = Stream()
    client = first.client(timeout=CLIENT_TIMEOUT_S)
    worker = threading.Thread(target=stream.run, args=(client,), daemon=True)
    try:
        worker.start()
        assert stream.wait_success_after(time.monotonic(), 30.0) is not None
        time.sleep(0.3)  # a stream in full flow
        stopped_at = time.monotonic()
        first.process.send_signal(stop_signal)
        code = first.process.wait(60)
        assert code == (0 if stop_signal == signal.SIGTERM else -signal.SIGKILL)
        time.sleep(1.0)  # an outage of a second, at least
        failures = [o for o in list(stream.outcomes) if o[2] is None]
        assert failures, "no query failed while the service was down"
        second = RunningService("--no-cross-check", "--no-warm-up", port=first.port)
        ready_at = time.monotonic()
        answered_at = stream.wait_success_after(ready_at, RECOVERY_BOUND_S)
        assert answered_at is not None, f"no reply within {RECOVERY_BOUND_S} s of the restart"
        recovery_s = answered_at - ready_at
        assert client.info()["instance_id"] == second.instance_id != first.instance_id
    finally:
        stream.stop.set()
        worker.join(CLIENT_TIMEOUT_S + 5.0)
        client.close()
        for instance in (first, second):
            if instance is not None and instance.process.poll() is None:
                instance.terminate()
    assert not stream.unexpected, stream.unexpected
    outage = [o for o in stream.outcomes if o[2] is None]
    first_failure = min(o[0] + o[1] for o in outage)
    messages = sorted({re.sub(r"\d+", "N", o[3]) for o in outage})
    print(
        f"\nrestart ({stop_signal.name}): {len(stream.outcomes)} queries, {len(outage)} failed "
        f"during the outage; first failure {first_failure - stopped_at:.3f} s after the signal, "
        f"slowest failure {max(o[1] for o in outage):.3f} s; recovery {recovery_s:.2f} s after "
        f"the new instance was ready; messages: {messages}"
    )
    for _sent, took, _id, message in outage:
        assert CLEAR_MESSAGES.search(message), message
        assert took <= CLIENT_TIMEOUT_S + 1.0, (took, message)
    if stop_signal == signal.SIGTERM:  # a clean stop answers what it received: nothing hangs
        assert all(took < CLIENT_TIMEOUT_S for _s, took, _i, _m in outage)


def test_client_waits_for_a_service_that_starts_later() -> None:
    port = free_port()
    made: list[Client] = []
    errors: list[BaseException] = []

    def connect() -> None:
        try:
            made.append(Client([f"tcp/127.0.0.1:{port}"], connect_retries=240, retry_delay=0.25))
        except BaseException as exc:  # noqa: BLE001
            errors.append(exc)

    thread = threading.Thread(target=connect, daemon=True)
    thread.start()
    time.sleep(0.5)
    assert not made and not errors  # still retrying: nothing listens yet
    instance = RunningService("--no-cross-check", "--no-warm-up", port=port)
    try:
        thread.join(60.0)
        assert not errors, errors
        with made[0] as client:
            assert client.solve(solve_request(7))["id"] == 7
    finally:
        assert instance.terminate() == 0
