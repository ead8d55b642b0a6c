"""The service's resident memory under a steady mix of clients, over minutes.

    python benchmarks/service_soak.py [--seconds S] [--every E]

Starts ``allocsvc serve`` in another process and drives it from this one, every client waiting
for each reply before it sends the next: four clients of lone 2-arm ``solve`` requests, one of
200-item JSON batches and one of 10⁵-problem columnar batches (`Client.solve_columnar`). Prints
the service's VmRSS (``/proc/<pid>/status``) and the replies so far every E seconds: a leak per
query shows as growth after the first samples.
"""

from __future__ import annotations

import argparse
import itertools
import sys
import threading
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "benchmarks"))

from allocsvc.client import Client  # noqa: E402
from allocsvc_bench import problems  # noqa: E402
from allocsvc_bench.service_rows import free_port, spawned  # noqa: E402
from service_flood import resident_mib  # noqa: E402


def soak(seconds: float, every: float) -> None:
    """Run the mix for `seconds`, printing the service's RSS every `every` seconds."""
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    command = [sys.executable, "-m", "allocsvc.cli", "serve", "--listen", endpoint]
    with spawned(command, "serving") as service:
        stop = time.monotonic() + seconds
        replies = itertools.count()

        def lone(seed: int) -> None:
            with Client([endpoint], timeout=60.0) as client:
                for index in itertools.count():
                    if time.monotonic() >= stop:
                        return
                    client.solve(problems.solve_request(2, seed=seed, index=index))
                    next(replies)

        def batches() -> None:
            batch = [problems.solve_request(2, seed=2, index=i) for i in range(200)]
            with Client([endpoint], timeout=60.0) as client:
                while time.monotonic() < stop:
                    client.solve(batch)
                    next(replies)

        def columnar() -> None:
            arrays = problems.columnar_arrays(100_000, 2, seed=12)
            with Client([endpoint], timeout=120.0) as client:
                while time.monotonic() < stop:
                    client.solve_columnar(arrays)
                    next(replies)

        threads = [threading.Thread(target=lone, args=(seed,)) for seed in range(4)]
        threads += [threading.Thread(target=batches), threading.Thread(target=columnar)]
        started = time.monotonic()
        for thread in threads:
            thread.start()
        while time.monotonic() < stop:
            answered = int(repr(replies)[6:-1])
            print(
                f"{time.monotonic() - started:6.0f} s  RSS {resident_mib(service.pid):7.1f} MiB"
                f"  replies {answered}",
                flush=True,
            )
            time.sleep(every)
        for thread in threads:
            thread.join()
        print(f"end  RSS {resident_mib(service.pid):7.1f} MiB", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=240.0)
    parser.add_argument("--every", type=float, default=15.0)
    args = parser.parse_args()
    soak(args.seconds, args.every)


if __name__ == "__main__":
    main()
