"""The plain pass against the general decoder, in one process, side by side.

Per request of a batch of 100 and of 10 000 (`handle_payload`, cross-check off, n = 2), per
request of a gathered group of 2, 4 and 8 lone requests as the service answers them
(`handle_lone_payloads`, cross-checked: the service's default) and per lone request (below
`PLAIN_PASS_MIN_REQUESTS` the pass is not used: the lone rows show that it is off there, the two
columns the same code), the pass on and off in turns, median of the rounds [µs per request].

    PYTHONPATH=benchmarks python benchmarks/plain_pass.py [--rounds 3]
"""

from __future__ import annotations

import argparse
import functools
import os
import time
from collections.abc import Callable
from typing import Any

import orjson

from allocsvc_bench import problems
from allocsvc_bench.io_rows import lone_request_forms


def _median_us(run: Callable[[], Any], count: int, repeats: int) -> float:
    run()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        run()
        times.append((time.perf_counter() - start) / count * 1e6)
    return sorted(times)[len(times) // 2]


def _times(run: Callable[[], Any], count: int) -> None:
    for _ in range(count):
        run()


def main(rounds: int) -> None:
    """Print one line per round: per case the general decoder / the plain pass [µs]."""
    from allocsvc.codec import solve as solve_codec
    from allocsvc.codec.dispatch import handle_payload
    from allocsvc.codec.lone import handle_lone_payloads
    from allocsvc.codec.operations import OperationContext
    from allocsvc.kernels import requests

    requests.warm_up()
    plain_pass = solve_codec.plain_pass
    off = OperationContext(single=True, cross_check_single=False)
    service = OperationContext(single=True, cross_check_single=True)
    lone = orjson.dumps(lone_request_forms()["diagonal"])
    batches = {
        k: orjson.dumps([problems.solve_request(2, seed=4, index=i) for i in range(k)])
        for k in (100, 10_000)
    }
    groups = {
        k: [orjson.dumps(problems.solve_request(2, seed=7, index=i)) for i in range(k)]
        for k in (2, 4, 8)
    }
    for _ in range(rounds):
        row = [f"load {os.getloadavg()[0]:.1f}"]
        cases: list[tuple[str, Any, int, int]] = [("lone", lone, 1, 7)]
        cases += [
            (f"batch {k}", payload, k, 7 if k < 1000 else 3) for k, payload in batches.items()
        ]
        cases += [(f"group {k}", group, k, 7) for k, group in groups.items()]
        for name, payload, count, repeats in cases:
            figures = []
            for use in (False, True):
                solve_codec.plain_pass = plain_pass if use else (lambda items, max_arms: None)
                if isinstance(payload, list):  # a gathered group, answered 200 times a round
                    group = functools.partial(handle_lone_payloads, "solve", payload, service)
                    run, calls = functools.partial(_times, group, 200), 200 * count
                elif count > 1:
                    run, calls = functools.partial(handle_payload, "solve", payload, off), count
                else:
                    once = functools.partial(handle_payload, "solve", payload, off)
                    run, calls = functools.partial(_times, once, 1000), 1000
                figures.append(_median_us(run, calls, repeats))
            row.append(
                f"{name} {figures[0]:.1f} / {figures[1]:.1f} = {figures[1] / figures[0]:.2f}"
            )
        solve_codec.plain_pass = plain_pass
        print(" | ".join(row), flush=True)


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=3)
    main(parser.parse_args().rounds)
