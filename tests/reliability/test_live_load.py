"""Load: 16 concurrent clients x 2 000 queries against one live service — none lost or mixed up.

Each client is its own `allocsvc.Client` (its own Zenoh session) on its own thread, sending solve
requests one after the other. Every request has a unique ``id`` and its own load mass, so a reply
is matched to its request twice: by the echoed ``id``, and by its ``required_wrench`` (the
weight m·g of that request's load). Latency is the client's round trip (`Client.solve`, JSON
both ways included); p50/p99 are printed, never asserted (the machine is shared).

Memory: the service's resident set (``VmRSS``) is read after a warm-up and again after the run.
The issue's bound is < 5 % growth over 100 000 queries: that is the soak variant
(``ALLOCSVC_SOAK=1``, 16 x 6 250). The CI variant runs 16 x 2 000 = 32 000 queries and asserts
the proportionate bound, 5 % x 32 000 / 100 000 = 1.6 %.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import pytest

from allocsvc.client import ServiceUnavailable

from ..service.conftest import RunningService
from .wire import percentile, rss_kib, soak

CLIENTS = 16
GRAVITY = 9.81
RSS_BOUND_PER_100K = 0.05
"""Largest relative RSS growth over 100 000 queries."""

WARMUP_PER_CLIENT = 250


def solve_request(client: int, number: int) -> dict[str, Any]:
    """A two-arm solve request whose id and load mass identify it."""
    return {
        "id": f"c{client}-q{number}",
        "load": {
            "mass": 1.0 + (client * 7919 + number) % 97,
            "inertia": [[0.1, 0, 0], [0, 0.2, 0], [0, 0, 0.3]],
        },
        "arms": [
            {"name": "left", "grapple": {"position": [0.3, 0, 0]}},
            {"name": "right", "grapple": {"position": [-0.3, 0, 0]}},
        ],
    }


@dataclass
class ClientTally:
    """What one client saw."""

    latencies_s: list[float] = field(default_factory=list)
    lost: int = 0
    mismatched: int = 0
    failures: list[str] = field(default_factory=list)


def run_client(instance: RunningService, number: int, queries: int, tally: ClientTally) -> None:
    """Send `queries` solve requests one by one; count lost and mismatched replies."""
    with instance.client(timeout=60.0) as client:
        for index in range(queries):
            request = solve_request(number, index)
            started = time.perf_counter()
            try:
                reply = client.solve(request)
            except ServiceUnavailable as exc:
                tally.lost += 1
                tally.failures.append(str(exc))
                continue
            tally.latencies_s.append(time.perf_counter() - started)
            weight = request["load"]["mass"] * GRAVITY
            if reply.get("id") != request["id"] or abs(
                reply["required_wrench"]["force"][2] - weight
            ) > 1e-9 * max(1.0, weight):
                tally.mismatched += 1
                tally.failures.append(f"{request['id']} got {reply.get('id')}")


@dataclass
class LoadFigures:
    """The figures of one load run."""

    queries: int
    answered: int
    lost: int
    mismatched: int
    p50_ms: float
    p99_ms: float
    throughput_qps: float
    rss_before_kib: int
    rss_after_kib: int

    @property
    def rss_growth(self) -> float:
        """Relative growth of the service's RSS over the run."""
        return (self.rss_after_kib - self.rss_before_kib) / self.rss_before_kib


def run_clients(instance: RunningService, per_client: int) -> tuple[list[ClientTally], float]:
    """`CLIENTS` clients on their own threads, `per_client` queries each; tallies and wall [s]."""
    tallies = [ClientTally() for _ in range(CLIENTS)]
    threads = [
        threading.Thread(target=run_client, args=(instance, n, per_client, tallies[n]))
        for n in range(CLIENTS)
    ]
    started = time.perf_counter()
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    return tallies, time.perf_counter() - started


def run_load(instance: RunningService, per_client: int) -> LoadFigures:
    """Warm up with the same shape, read RSS, run `CLIENTS` x `per_client`, read RSS again.

    The warm-up has the same 16 concurrent sessions: each Zenoh transport costs the service a
    few hundred KiB of buffers, a one-off step that is not growth.
    """
    warm, _ = run_clients(instance, WARMUP_PER_CLIENT)
    assert not [failure for tally in warm for failure in tally.failures]
    pid = instance.process.pid
    rss_before = rss_kib(pid)
    tallies, elapsed = run_clients(instance, per_client)
    rss_after = rss_kib(pid)
    latencies = [value for tally in tallies for value in tally.latencies_s]
    figures = LoadFigures(
        queries=CLIENTS * per_client,
        answered=len(latencies),
        lost=sum(tally.lost for tally in tallies),
        mismatched=sum(tally.mismatched for tally in tallies),
        p50_ms=percentile(latencies, 0.50) * 1e3,
        p99_ms=percentile(latencies, 0.99) * 1e3,
        throughput_qps=len(latencies) / elapsed,
        rss_before_kib=rss_before,
        rss_after_kib=rss_after,
    )
    print(
        f"\nload: {CLIENTS} clients x {per_client} = {figures.queries} queries, "
        f"{figures.answered} answered, {figures.lost} lost, {figures.mismatched} mismatched; "
        f"p50 {figures.p50_ms:.2f} ms, p99 {figures.p99_ms:.2f} ms, "
        f"{figures.throughput_qps:.0f} q/s; service RSS {rss_before} -> {rss_after} KiB "
        f"({figures.rss_growth * 100:+.2f} %)"
    )
    failures = [failure for tally in tallies for failure in tally.failures]
    assert not failures, failures[:5]
    return figures


def check(figures: LoadFigures, instance: RunningService) -> None:
    """0 lost, 0 mismatched, every query answered, RSS within the proportionate bound."""
    assert figures.lost == 0 and figures.mismatched == 0
    assert figures.answered == figures.queries
    assert instance.process.poll() is None
    bound = RSS_BOUND_PER_100K * figures.queries / 100_000
    assert figures.rss_growth < bound, f"RSS grew {figures.rss_growth:.2%} > {bound:.2%}"


def test_load_16_clients_x_2000(service: RunningService) -> None:
    check(run_load(service, 2000), service)


@pytest.mark.soak
@soak
def test_load_soak_100k(start_service: Callable[..., RunningService]) -> None:
    instance = start_service()
    check(run_load(instance, 6250), instance)
