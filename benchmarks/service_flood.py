"""What a client that sends faster than the service answers does to the service's memory.

    python benchmarks/service_flood.py [--queries N] [--max-queued M ...]

For each ``--max-queued`` value (default: the service's default, and 10⁹ — as good as
unbounded), starts ``allocsvc serve`` in another process, sends N lone 2-arm ``solve`` queries
from one session without waiting for any reply (Zenoh ``get`` with a callback), then waits for
every reply. Prints, per setting: the replies that solved, the ``overloaded`` refusals, and the
service's resident memory (VmRSS of ``/proc/<pid>/status``) before, at its peak while the
queries were held, and after.
"""

from __future__ import annotations

import argparse
import json
import sys
import threading
import time
from pathlib import Path

import orjson
import zenoh

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "benchmarks"))

from allocsvc.service import DEFAULT_MAX_QUEUED, build_config  # noqa: E402
from allocsvc_bench import problems  # noqa: E402
from allocsvc_bench.service_rows import free_port, spawned  # noqa: E402


def resident_mib(pid: int) -> float:
    """VmRSS of process `pid` [MiB]."""
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    return float("nan")


def flood(queries: int, max_queued: int) -> dict[str, float]:
    """Send `queries` lone requests at once to a fresh service; what came back, and its RSS."""
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    command = [sys.executable, "-m", "allocsvc.cli", "serve", "--listen", endpoint]
    command += ["--max-queued", str(max_queued)]
    with spawned(command, "serving") as service:
        config = build_config(listen=[f"tcp/127.0.0.1:{free_port()}"], connect=[endpoint])
        with zenoh.open(config) as session:
            time.sleep(1.0)  # let the sessions find each other
            payload = orjson.dumps(problems.solve_request(2, seed=3))
            before = resident_mib(service.pid)
            counts = {"optimal": 0, "overloaded": 0, "other": 0}
            finished = threading.Semaphore(0)
            lock = threading.Lock()

            def on_reply(reply: zenoh.Reply) -> None:
                if reply.ok is not None:
                    kind = "optimal" if b'"optimal"' in reply.ok.payload.to_bytes() else "other"
                else:
                    body = reply.err.payload.to_bytes() if reply.err is not None else b""
                    kind = "overloaded" if b'"overloaded"' in body else "other"
                with lock:
                    counts[kind] += 1

            for _ in range(queries):
                session.get(
                    "allocsvc/solve",
                    zenoh.handlers.Callback(on_reply, finished.release),
                    payload=payload,
                    encoding=zenoh.Encoding.APPLICATION_JSON,
                    timeout=600.0,
                )
            peak = resident_mib(service.pid)
            done = 0
            while done < queries:
                if finished.acquire(timeout=0.05):
                    done += 1
                else:
                    peak = max(peak, resident_mib(service.pid))
            after = resident_mib(service.pid)
    return {
        "max_queued": max_queued,
        **counts,
        "rss_before_mib": before,
        "rss_peak_mib": peak,
        "rss_after_mib": after,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--queries", type=int, default=20_000)
    parser.add_argument(
        "--max-queued", type=int, action="append", help="repeatable; default 1024 and 10^9"
    )
    args = parser.parse_args()
    for max_queued in args.max_queued or [DEFAULT_MAX_QUEUED, 10**9]:
        print(json.dumps(flood(args.queries, max_queued)), flush=True)


if __name__ == "__main__":
    main()
