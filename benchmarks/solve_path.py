"""The one solve path against an earlier revision: lone requests of every form and JSON Lines.

In-process, through `handle_payload` (parse, validate, solve, reply, dump) and the CLI's JSON
Lines loop, n = 2; this checkout and the baseline run in two subprocesses fed the same cases in
turns (`allocsvc_bench.side_by_side`). Cases: the diagonal, weight and full-matrix cost forms,
a commanded internal wrench, D asked for, a slack box limit (closed-form fast path), a
binding box and an exact friction cone (the bench's limit regimes), the diagonal and matrix
forms cross-checked (the service's default for a lone request), and 20 000
JSON Lines (figure: µs per line).

    python benchmarks/solve_path.py [--baseline REV] [--repeat 300] [--rounds 5] [--clock cpu]
    python benchmarks/solve_path.py --lone-rows   # only `allocsvc bench`'s lone-request rows
"""

from __future__ import annotations

import argparse
from typing import Any

import orjson

from allocsvc_bench import problems
from allocsvc_bench.side_by_side import compare, print_table

WORKER = r"""
import io
try:
    from allocsvc.cli.batch import run_lines
except ImportError:
    from allocsvc.cli.batch import _run_lines as run_lines
off = OperationContext(single=True, cross_check_single=False)
on = OperationContext(single=True, cross_check_single=True)
lines = [json.dumps(line).encode() for line in cases["JSON Lines, per line"]]
clock = CLOCK


def median_us(request, context):  # median of one solve request [µs] by `clock`, warmed up
    payload = json.dumps(request).encode()
    for _ in range(max(5, repeat // 10)):
        handle_payload("solve", payload, context)
    times = []
    for _ in range(repeat):
        start = clock()
        outcome = handle_payload("solve", payload, context)
        times.append(clock() - start)
    assert outcome.ok and b'"optimal"' in outcome.body, outcome.body[:300]
    times.sort()
    return times[len(times) // 2] * 1e6


for line in sys.stdin:
    name = line.strip()
    if name == "JSON Lines, per line":
        run_lines("solve", lines[:500], off, io.BytesIO())
        start = clock()
        run_lines("solve", lines, off, io.BytesIO())
        print(json.dumps((clock() - start) / len(lines) * 1e6), flush=True)
        continue
    context = on if cases[name]["cross_check"] else off
    print(json.dumps(median_us(cases[name]["request"], context)), flush=True)
"""
CLOCKS = {"wall": "time.perf_counter", "cpu": "time.thread_time"}
"""The worker's clock: wall time, or the thread's CPU time (on a loaded machine the time a
worker waits for a core is not its own: the CPU clock leaves it out)."""


def cases() -> dict[str, Any]:
    """The cases, built from the benchmark's seeded requests."""
    from allocsvc_bench.io_rows import LIMIT_REGIMES, lone_request_forms

    forms = lone_request_forms()
    out: dict[str, Any] = {name: {"request": r, "cross_check": False} for name, r in forms.items()}
    slack = problems.solve_request(2, seed=8, index=0)
    for arm in slack["arms"]:
        arm["limits"] = {"force_max": [1e4, 1e4, 1e4]}
    out["slack box"] = {"request": slack, "cross_check": False}
    for name in ("binding box", "exact friction cone"):  # the bench's regimes, diagonal costs
        limited = orjson.loads(orjson.dumps(forms["diagonal"]))
        for arm in limited["arms"]:
            arm["limits"] = LIMIT_REGIMES[name]
        out[name] = {"request": limited, "cross_check": False}
    out["diagonal, cross-check on"] = {"request": forms["diagonal"], "cross_check": True}
    out["matrix, cross-check on"] = {"request": forms["matrix"], "cross_check": True}
    out["JSON Lines, per line"] = [
        problems.solve_request(2, seed=4, index=i) for i in range(20_000)
    ]
    return out


def main(baseline: str, repeat: int, rounds: int, clock: str = "wall") -> None:
    """Print one row per case: this checkout, the baseline, and the ratio [µs]; then the
    cross-check's and the limits' extra time over the same request without them."""
    chosen = cases()
    worker = WORKER.replace("CLOCK", CLOCKS[clock], 1)
    figures = compare(worker, chosen, baseline, repeat, rounds)
    print_table(figures, "µs", list(chosen))
    extras = {
        f"{name}: extra over {plain}": (
            figures[name][0] - figures[plain][0],
            figures[name][1] - figures[plain][1],
        )
        for name, plain in EXTRAS
    }
    print_table(extras, "µs", list(extras))


EXTRAS = (
    ("diagonal, cross-check on", "diagonal"),
    ("matrix, cross-check on", "matrix"),
    ("slack box", "diagonal"),
    ("binding box", "diagonal"),
    ("exact friction cone", "diagonal"),
)
"""(case, the same request without its cross-check or limits): the extra time rows. The slack
box is a seeded request of its own, and so is compared with the diagonal form only roughly."""


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", default="641e428", help="git revision to compare with")
    parser.add_argument("--repeat", type=int, default=300)
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument(
        "--clock",
        choices=sorted(CLOCKS),
        default="wall",
        help="time each call by the wall clock or by the worker thread's CPU time",
    )
    parser.add_argument(
        "--lone-rows",
        action="store_true",
        help="print only the lone-request rows of `allocsvc bench` (this checkout, no baseline)",
    )
    arguments = parser.parse_args()
    if arguments.lone_rows:
        from allocsvc_bench.io_rows import lone_request_rows
        from allocsvc_bench.table import format_table

        print(format_table(lone_request_rows(quick=False)))
    else:
        main(arguments.baseline, arguments.repeat, arguments.rounds, arguments.clock)
