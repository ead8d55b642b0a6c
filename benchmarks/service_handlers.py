"""Which query handler should the service use? Inline + pool, callback, or FIFO channel + N workers.

Starts the real service (`allocsvc.service.main`, cross-check on as ``allocsvc serve``; through
``benchmarks/service_overhead.py --serve``) in a separate process once per design, then drives it
from this process with 1 and 8 concurrent clients (one Zenoh client session each) for a fixed
time per scenario:

- ``solve``: lone solve requests (cross-checked, the service's default) — the common case;
- ``info``: the cheapest query — the handler's own overhead;
- ``mixed``: 7 clients send lone solves while 1 sends 100-item batches — head-of-line blocking;
- ``batches``: 4 clients send lone solves while 4 send 100-item batches — batches in parallel.

Prints one table: throughput [requests/s], p50 and p99 latency [ms] of the lone requests, the
throughput ratio against the callback baseline of the same scenario, and the batch items
answered per second. The designs take
turns within each round, so load from elsewhere on the machine falls on all of them alike.

A design is ``callback``, ``inline`` (callback + shared pool of `--pool` workers, the default),
``inline xN`` (a pool of N), ``channel xN``, each optionally with ``@S`` (the same with
``sys.setswitchinterval(S)``)::

    python benchmarks/service_handlers.py [--duration 2] [--rounds 3] [--workers 1,2,4,8]
        [--designs callback,inline,inline@0.001]

One run (2-core VM, other work on it, load average ≈ 3; 3 rounds of 2 s; the real solves of
the code of that day, ≈ 0.5 ms of JSON handling a request in the service, cross-check on;
``--designs callback,inline --workers 4``). Single cells vary by ±20 % between runs, ``mixed``
inline by up to 3×; the ranges over runs are in `allocsvc.service`'s docstring:

| design | scenario | clients | lone [req/s] | vs callback | p50 [ms] | p99 [ms] | batch [items/s] |
|---|---|---:|---:|---:|---:|---:|---:|
| callback | solve | 1 | 928 | 1.00 | 1.06 | 2.21 | 0 |
| inline | solve | 1 | 909 | 0.98 | 1.05 | 2.09 | 0 |
| channel x4 | solve | 1 | 802 | 0.86 | 1.13 | 2.11 | 0 |
| callback | solve | 8 | 1782 | 1.00 | 4.92 | 7.21 | 0 |
| inline | solve | 8 | 1726 | 0.97 | 4.73 | 6.39 | 0 |
| channel x4 | solve | 8 | 1059 | 0.59 | 7.05 | 16.50 | 0 |
| callback | info | 1 | 3078 | 1.00 | 0.33 | 0.64 | 0 |
| inline | info | 1 | 3111 | 1.01 | 0.31 | 0.66 | 0 |
| channel x4 | info | 1 | 2852 | 0.93 | 0.35 | 0.76 | 0 |
| callback | info | 8 | 10797 | 1.00 | 0.71 | 2.04 | 0 |
| inline | info | 8 | 9496 | 0.88 | 0.79 | 2.08 | 0 |
| channel x4 | info | 8 | 10036 | 0.93 | 0.73 | 2.33 | 0 |
| callback | mixed | 8 | 253 | 1.00 | 26.09 | 45.66 | 3550 |
| inline | mixed | 8 | 390 | 1.54 | 12.78 | 56.51 | 1650 |
| channel x4 | mixed | 8 | 518 | 2.05 | 11.17 | 37.32 | 1150 |
| callback | batches | 8 | 38 | 1.00 | 97.18 | 173.02 | 3700 |
| inline | batches | 8 | 99 | 2.57 | 33.91 | 116.53 | 2450 |
| channel x4 | batches | 8 | 61 | 1.58 | 59.85 | 181.41 | 2600 |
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

    design: str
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


def design_spec(design: str, pool: int, body: str = "real") -> str:
    """The `service_overhead.serve` spec of a design name (see the module docstring)."""
    name, _, switch = design.partition("@")
    handler, _, workers = name.partition(" x")
    if handler not in ("inline", "callback", "channel") or (handler == "channel" and not workers):
        raise ValueError(f"unknown design {design!r}")
    spec = f"handler:{handler},workers:{int(workers or pool)}"
    return spec + f",body:{body},check:on" + (f",switch:{float(switch)}" if switch else "")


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
    names: list[str],
    scenarios: list[str],
    rounds: int,
    pool: int,
    body: str = "real",
) -> list[Result]:
    """Measure every design × scenario × client count; return the results.

    Every design's service runs at once (idle when not measured) and the designs take turns,
    scenario by scenario, for `rounds` rounds: a burst of load from elsewhere on the machine
    then hits every design alike. Throughput is the median over rounds; latency percentiles
    are over all rounds' requests.
    """
    endpoints = [f"tcp/127.0.0.1:{free_port()}" for _ in names]
    processes = []
    try:
        for name, endpoint in zip(names, endpoints, strict=True):
            processes.append(start_service(design_spec(name, pool, body), endpoint))
        runs = [
            (s, c) for s in scenarios for c in (1, 8) if not (s in ("mixed", "batches") and c == 1)
        ]
        rates: dict[tuple[str, str, int], list[float]] = {}
        latencies: dict[tuple[str, str, int], list[float]] = {}
        items: dict[tuple[str, str, int], list[float]] = {}
        for number in range(rounds):
            for scenario, clients in runs:
                for name, endpoint in zip(names, endpoints, strict=True):
                    rate, lat, batch_rate = drive(endpoint, scenario, clients, duration)
                    rates.setdefault((name, scenario, clients), []).append(rate)
                    latencies.setdefault((name, scenario, clients), []).extend(lat)
                    items.setdefault((name, scenario, clients), []).append(batch_rate)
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
            statistics.median(items[(name, scenario, clients)]),
        )
        for scenario, clients in runs
        for name in names
    ]


def print_table(results: list[Result]) -> None:
    """The results as a Markdown table with ratios against the callback design."""
    base = {(r.scenario, r.clients): r.throughput for r in results if r.design == "callback"}
    print()
    print(
        "| design | scenario | clients | lone [req/s] | vs callback | p50 [ms] | p99 [ms] "
        "| batch [items/s] |"
    )
    print("|---|---|---:|---:|---:|---:|---:|---:|")
    for r in results:
        ratio = r.throughput / base[(r.scenario, r.clients)]
        print(
            f"| {r.design} | {r.scenario} | {r.clients} | {r.throughput:.0f} | {ratio:.2f} "
            f"| {r.p50_ms:.2f} | {r.p99_ms:.2f} | {r.batch_items:.0f} |"
        )


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--duration", type=float, default=2.0, help="seconds per measurement")
    parser.add_argument("--rounds", type=int, default=3, help="rounds (median throughput)")
    parser.add_argument("--workers", default="2,4", help="channel worker counts to measure")
    parser.add_argument("--pool", type=int, default=4, help="pool workers of the inline design")
    parser.add_argument(
        "--body",
        default="real",
        help="handle_payload: real, or work:N (N µs of Python per request, service_overhead.py)",
    )
    parser.add_argument(
        "--designs", default="callback,inline", help="designs besides the channel ones"
    )
    parser.add_argument("--scenarios", default="solve,info,mixed", help="comma-separated")
    args = parser.parse_args()
    print(
        f"python {sys.version.split()[0]}, {os.cpu_count()} cores, load average "
        f"{os.getloadavg()[0]:.1f}, {args.rounds} rounds of {args.duration:g} s"
    )
    designs = [d for d in args.designs.split(",") if d]
    designs += [f"channel x{int(n)}" for n in args.workers.split(",") if n]
    if "callback" not in designs:
        designs.insert(0, "callback")  # the baseline of the ratios
    scenarios = [s for s in args.scenarios.split(",") if s]
    table = main(args.duration, designs, scenarios, args.rounds, args.pool, args.body)
    print_table(table)
