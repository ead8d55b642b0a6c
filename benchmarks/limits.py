"""How fast are limited problems solved? Each fast solver against cvxpy, and the stream cache.

Problems: the seeded random families of tests/limits/problems.py where the limits bind —
``box`` (grapple-frame force boxes), ``pyramid`` (inscribed 4-facet friction pyramids),
``cone`` (exact friction cones) — at n = 2, 4 and 8 arms.

Table 1, per solve: each backend's ``solve`` on the same program (interface and solver, no
allocsvc checks), median over the repetitions, and cvxpy's time on it divided by the solver's.

Table 2, per request through ``allocate_with_limits`` (fast-path test, solve, verification,
active limits): a cold cache (every request prepares D, the rows and a solver afresh) against a
warm one (a stream: same geometry, costs and limits, a new h each time), and the gain.

    python benchmarks/limits.py [--repeat 200] [--cvxpy-repeat 10] [--sizes 2,4,8] [--rounds 3]
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import replace
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from allocsvc.allocation import SolveOptions  # noqa: E402
from allocsvc.allocation.limits import StreamCache, allocate_with_limits  # noqa: E402
from allocsvc.allocation.limits.formulation import linear_cost, with_request  # noqa: E402
from allocsvc.allocation.limits.stream_cache import prepare  # noqa: E402
from allocsvc.core.problem import AllocationProblem  # noqa: E402
from allocsvc.solvers import SOLVERS  # noqa: E402
from tests.limits.problems import random_limited_problem  # noqa: E402

FAMILIES = {"box": "force_box_grapple", "pyramid": "pyramid", "cone": "cone"}
FAST_SOLVERS = {
    "box": ("daqp", "quadprog", "piqp", "proxqp", "clarabel_socp"),
    "pyramid": ("daqp", "quadprog", "piqp", "proxqp", "clarabel_socp"),
    "cone": ("clarabel_socp",),
}


def problem_for(family: str, n_arms: int, seed: int = 0) -> AllocationProblem:
    """The benchmark problem of a family (pyramids fixed to 4 facets)."""
    problem, _ = random_limited_problem(np.random.default_rng(seed), n_arms, FAMILIES[family])
    if family == "pyramid":
        limits = tuple(
            None
            if lim is None or lim.friction is None
            else replace(lim, friction=replace(lim.friction, facets=4))
            for lim in problem.limits or ()
        )
        problem = replace(problem, limits=limits)
    return problem


ROUNDS = 3
"""Each figure is the smallest of this many medians: on a shared machine, load from elsewhere
only ever adds time, so the least-disturbed round is the best estimate."""


def median_seconds(run: Callable[[Any], object], arguments: Sequence[Any]) -> float:
    """Median wall time of run(a) over the arguments, best of `ROUNDS`, after a warm-up [s]."""
    run(arguments[0])
    medians = []
    for _ in range(ROUNDS):
        times = []
        for argument in arguments:
            start = time.perf_counter()
            run(argument)
            times.append(time.perf_counter() - start)
        medians.append(statistics.median(times))
    return min(medians)


def solver_rows(sizes: list[int], repeat: int, cvxpy_repeat: int) -> list[tuple[object, ...]]:
    """Table 1: (family, n, solver, µs, cvxpy µs, ratio)."""
    rows = []
    for family in FAMILIES:
        for n in sizes:
            problem = problem_for(family, n)
            prepared = prepare(problem)
            program = with_request(
                prepared.template,
                problem.required_wrench,
                linear_cost(prepared.cost, problem.internal_wrench),
            )
            reference = median_seconds(SOLVERS["cvxpy"].solve, [program] * cvxpy_repeat)
            for name in FAST_SOLVERS[family]:
                if name not in SOLVERS:
                    continue
                backend = SOLVERS[name]
                if not backend.solve(program).found:
                    rows.append((family, n, name, float("nan"), reference * 1e6, float("nan")))
                    continue
                seconds = median_seconds(backend.solve, [program] * repeat)
                rows.append((family, n, name, seconds * 1e6, reference * 1e6, reference / seconds))
    return rows


def stream_rows(sizes: list[int], repeat: int) -> list[tuple[object, ...]]:
    """Table 2: (family, n, method, cold µs, warm µs, gain) through allocate_with_limits."""
    rows = []
    options = SolveOptions()
    for family in (*FAMILIES, "fast path"):
        for n in sizes:
            problem = problem_for("cone" if family == "fast path" else family, n)
            if family == "fast path":
                # Limits the closed form satisfies: the answer is D h, no solver.
                limits = tuple(
                    None if lim is None else replace(lim, friction=None, force_norm_max=1e6)
                    for lim in problem.limits or ()
                )
                problem = replace(problem, limits=limits)
            factors = np.random.default_rng(n).uniform(0.95, 1.05, repeat)
            requests = [
                replace(problem, required_wrench=problem.required_wrench * f) for f in factors
            ]
            warm_cache = StreamCache()
            method = allocate_with_limits(requests[0], options, cache=warm_cache).method
            cold = median_seconds(
                partial(allocate_with_limits, options=options, cache=StreamCache(capacity=0)),
                requests,
            )
            warm = median_seconds(
                partial(allocate_with_limits, options=options, cache=warm_cache), requests
            )
            rows.append((family, n, method, cold * 1e6, warm * 1e6, cold / warm))
    return rows


def print_table(header: tuple[str, ...], rows: list[tuple[object, ...]]) -> None:
    """A Markdown table (pipes), numbers to 3 significant figures."""

    def cell(value: object) -> str:
        if isinstance(value, float):
            if math.isnan(value):
                return "—"
            return f"{value:.3g}" if value < 1000 else f"{value:.0f}"
        return str(value)

    print("| " + " | ".join(header) + " |")
    print("|" + "|".join("---" for _ in header) + "|")
    for row in rows:
        print("| " + " | ".join(cell(v) for v in row) + " |")


def main(sizes: list[int], repeat: int, cvxpy_repeat: int, rounds: int = ROUNDS) -> None:
    """Measure and print both tables."""
    global ROUNDS  # noqa: PLW0603 — a run-wide setting, read by median_seconds
    ROUNDS = rounds
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(
        f"# limits benchmark: repeat {repeat}, cvxpy repeat {cvxpy_repeat}, best of {rounds} "
        f"rounds, load average {load:.2f}, {os.cpu_count()} CPUs"
    )
    print()
    print_table(
        ("problem", "n", "solver", "solve [µs]", "cvxpy [µs]", "cvxpy / solver"),
        solver_rows(sizes, repeat, cvxpy_repeat),
    )
    print()
    print_table(
        ("problem", "n", "method", "cold cache [µs]", "stream, warm cache [µs]", "gain"),
        stream_rows(sizes, repeat),
    )


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=200, help="repetitions per fast solver")
    parser.add_argument("--cvxpy-repeat", type=int, default=10, help="repetitions for cvxpy")
    parser.add_argument("--sizes", default="2,4,8", help="numbers of arms, comma-separated")
    parser.add_argument("--rounds", type=int, default=ROUNDS, help="best of this many medians")
    arguments = parser.parse_args()
    main(
        [int(s) for s in arguments.sizes.split(",")],
        arguments.repeat,
        arguments.cvxpy_repeat,
        arguments.rounds,
    )
