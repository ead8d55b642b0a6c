"""Where the time of a columnar batch goes: each stage of the service's path in this process,
and the same payload through Zenoh as plain bytes and through shared memory.

    python benchmarks/service_columnar.py [K]        # default K = 100_000 problems, n = 2
    python benchmarks/service_columnar.py --against REV [K] [ROUNDS]

``--against REV``: this checkout and git revision REV in turns, each side its own ``allocsvc
serve`` and its own `Client` in a process of its own (REV exported with ``git archive`` to a
temporary directory), one side alive at a time, `BLOCKS` blocks of ROUNDS calls per side
(default 11); per side the median end-to-end time of one columnar solve and the minor page faults
per call in the client and in the service (``/proc/<pid>/stat``), and the ratio of each block
pair.

In-process stages (median of interleaved rounds, the arrays of `allocsvc_bench.problems`):
encoding the request (`allocsvc.codec.columnar.encode_arrays`), reading the received bytes as
views (`allocsvc.codec.npz.read_npz`), solving (`solve_columnar`: the checks, the batched
kernel, the status codes), encoding the answer, and the whole `handle_columnar`. Then a bare
echo queryable in another process (`allocsvc_bench.echo`) receives the request payload and
answers with a small reply: once sent as bytes, once from a Zenoh shared-memory buffer
(`allocsvc.transport.SharedPayloads`), round trips interleaved.
"""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from allocsvc.client import Client
from allocsvc.codec import columnar
from allocsvc.codec.npz import read_npz
from allocsvc.transport import SharedPayloads
from allocsvc_bench import problems
from allocsvc_bench.service_rows import free_port, spawned
from allocsvc_bench.timing import interleaved

MS = 1e3


def main(k: int = 100_000) -> None:
    """Print the stage table and the transport comparison for K problems with 2 arms."""
    columnar.warm_up()
    arrays = problems.columnar_arrays(k, 2, seed=12)
    payload = bytes(columnar.encode_arrays(arrays))
    received = read_npz(payload)
    answer = columnar.solve_columnar(received, k, 2)
    stages = interleaved(
        {
            "encode the request (client)": lambda: columnar.encode_arrays(arrays),
            "read the payload as views": lambda: read_npz(payload),
            "solve: checks, kernel, status": lambda: columnar.solve_columnar(received, k, 2),
            "encode the answer": lambda: columnar.encode_arrays(answer),
            "handle_columnar, all of it": lambda: columnar.handle_columnar("solve", payload, k, 2),
        },
        number=3,
        repeat=7,
    )
    print(f"K = {k:,} problems, n = 2, diagonal costs; request {len(payload) / 1e6:.1f} MB\n")
    print("| stage, in-process | median [ms] |\n|---|---:|")
    for name, seconds in stages.items():
        print(f"| {name} | {seconds * MS:.1f} |")
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    echo_args = [sys.executable, "-m", "allocsvc_bench.echo", "--listen", endpoint]
    with spawned([*echo_args, "--key", "benchecho/**"], "serving"), Client(endpoint) as client:
        shared = SharedPayloads()
        session = client._session  # the raw get: the echo answers the payload's own bytes

        def round_trip(make: str) -> float:
            start = time.perf_counter()
            data = shared.payload(bytearray(payload)) if make == "shared" else payload
            for reply in session.get("benchecho/columnar", payload=data, timeout=60.0):
                assert reply.ok is not None
            return time.perf_counter() - start

        times: dict[str, list[float]] = {"bytes": [], "shared": []}
        for turn in range(9):
            for name, series in times.items():
                seconds = round_trip(name)
                if turn >= 2:  # the first two rounds warm both up
                    series.append(seconds)
    print(
        "\n| echo round trip of the request payload, answered back as bytes | median [ms] |"
        "\n|---|---:|"
    )
    for name, values in times.items():
        print(f"| sent as {name} | {statistics.median(values) * MS:.1f} |")


SIDE = r"""
import resource, sys, time
import orjson
from allocsvc_bench import problems
from allocsvc_bench.service_rows import free_port, spawned
from allocsvc.client import Client

def faults(pid):
    return int(open(f"/proc/{pid}/stat").read().rsplit(")", 1)[1].split()[7])

endpoint = f"tcp/127.0.0.1:{free_port()}"
arrays = problems.columnar_arrays(int(sys.argv[1]), 2, seed=12)
serve = [sys.executable, "-m", "allocsvc.cli", "serve", "--listen", endpoint]
with spawned(serve, "serving") as service, Client(endpoint) as client:
    for _ in range(3):  # the kernel's warm-up, and the buffers' first use
        client.solve_columnar(arrays, timeout=120.0)
    lone = orjson.dumps(problems.solve_request(2, seed=7))
    deadline = time.monotonic() + 300.0  # a fresh export compiles the request kernel (numba)
    while time.monotonic() < deadline:  # in the background: wait until a lone request is fast
        start = time.perf_counter()
        client.query_raw("solve", lone)
        if time.perf_counter() - start < 0.02:
            break
        time.sleep(0.5)
    print("ready", flush=True)
    for _ in sys.stdin:
        mine, theirs = resource.getrusage(resource.RUSAGE_SELF).ru_minflt, faults(service.pid)
        start = time.perf_counter()
        answer = client.solve_columnar(arrays, timeout=120.0)
        seconds = time.perf_counter() - start
        assert (answer["status"] == 0).all()
        mine = resource.getrusage(resource.RUSAGE_SELF).ru_minflt - mine
        print(seconds, mine, faults(service.pid) - theirs, flush=True)
"""


BLOCKS = 4
"""Blocks per side of `against`: one side's service and client alive at a time (the other's
idle processes, their kernel threads and pools, would share the machine with it)."""


def against(revision: str, k: int, rounds: int) -> None:
    """This checkout and `revision` side by side (module docstring)."""
    repo = Path(__file__).resolve().parents[1]
    with tempfile.TemporaryDirectory() as directory:
        archive = subprocess.run(
            ["git", "-C", str(repo), "archive", revision], capture_output=True, check=True
        ).stdout
        subprocess.run(["tar", "-x", "-C", directory], input=archive, check=True)
        sides = {"this checkout": str(repo), revision: directory}
        figures: dict[str, list[tuple[float, int, int]]] = {name: [] for name in sides}
        for block in range(BLOCKS):  # one side alive at a time, in turns
            for name in list(sides) if block % 2 == 0 else list(sides)[::-1]:
                path = os.pathsep.join([sides[name], os.path.join(sides[name], "benchmarks")])
                worker = subprocess.Popen(
                    [sys.executable, "-c", SIDE, str(k)],
                    stdin=subprocess.PIPE,
                    stdout=subprocess.PIPE,
                    text=True,
                    env=dict(os.environ, PYTHONPATH=path),
                    cwd=directory,
                )
                assert worker.stdin is not None and worker.stdout is not None
                assert worker.stdout.readline().strip() == "ready"
                for _ in range(rounds):
                    worker.stdin.write("go\n")
                    worker.stdin.flush()
                    seconds, mine, theirs = worker.stdout.readline().split()
                    figures[name].append((float(seconds), int(mine), int(theirs)))
                worker.stdin.close()
                worker.wait()
    print(f"K = {k:,} problems, n = 2, diagonal costs; {BLOCKS} blocks of {rounds} per side\n")
    print("| side | median [ms] | range [ms] | M problems/s | faults/call client, service |")
    print("|---|---:|---:|---:|---:|")
    for name, rows in figures.items():
        times = [row[0] for row in rows]
        median = statistics.median(times)
        client_faults = statistics.median(row[1] for row in rows)
        service_faults = statistics.median(row[2] for row in rows)
        print(
            f"| {name} | {median * MS:.1f} | {min(times) * MS:.0f}–{max(times) * MS:.0f} "
            f"| {k / median / 1e6:.2f} | {client_faults:.0f}, {service_faults:.0f} |"
        )
    here, there = figures.values()
    blocks = [
        statistics.median(t[0] for t in there[i * rounds : (i + 1) * rounds])
        / statistics.median(t[0] for t in here[i * rounds : (i + 1) * rounds])
        for i in range(BLOCKS)
    ]
    print(
        f"\n{revision} / this checkout, per block (medians): "
        f"{', '.join(f'{r:.2f}' for r in blocks)}; load average {os.getloadavg()[0]:.1f}"
    )


if __name__ == "__main__":
    if len(sys.argv) > 2 and sys.argv[1] == "--against":
        numbers = [int(a) for a in sys.argv[3:]]
        against(sys.argv[2], *(numbers + [100_000, 11][len(numbers) :])[:2])
    else:
        main(int(sys.argv[1]) if len(sys.argv) > 1 else 100_000)
