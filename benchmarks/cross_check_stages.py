"""Where a lone request's cross-check goes: the codec's lone route with one part replaced.

In-process (`handle_payload`), n = 2, diagonal costs, each variant timed by this thread's CPU
time (a loaded machine's waits for a core left out), in interleaved rounds. The variants
replace `allocation.solve_and_cross_check_lone` as the codec calls it:

- ``off``: cross-check off (the baseline of every extra);
- ``on``: the service's default, the prepared one-call cross-check;
- ``reply only``: the request kernel alone and a fixed, agreeing cross-check (the reply's share);
- ``compiled only``: the one compiled call with every buffer cached, no Python around it;
- ``compiled twice``: that call twice in a row (the second one runs warm);
- ``cross-check call twice``: the request kernel, then the cross-check's compiled call
  (`daqp_native.equality_batch_cross_check`) twice (the second one runs warm).

    PYTHONPATH=benchmarks python benchmarks/cross_check_stages.py [--rounds 7] [--number 500]
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable
from typing import Any

import numpy as np
import orjson

Array = Any


def main(rounds: int, number: int) -> None:
    """Print each variant's CPU time per request and its extra over ``off`` [µs]."""
    from allocsvc.allocation import allocator
    from allocsvc.codec import solve as codec
    from allocsvc.codec.dispatch import handle_payload
    from allocsvc.codec.operations import OperationContext
    from allocsvc.kernels import request_rows
    from allocsvc.kernels import requests as request_kernel
    from allocsvc.solvers import daqp_, daqp_native
    from allocsvc.solvers.cross_check import CrossCheck
    from allocsvc_bench.io_rows import lone_request_forms

    request_kernel.warm_up()
    off = OperationContext(single=True, cross_check_single=False)
    on = OperationContext(single=True, cross_check_single=True)
    payload = orjson.dumps(lone_request_forms()["diagonal"])
    assert b'"agrees":true' in handle_payload("solve", payload, on).body  # prepares the call
    real = codec.solve_and_cross_check_lone
    prepared = allocator._lone_calls.calls[("daqp", 2)]
    one_call = daqp_._solve_and_cross_check[0]
    cross_check_call = daqp_native.kernel("equality_batch_cross_check", compiled=True)
    settings, native = daqp_._native_buffers()
    fixed = (CrossCheck("daqp", 0.0, 1e-8, True), "optimal")

    def reply_only(loads: Array, arms: Array) -> Any:
        arm_out, summary = request_kernel.solve_packed(loads, arms, prepared.arm_start)
        return arm_out, summary, fixed

    def compiled(loads: Array, arms: Array, times: int = 1) -> Any:
        arm_out = np.empty((arms.shape[0], request_rows.ARM_OUT_FIELDS))
        summary = np.empty((1, request_rows.OUT_FIELDS))
        for _ in range(times):
            one_call(
                loads, arms, prepared.arm_start, request_kernel.PARAMETERS, arm_out, summary,
                prepared.positions, prepared.layout, prepared.work, settings, native, 1e-9,
                1e-8, prepared.verdicts,
            )  # fmt: skip
        return arm_out, summary, fixed

    def cross_check_twice(loads: Array, arms: Array) -> Any:
        arm_out, summary = request_kernel.solve_packed(loads, arms, prepared.arm_start)
        for _ in range(2):
            cross_check_call(
                arms, arm_out, loads, summary, prepared.arm_start, prepared.positions,
                prepared.layout, prepared.work, settings, native, 1e-9,
            )  # fmt: skip
        return arm_out, summary, fixed

    variants: dict[str, tuple[Callable[..., Any], OperationContext]] = {
        "off": (real, off),
        "on": (real, on),
        "reply only": (reply_only, on),
        "compiled only": (compiled, on),
        "compiled twice": (lambda loads, arms: compiled(loads, arms, 2), on),
        "cross-check call twice": (cross_check_twice, on),
    }

    def run(name: str, count: int) -> float:
        codec.solve_and_cross_check_lone, context = variants[name]  # type: ignore[assignment]
        start = time.thread_time()
        for _ in range(count):
            handle_payload("solve", payload, context)
        return (time.thread_time() - start) / count * 1e6

    try:
        for name in variants:
            run(name, number // 2)
        figures: dict[str, list[float]] = {name: [] for name in variants}
        for _ in range(rounds):
            for name in variants:
                figures[name].append(run(name, number))
    finally:
        codec.solve_and_cross_check_lone = real  # type: ignore[assignment]
    median = {name: statistics.median(values) for name, values in figures.items()}
    print(f"{'variant':<24} {'CPU [µs]':>9} {'extra [µs]':>11}")
    for name, value in median.items():
        print(f"{name:<24} {value:>9.1f} {value - median['off']:>11.1f}")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=7)
    parser.add_argument("--number", type=int, default=500)
    arguments = parser.parse_args()
    main(arguments.rounds, arguments.number)
