"""Which query handler should the service use? Callback queryable vs FIFO channel + N workers.

Starts the real service (``python -m allocsvc.cli serve``) in a separate process once per
design, then drives it from this process with 1 and 8 concurrent clients (one Zenoh client
session each) for a fixed time per scenario:

- ``solve``: lone solve requests (cross-checked, the service's default) — the common case;
- ``info``: the cheapest query — the handler's own overhead;
- ``mixed``: 7 clients send lone solves while 1 sends 100-item batches — head-of-line blocking.

Prints one table: throughput [requests/s], p50 and p99 latency [ms] of the lone requests, and
the throughput ratio against the callback baseline of the same scenario. The designs take
turns within each round, so load from elsewhere on the machine falls on all of them alike.

    python benchmarks/service_handlers.py [--duration 2] [--rounds 3] [--workers 1,2,4,8]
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
SERVE = (sys.executable, "-m", "allocsvc.cli", "serve")


@dataclass(frozen=True)
class Result:
    """One scenario's measurements."""

    design: str
    scenario: str
    clients: int
    throughput: float  # lone requests answered per second [1/s]
    p50_ms: float
    p99_ms: float


def free_port() -> int:
    """A TCP port on 127.0.0.1 that is free right now."""
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        port: int = sock.getsockname()[1]
        return port


def start_service(handler: str, workers: int, endpoint: str) -> subprocess.Popen[bytes]:
    """Start ``allocsvc serve`` and wait for its readiness line."""
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    process = subprocess.Popen(
        [*SERVE, "--listen", endpoint, "--handler", handler, "--workers", str(workers)],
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


def drive(endpoint: str, scenario: str, clients: int, duration: float) -> tuple[float, list[float]]:
    """Run `clients` threads for `duration` [s]; return lone-request throughput and latencies."""
    payload_small = orjson.dumps(SOLVE) if scenario != "info" else b""
    operation = "info" if scenario == "info" else "solve"
    batch_payload = orjson.dumps(BATCH)
    sessions = [Client([endpoint], timeout=30.0) for _ in range(clients)]
    latencies: list[list[float]] = [[] for _ in range(clients)]
    start = threading.Barrier(clients + 1)
    stop_at = [0.0]

    def run(number: int) -> None:
        client = sessions[number]
        batcher = scenario == "mixed" and number == clients - 1 and clients > 1
        start.wait()
        while time.perf_counter() < stop_at[0]:
            t0 = time.perf_counter()
            if batcher:
                client.query_raw("solve", batch_payload)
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
    return len(flat) / duration, flat


def percentile(values: list[float], q: float) -> float:
    """The `q`-quantile of `values` (0 < q < 1) [same unit]."""
    if len(values) < 2:
        return values[0] if values else float("nan")
    return statistics.quantiles(values, n=1000, method="inclusive")[round(q * 1000) - 1]


def main(
    duration: float, worker_counts: list[int], scenarios: list[str], rounds: int
) -> list[Result]:
    """Measure every design × scenario × client count; return the results.

    Every design's service runs at once (idle when not measured) and the designs take turns,
    scenario by scenario, for `rounds` rounds: a burst of load from elsewhere on the machine
    then hits every design alike. Throughput is the median over rounds; latency percentiles
    are over all rounds' requests.
    """
    designs = [("callback", 1)] + [("channel", n) for n in worker_counts]
    names = ["callback" if h == "callback" else f"channel x{n}" for h, n in designs]
    endpoints = [f"tcp/127.0.0.1:{free_port()}" for _ in designs]
    processes = []
    try:
        for (handler, workers), endpoint in zip(designs, endpoints, strict=True):
            processes.append(start_service(handler, workers, endpoint))
        runs = [(s, c) for s in scenarios for c in (1, 8) if not (s == "mixed" and c == 1)]
        rates: dict[tuple[str, str, int], list[float]] = {}
        latencies: dict[tuple[str, str, int], list[float]] = {}
        for number in range(rounds):
            for scenario, clients in runs:
                for name, endpoint in zip(names, endpoints, strict=True):
                    rate, lat = drive(endpoint, scenario, clients, duration)
                    rates.setdefault((name, scenario, clients), []).append(rate)
                    latencies.setdefault((name, scenario, clients), []).extend(lat)
                    print(
                        f"  round {number + 1}: {name:12s} {scenario:6s} {clients} clients: "
                        f"{rate:8.0f}/s",
                        flush=True,
                    )
    finally:
        for process in processes:
            process.terminate()
            process.wait(30)
    return [
        Result(
            name,
            scenario,
            clients,
            statistics.median(rates[(name, scenario, clients)]),
            1e3 * percentile(latencies[(name, scenario, clients)], 0.5),
            1e3 * percentile(latencies[(name, scenario, clients)], 0.99),
        )
        for scenario, clients in runs
        for name in names
    ]


def print_table(results: list[Result]) -> None:
    """The results as a Markdown table with ratios against the callback design."""
    base = {(r.scenario, r.clients): r.throughput for r in results if r.design == "callback"}
    print()
    print(
        "| design | scenario | clients | throughput [req/s] | vs callback | p50 [ms] | p99 [ms] |"
    )
    print("|---|---|---:|---:|---:|---:|---:|")
    for r in results:
        ratio = r.throughput / base[(r.scenario, r.clients)]
        print(
            f"| {r.design} | {r.scenario} | {r.clients} | {r.throughput:.0f} | {ratio:.2f} "
            f"| {r.p50_ms:.2f} | {r.p99_ms:.2f} |"
        )


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--duration", type=float, default=2.0, help="seconds per measurement")
    parser.add_argument("--rounds", type=int, default=3, help="rounds (median throughput)")
    parser.add_argument("--workers", default="1,2,4,8", help="channel worker counts to measure")
    parser.add_argument("--scenarios", default="solve,info,mixed", help="comma-separated")
    args = parser.parse_args()
    print(
        f"python {sys.version.split()[0]}, {os.cpu_count()} cores, load average "
        f"{os.getloadavg()[0]:.1f}, {args.rounds} rounds of {args.duration:g} s"
    )
    table = main(
        args.duration,
        [int(n) for n in args.workers.split(",") if n],
        [s for s in args.scenarios.split(",") if s],
        args.rounds,
    )
    print_table(table)
