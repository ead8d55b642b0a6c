"""Lone requests beside batches: the real service under 1 and 8 clients, at each pool size.

Starts the real service (`allocsvc.service.main`, cross-check on as ``allocsvc serve``; through
``benchmarks/service_overhead.py --serve``) in a separate process once per pool size
(``--workers``: the threads that serve batches and trajectories), then drives it from this
process with 1 and 8 concurrent clients (one Zenoh client session each) for a fixed time per
scenario:

- ``solve``: lone solve requests (cross-checked, the service's default) — the common case;
- ``info``: the cheapest query — the handler's own overhead;
- ``mixed``: 7 clients send lone solves while 1 sends 100-item batches — head-of-line blocking;
- ``batches``: 4 clients send lone solves while 4 send 100-item batches — batches in parallel.

Prints one table: throughput [requests/s], p50 and p99 latency [ms] of the lone requests, the
throughput ratio against the first pool size of the same scenario, and the batch items answered
per second. The services take turns within each round, so load from elsewhere on the machine
falls on all of them alike::

    python benchmarks/service_scenarios.py [--duration 2] [--rounds 3] [--workers 2,4]
        [--scenarios solve,info,mixed,batches] [--body real]

This benchmark once compared the service's handler designs (it was
``benchmarks/service_handlers.py``); those figures, and why one design was kept, are in
docs/performance.md, "The service's handler design".
"""

from __future__ import annotations

import argparse
import os
import socket
import statistics
import subprocess
import sys
import threading
import time
from dataclasses import dataclass
from pathlib import Path

import orjson

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from allocsvc.client import Client  # noqa: E402

SOLVE = {
    "load": {
        "mass": 12.0,
        "inertia": [[0.2, 0.0, 0.0], [0.0, 0.3, 0.0], [0.0, 0.0, 0.4]],
        "acceleration": {"linear": [0.0, 0.0, 0.5], "angular": [0.0, 0.0, 0.0]},
    },
    "arms": [
        {"name": "left", "grapple": {"position": [0.0, 0.3, 0.0]}},
        {"name": "right", "grapple": {"position": [0.0, -0.3, 0.0]}, "cost": {"weight": 2.0}},
    ],
}
BATCH = [SOLVE] * 100
SERVE = (sys.executable, str(REPO / "benchmarks" / "service_overhead.py"), "--serve")


@dataclass(frozen=True)
class Result:
    """One scenario's measurements."""

    workers: int  # threads of the service's pool
    scenario: str
    clients: int
    throughput: float  # lone requests answered per second [1/s]
    p50_ms: float
    p99_ms: float
    batch_items: float  # batch items answered per second [1/s]


def free_port() -> int:
    """A TCP port on 127.0.0.1 that is free right now."""
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        port: int = sock.getsockname()[1]
        return port


def pool_spec(workers: int, body: str = "real") -> str:
    """The `service_overhead.serve` spec of the service with a pool of `workers` threads."""
    if workers < 1:
        raise ValueError(f"workers must be >= 1, not {workers}")
    return f"workers:{workers},body:{body},check:on"


def start_service(spec: str, endpoint: str) -> subprocess.Popen[bytes]:
    """Start the service with `spec` and wait for its readiness line."""
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    process = subprocess.Popen(
        [*SERVE, spec, "--listen", endpoint],
        stderr=subprocess.PIPE,
        stdout=subprocess.DEVNULL,
        env=env,
    )
    assert process.stderr is not None
    line = process.stderr.readline().decode()
    if "serving" not in line:
        process.kill()
        raise RuntimeError(f"service did not start: {line}")
    return process


def drive(
    endpoint: str, scenario: str, clients: int, duration: float
) -> tuple[float, list[float], float]:
    """Run `clients` threads for `duration` [s]; return lone-request throughput and latencies, and
    batch items per second."""
    payload_small = orjson.dumps(SOLVE) if scenario != "info" else b""
    operation = "info" if scenario == "info" else "solve"
    batch_payload = orjson.dumps(BATCH)
    sessions = [Client([endpoint], timeout=30.0) for _ in range(clients)]
    latencies: list[list[float]] = [[] for _ in range(clients)]
    batches = [0] * clients
    start = threading.Barrier(clients + 1)
    stop_at = [0.0]

    def run(number: int) -> None:
        client = sessions[number]
        batcher = clients > 1 and (
            (scenario == "mixed" and number == clients - 1)
            or (scenario == "batches" and number >= clients // 2)
        )
        start.wait()
        while time.perf_counter() < stop_at[0]:
            t0 = time.perf_counter()
            if batcher:
                client.query_raw("solve", batch_payload)
                batches[number] += 1
                continue
            ok, _ = client.query_raw(operation, payload_small)
            assert ok
            latencies[number].append(time.perf_counter() - t0)

    for client in sessions:  # warm up every session and the service's code paths
        client.query_raw(operation, payload_small)
    threads = [threading.Thread(target=run, args=(i,)) for i in range(clients)]
    for thread in threads:
        thread.start()
    stop_at[0] = time.perf_counter() + duration
    start.wait()
    for thread in threads:
        thread.join()
    for client in sessions:
        client.close()
    flat = [x for per in latencies for x in per]
    return len(flat) / duration, flat, sum(batches) * len(BATCH) / duration


def percentile(values: list[float], q: float) -> float:
    """The `q`-quantile of `values` (0 < q < 1) [same unit]."""
    if len(values) < 2:
        return values[0] if values else float("nan")
    return statistics.quantiles(values, n=1000, method="inclusive")[round(q * 1000) - 1]


def main(
    duration: float,
    pools: list[int],
    scenarios: list[str],
    rounds: int,
    body: str = "real",
) -> list[Result]:
    """Measure every pool size × scenario × client count; return the results.

    Every pool size's service runs at once (idle when not measured) and they take turns,
    scenario by scenario, for `rounds` rounds: a burst of load from elsewhere on the machine
    then hits every one alike. Throughput is the median over rounds; latency percentiles are
    over all rounds' requests.
    """
    endpoints = [f"tcp/127.0.0.1:{free_port()}" for _ in pools]
    processes = []
    try:
        for workers, endpoint in zip(pools, endpoints, strict=True):
            processes.append(start_service(pool_spec(workers, body), endpoint))
        runs = [
            (s, c) for s in scenarios for c in (1, 8) if not (s in ("mixed", "batches") and c == 1)
        ]
        rates: dict[tuple[int, str, int], list[float]] = {}
        latencies: dict[tuple[int, str, int], list[float]] = {}
        items: dict[tuple[int, str, int], list[float]] = {}
        for number in range(rounds):
            for scenario, clients in runs:
                for workers, endpoint in zip(pools, endpoints, strict=True):
                    rate, lat, batch_rate = drive(endpoint, scenario, clients, duration)
                    rates.setdefault((workers, scenario, clients), []).append(rate)
                    latencies.setdefault((workers, scenario, clients), []).extend(lat)
                    items.setdefault((workers, scenario, clients), []).append(batch_rate)
                    print(
                        f"  round {number + 1}: pool x{workers:<3d} {scenario:7s} {clients} "
                        f"clients: {rate:8.0f}/s",
                        flush=True,
                    )
    finally:
        for process in processes:
            process.terminate()
            process.wait(30)
    return [
        Result(
            workers,
            scenario,
            clients,
            statistics.median(rates[(workers, scenario, clients)]),
            1e3 * percentile(latencies[(workers, scenario, clients)], 0.5),
            1e3 * percentile(latencies[(workers, scenario, clients)], 0.99),
            statistics.median(items[(workers, scenario, clients)]),
        )
        for scenario, clients in runs
        for workers in pools
    ]


def print_table(results: list[Result]) -> None:
    """The results as a Markdown table with ratios against the first pool size."""
    first = results[0].workers
    base = {(r.scenario, r.clients): r.throughput for r in results if r.workers == first}
    print()
    print(
        f"| pool | scenario | clients | lone [req/s] | vs pool x{first} | p50 [ms] | p99 [ms] "
        "| batch [items/s] |"
    )
    print("|---|---|---:|---:|---:|---:|---:|---:|")
    for r in results:
        ratio = r.throughput / base[(r.scenario, r.clients)]
        print(
            f"| x{r.workers} | {r.scenario} | {r.clients} | {r.throughput:.0f} | {ratio:.2f} "
            f"| {r.p50_ms:.2f} | {r.p99_ms:.2f} | {r.batch_items:.0f} |"
        )


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--duration", type=float, default=2.0, help="seconds per measurement")
    parser.add_argument("--rounds", type=int, default=3, help="rounds (median throughput)")
    parser.add_argument("--workers", default="2,4", help="pool sizes to measure, comma-separated")
    parser.add_argument(
        "--body",
        default="real",
        help="handle_payload: real, or work:N (N µs of Python per request, service_overhead.py)",
    )
    parser.add_argument("--scenarios", default="solve,info,mixed,batches", help="comma-separated")
    args = parser.parse_args()
    print(
        f"python {sys.version.split()[0]}, {os.cpu_count()} cores, load average "
        f"{os.getloadavg()[0]:.1f}, {args.rounds} rounds of {args.duration:g} s"
    )
    pools = [int(n) for n in args.workers.split(",") if n]
    scenarios = [s for s in args.scenarios.split(",") if s]
    table = main(args.duration, pools, scenarios, args.rounds, args.body)
    print_table(table)
