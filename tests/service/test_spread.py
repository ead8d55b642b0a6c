"""`Client.spread_batch`: one batch split over two real instances, peer to peer (no router).

Each instance listens on its own free port (the second also connects to the first) and logs at
DEBUG, so its stderr shows ``query on <key>`` for every query it serves; the client, in peer
mode, connects to both endpoints. A batch of `ITEMS` solve requests with distinct ids and one
bad item must come back in order, the bad item's error ``index`` being its position in the whole
batch, and both instances must have served a query on their own instance key. A chunk whose
instance does not answer (a listed id with no queryable, or an instance SIGKILLed) is resent to
the public key, so every item is still answered exactly once.
"""

from __future__ import annotations

import signal
import time
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

from allocsvc.client import Client
from allocsvc_bench import problems

from .conftest import RunningService
from .test_columnar import COLUMNAR_TIMEOUT
from .test_service import solve_request

pytestmark = pytest.mark.timeout(300)

ITEMS = 40
BAD = 23
"""Position of the invalid item (no arms) in the batch."""
TIMEOUT = 20.0
"""Client timeout per chunk [s]."""


def spread_requests() -> list[dict[str, Any]]:
    """`ITEMS` solve requests with ids 0.. and the item at `BAD` invalid (no ``arms``)."""
    requests = [solve_request(id=number) for number in range(ITEMS)]
    requests[BAD] = {"load": {}, "id": BAD}
    return requests


def check_replies(replies: list[Any]) -> None:
    """Every item answered once, in order, with its own id; the bad one with its whole index."""
    assert len(replies) == ITEMS
    for number, reply in enumerate(replies):
        if number == BAD:
            assert reply["error"]["index"] == BAD, reply
            assert reply["error"]["code"] == "invalid_request", reply
        else:
            assert reply["id"] == number, reply
            assert reply["status"] == "optimal", reply


def peer_client(*instances: RunningService) -> Client:
    """A peer-mode `Client` connected to every instance, once it sees all their tokens."""
    client = Client([i.endpoint for i in instances], mode="peer", timeout=TIMEOUT)
    wanted = sorted(i.instance_id for i in instances)
    deadline = time.monotonic() + 30.0
    while sorted(client.alive()) != wanted:
        if time.monotonic() > deadline:
            client.close()
            raise AssertionError(f"tokens seen: {client.alive()}, wanted {wanted}")
        time.sleep(0.1)
    return client


@pytest.fixture(scope="module")
def pair(start_service: Callable[..., RunningService]) -> tuple[RunningService, RunningService]:
    """Two DEBUG-logging instances, the second connected to the first."""
    first = start_service(log_level="DEBUG")
    second = start_service("--connect", first.endpoint, log_level="DEBUG")
    return first, second


def test_spread_batch_uses_both_instances(pair: tuple[RunningService, RunningService]) -> None:
    with peer_client(*pair) as client:
        check_replies(client.spread_batch("solve", spread_requests()))
        check_replies(client.batch("solve", spread_requests(), spread=True))
        info = client.info()  # from either instance: it lists its own instance keys
        assert f"allocsvc/instance/{info['instance_id']}/solve" in info["keys"]
        assert "allocsvc/solve" in info["keys"]
    for instance in pair:
        instance.wait_for_line(f"query on allocsvc/instance/{instance.instance_id}/solve", 10.0)


def test_unanswered_chunk_falls_back_to_the_public_key(
    pair: tuple[RunningService, RunningService], monkeypatch: pytest.MonkeyPatch
) -> None:
    with peer_client(*pair) as client:
        # A token whose instance serves nothing: its chunk finds no queryable and is resent.
        monkeypatch.setattr(client, "alive", lambda timeout=2.0: [pair[0].instance_id, "ghost"])
        check_replies(client.spread_batch("solve", spread_requests()))


def test_spread_after_an_instance_is_killed(
    start_service: Callable[..., RunningService],
) -> None:
    survivor = start_service(log_level="DEBUG")
    # Not via start_service: its teardown wants exit code 0, and this one is SIGKILLed.
    victim = RunningService("--connect", survivor.endpoint, log_level="DEBUG")
    try:
        with peer_client(survivor, victim) as client:
            check_replies(client.spread_batch("solve", spread_requests()))
            victim.process.send_signal(signal.SIGKILL)
            victim.process.wait(10)
            started = time.monotonic()
            check_replies(client.spread_batch("solve", spread_requests()))
            assert time.monotonic() - started < 2 * TIMEOUT + 5
            check_replies(client.spread_batch("solve", spread_requests()))
    finally:
        if victim.process.poll() is None:
            victim.process.kill()
        victim.process.wait(10)


def test_a_columnar_batch_spreads_over_both_instances(
    pair: tuple[RunningService, RunningService], monkeypatch: pytest.MonkeyPatch
) -> None:
    """`Client.solve_columnar(spread=True)`: one slice per instance, on its own key, the
    answers put back in order — the same arrays as one instance's answer; a slice whose
    instance serves nothing is resent to the public key."""
    arrays = problems.columnar_arrays(3001, 3, seed=4)
    with peer_client(*pair) as client:
        whole = client.solve_columnar(arrays, timeout=COLUMNAR_TIMEOUT)
        spread = client.solve_columnar(arrays, timeout=COLUMNAR_TIMEOUT, spread=True)
        for name in ("wrenches", "residual", "status"):
            assert np.array_equal(spread[name], whole[name]), name
        monkeypatch.setattr(client, "alive", lambda timeout=2.0: [pair[1].instance_id, "ghost"])
        fallback = client.solve_columnar(arrays, timeout=COLUMNAR_TIMEOUT, spread=True)
        assert np.array_equal(fallback["wrenches"], whole["wrenches"])
    for instance in pair:  # a slice (≈ 0.4 MB) on each instance's own key, not a JSON chunk
        marker = f"query on allocsvc/instance/{instance.instance_id}/solve: "
        sizes = [int(line.split(marker)[1].split()[0]) for line in instance.lines if marker in line]
        assert max(sizes) > 100_000, sizes
