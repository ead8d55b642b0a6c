"""Where the time of a columnar batch goes: each stage of the service's path in this process,
and the same payload through Zenoh as plain bytes and through shared memory.

    python benchmarks/service_columnar.py [K]        # default K = 100_000 problems, n = 2

In-process stages (median of interleaved rounds, the arrays of `allocsvc_bench.problems`):
encoding the request (`allocsvc.codec.columnar.encode_arrays`), reading the received bytes as
views (`allocsvc.codec.npz.read_npz`), solving (`solve_columnar`: the checks, the batched
kernel, the status codes), encoding the answer, and the whole `handle_columnar`. Then a bare
echo queryable in another process (`allocsvc_bench.echo`) receives the request payload and
answers with a small reply: once sent as bytes, once from a Zenoh shared-memory buffer
(`allocsvc.transport.SharedPayloads`), round trips interleaved.
"""

from __future__ import annotations

import statistics
import sys
import time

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


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 100_000)
