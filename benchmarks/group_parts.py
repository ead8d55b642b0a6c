"""Where a gathered group's time goes: each stage of `handle_lone_payloads` timed on its own.

Groups of k lone 2-arm solve requests as the service answers them (cross-checked, the service's
default), answered many times in one thread; each stage is wrapped and its CPU time summed
[µs per group]. The wrapping adds about a microsecond per wrapped call, so the stages sum to a
little more than the group alone costs; the total line is the group's own time.

    PYTHONPATH=benchmarks python benchmarks/group_parts.py [--sizes 1,2,4,8] [--calls 3000]
"""

from __future__ import annotations

import argparse
import functools
import os
import time
from collections.abc import Callable
from types import ModuleType
from typing import Any

import orjson

from allocsvc_bench import problems

STAGES = (
    ("codec.lone", "parse_json", "parse"),
    ("codec.solve", "plain_pass", "plain pass (marshal, arrays, compiled call)"),
    ("kernels.requests", "pack_requests", "  of which the compiled call and its arrays"),
    ("codec.solve", "_plain_entry", "entries of the plain pass"),
    ("codec.solve", "decode_request", "general decoder"),
    ("codec.solve", "_solve_and_cross_check", "request kernel + cross-check"),
    ("codec.solve", "_Solved", "kernel outputs as lists"),
    ("codec.solve", "_cross_checks", "other cross-checks"),
    ("codec.solve", "_answer", "replies"),
    ("codec.dispatch", "dump_json", "dump"),
    ("codec.dispatch", "_run_batch", "solve_items and its stages"),
)
"""(module under allocsvc, attribute, label) of every stage timed."""


def _wrap(module: ModuleType, name: str, spent: dict[str, int]) -> None:
    inner: Callable[..., Any] = getattr(module, name)

    @functools.wraps(inner)
    def timed(*args: Any, **kwargs: Any) -> Any:
        start = time.thread_time_ns()
        try:
            return inner(*args, **kwargs)
        finally:
            spent[name] = spent.get(name, 0) + time.thread_time_ns() - start

    setattr(module, name, timed)


def main(sizes: list[int], calls: int) -> None:
    """Print per group size the group's CPU time and each stage's [µs per group]."""
    import importlib

    from allocsvc.codec.lone import handle_lone_payloads
    from allocsvc.codec.operations import OperationContext
    from allocsvc.kernels import requests

    requests.warm_up()
    service = OperationContext(cross_check_single=True)
    payloads = [orjson.dumps(problems.solve_request(2, seed=7, index=i)) for i in range(64)]
    print(f"load average {os.getloadavg()[0]:.1f}")
    for size in sizes:
        group = payloads[:size]
        repeats = max(1, calls // size)

        def answer(count: int, group: list[bytes] = group) -> None:
            for _ in range(count):
                now = time.monotonic()
                handle_lone_payloads("solve", group, service.received(now), [now] * len(group))

        answer(100)
        start = time.thread_time_ns()
        answer(repeats)
        alone = (time.thread_time_ns() - start) / repeats / 1e3
        spent: dict[str, int] = {}
        originals = []
        for module_name, name, _ in STAGES:
            module = importlib.import_module(f"allocsvc.{module_name}")
            originals.append((module, name, getattr(module, name)))
            _wrap(module, name, spent)
        answer(repeats)
        for module, name, original in originals:
            setattr(module, name, original)
        print(f"group of {size}: {alone:.1f} µs per group, {alone / size:.1f} per request")
        for _, name, label in STAGES:
            if name in spent:
                print(f"  {label:46s} {spent[name] / repeats / 1e3:7.1f}")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="1,2,4,8")
    parser.add_argument("--calls", type=int, default=3000, help="requests answered per size")
    arguments = parser.parse_args()
    main([int(size) for size in arguments.sizes.split(",")], arguments.calls)
