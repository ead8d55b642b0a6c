"""Which query handler should the service use? Callback queryable vs FIFO channel + N workers.

Starts the real service (``python -m allocsvc.cli serve``) in a separate process once per
design, then drives it from this process with 1 and 8 concurrent clients (one Zenoh client
session each) for a fixed time per scenario:

- ``solve``: lone solve requests (cross-checked, the service's default) — the common case;
- ``info``: the cheapest query — the handler's own overhead;
- ``mixed``: 7 clients send lone solves while 1 sends 100-item batches — head-of-line blocking.

Prints one table: throughput [requests/s], p50 and p99 latency [ms] of the lone requests, and
the throughput ratio against the callback baseline of the same scenario.

    python benchmarks/service_handlers.py [--duration 3] [--workers 1,2,4,8]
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


def main(duration: float, worker_counts: list[int], scenarios: list[str]) -> list[Result]:
    """Measure every design × scenario × client count; return the results."""
    designs = [("callback", 1)] + [("channel", n) for n in worker_counts]
    results = []
    for handler, workers in designs:
        endpoint = f"tcp/127.0.0.1:{free_port()}"
        process = start_service(handler, workers, endpoint)
        name = "callback" if handler == "callback" else f"channel x{workers}"
        try:
            for scenario in scenarios:
                for clients in (1, 8):
                    if scenario == "mixed" and clients == 1:
                        continue
                    rate, lat = drive(endpoint, scenario, clients, duration)
                    results.append(
                        Result(
                            name,
                            scenario,
                            clients,
                            rate,
                            1e3 * percentile(lat, 0.5),
                            1e3 * percentile(lat, 0.99),
                        )
                    )
                    print(
                        f"  {name:12s} {scenario:6s} {clients} clients: {rate:8.0f}/s", flush=True
                    )
        finally:
            process.terminate()
            process.wait(30)
    return results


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
    parser.add_argument("--duration", type=float, default=3.0, help="seconds per scenario")
    parser.add_argument("--workers", default="1,2,4,8", help="channel worker counts to measure")
    parser.add_argument("--scenarios", default="solve,info,mixed", help="comma-separated")
    args = parser.parse_args()
    print(f"python {sys.version.split()[0]}, {os.cpu_count()} cores, {args.duration:g} s each")
    table = main(
        args.duration,
        [int(n) for n in args.workers.split(",") if n],
        [s for s in args.scenarios.split(",") if s],
    )
    print_table(table)
