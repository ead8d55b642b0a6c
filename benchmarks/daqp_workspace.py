"""DAQP's call alone: a fresh ``daqp_quadprog`` against a kept workspace, on a request's QPs.

Two programs, taken from real requests: the cross-check's equality QP of the lone 2-arm
request (diagonal costs; `solve_path.py`'s case) and the rows route's QP of the binding 2-UR5
request (effort limits binding; `allocsvc_bench.robot_rows`). Each is solved by the compiled
`daqp_native.quadprog` (DAQP sets up and frees its workspace per call, as before) and
`daqp_native.quadprog_kept` (set up once, restored and updated per call), timed per call with
`time.perf_counter_ns` in two states: right after an in-process request (cross-check off:
what a request leaves in the caches) and again at once (warm). Rounds interleave the
variants; the answers are checked to be the same bits first.

    PYTHONPATH=benchmarks python benchmarks/daqp_workspace.py [--rounds 5] [--number 400]
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable
from typing import Any

import numpy as np
import orjson

from allocsvc.solvers.daqp_native import STRUCT_WORDS

Array = Any


def _cross_check_program() -> list[Array]:
    """The lone diagonal request's scaled equality QP, as `equality_batch_cross_check` hands
    it to DAQP (P, q, A, b, b, senses)."""
    from allocsvc.allocation import allocator
    from allocsvc.codec.dispatch import handle_payload
    from allocsvc.codec.operations import OperationContext
    from allocsvc.kernels import program_rows as rows
    from allocsvc_bench.io_rows import lone_request_forms

    on = OperationContext(single=True, cross_check_single=True)
    assert (
        b'"agrees":true'
        in handle_payload("solve", orjson.dumps(lone_request_forms()["diagonal"]), on).body
    )
    prepared = allocator._lone_calls.calls[("daqp", 2)]
    layout, work, n = prepared.layout, prepared.work, 12
    v0, m0 = layout[rows.SECTIONS], layout[rows.SECTIONS + 1]
    p = work[layout[rows.SECTION_P] + m0 : layout[rows.SECTION_P] + m0 + n * n].reshape(n, n)
    q = work[layout[rows.SECTION_Q] + v0 : layout[rows.SECTION_Q] + v0 + n]
    a = work[layout[rows.SECTION_A] + 6 * v0 : layout[rows.SECTION_A] + 6 * v0 + 6 * n]
    b = work[layout[rows.SECTION_B] : layout[rows.SECTION_B] + 6]
    sense = np.full(6, 5, dtype=np.int32)
    return [p.copy(), q.copy(), a.reshape(6, n).copy(), b.copy(), b.copy(), sense]


def _rows_route_program() -> list[Array]:
    """The binding 2-UR5 request's QP as the rows route hands it to DAQP (its interpreted
    entry run once with the call recorded)."""
    from allocsvc.allocation.limits import row_program
    from allocsvc.codec.operations import OperationContext, solve_operation
    from allocsvc_bench.robot_rows import two_ur5_request

    request = two_ur5_request(40.0, (0.0, 0.15, 0.0))
    context = OperationContext(single=True)
    recorded: dict[str, Any] = {}
    import allocsvc.codec.robot as robot_codec

    real = robot_codec.solve_from_rows  # the robot path's call of the rows route

    def record(*arguments: Any) -> Any:
        recorded["arguments"] = arguments
        return real(*arguments)

    robot_codec.solve_from_rows = record  # type: ignore[assignment]
    try:
        solve_operation(request, context)
    finally:
        robot_codec.solve_from_rows = real  # type: ignore[assignment]
    arm_rows, g, row_arm, arms, arm_out, summary_row, has_internal = recorded["arguments"]
    calls: list[list[Array]] = []
    solve = row_program.quadprog_kept

    def copy(*arguments: Any) -> int:
        calls.append([np.array(value, copy=True) for value in arguments[:6]])
        return solve(*arguments)  # type: ignore[no-any-return]

    row_program.quadprog_kept = copy  # type: ignore[assignment]
    try:
        settings, structs = row_program._daqp_words()
        row_program._kernels.interpreted["solve_limited_rows"](
            arms, arm_out, summary_row, has_internal, arm_rows, g, row_arm,
            row_program._PARAMETERS, settings, structs,
        )  # fmt: skip
    finally:
        row_program.quadprog_kept = solve  # type: ignore[assignment]
    return calls[0]


def _calls(
    program: list[Array],
    fresh: Callable[..., int],
    kept: Callable[..., int],
    settings: Array,
    workspace: Array,
) -> tuple[dict[str, tuple[Array, Array]], dict[str, Callable[[], int]]]:
    """Each variant's x and λ, and the call that solves `program` into them."""
    n, m = program[0].shape[0], program[3].shape[0]
    outputs = {name: (np.empty(n), np.empty(m)) for name in ("fresh", "kept")}
    structs = np.zeros(STRUCT_WORDS, dtype=np.int64)

    def solve_fresh() -> int:
        return fresh(*program[:5], program[5].copy(), settings, *outputs["fresh"], structs)

    def solve_kept() -> int:
        return kept(*program[:5], program[5].copy(), settings, *outputs["kept"], structs, workspace)

    return outputs, {"fresh": solve_fresh, "kept": solve_kept}


def main(rounds: int, number: int) -> None:
    """Print each program's call, fresh and kept, after a request and warm [µs]."""
    from allocsvc.codec.dispatch import handle_payload
    from allocsvc.codec.operations import OperationContext
    from allocsvc.kernels import requests as request_kernel
    from allocsvc.solvers import daqp_, daqp_native
    from allocsvc_bench.io_rows import lone_request_forms

    request_kernel.warm_up()
    off = OperationContext(single=True, cross_check_single=False)
    payload = orjson.dumps(lone_request_forms()["diagonal"])
    fresh = daqp_native.kernel("quadprog", compiled=True)
    kept_entry = daqp_native.kernel("quadprog_kept", compiled=True)
    settings = daqp_native.settings_buffer(**daqp_.SETTINGS)
    workspace = daqp_native.KeptWorkspace()
    clock = time.perf_counter_ns
    table: dict[str, dict[str, tuple[list[float], list[float]]]] = {}
    for label, program in (
        ("cross-check QP (12 variables, 6 rows)", _cross_check_program()),
        ("rows-route QP, binding 2 UR5", _rows_route_program()),
    ):
        m = program[3].shape[0]
        outputs, calls = _calls(program, fresh, kept_entry, settings, workspace.words)
        for call in calls.values():
            call()
            call()
        assert outputs["fresh"][0].tobytes() == outputs["kept"][0].tobytes()
        assert outputs["fresh"][1].tobytes() == outputs["kept"][1].tobytes()
        figures = table[f"{label}, m = {m}"] = {name: ([], []) for name in calls}
        for _ in range(rounds):
            for name, call in calls.items():
                after, again = [], []
                for _ in range(number):
                    handle_payload("solve", payload, off)
                    start = clock()
                    call()
                    middle = clock()
                    call()
                    after.append(middle - start)
                    again.append(clock() - middle)
                figures[name][0].append(statistics.median(after) / 1e3)
                figures[name][1].append(statistics.median(again) / 1e3)
    print(f"{'program':<44} {'call':<6} {'after a request [µs]':>21} {'warm [µs]':>10}")
    for label, figures in table.items():
        for name, (after_runs, again_runs) in figures.items():
            print(
                f"{label:<44} {name:<6} {statistics.median(after_runs):>21.2f} "
                f"{statistics.median(again_runs):>10.2f}"
            )
        ratio = statistics.median(figures["kept"][0]) / statistics.median(figures["fresh"][0])
        print(f"{'':<44} kept / fresh after a request: {ratio:.2f}")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--number", type=int, default=400)
    arguments = parser.parse_args()
    main(arguments.rounds, arguments.number)
