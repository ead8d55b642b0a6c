"""In-process rows: one problem, cached D·h, batched kernel vs numpy and cvxpy, memory, JIT."""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import tempfile
import time
import tracemalloc
from collections.abc import Callable

import numpy as np

from allocsvc.kernels import batched, fast

from . import baselines, problems
from .table import Row
from .timing import interleaved, percentile, samples

US = 1e6


def single_rows(quick: bool) -> list[Row]:
    """One problem (n = 2, diagonal costs) and the cached same-geometry path."""
    pos, com, h, cost = (a[0] for a in problems.columnar(1, 2, seed=1))  # type: ignore[index]
    assert cost is not None
    fast.warm_up()
    expected = baselines.single_numpy_19b(pos, com, h, cost)
    got = fast.solve_one(pos, com, h, cost)
    agree = float(np.max(np.abs(got - expected)) / np.max(np.abs(expected)))
    number, repeat = (2_000, 5) if quick else (20_000, 9)
    # The baseline is ≈ 30× slower: it gets 1/20 of the calls per round, rounds interleaved.
    fast_rounds, base_rounds = [], []
    for _ in range(repeat):
        start = time.perf_counter()
        for _ in range(number):
            fast.solve_one(pos, com, h, cost)
        fast_rounds.append((time.perf_counter() - start) / number)
        start = time.perf_counter()
        for _ in range(number // 20):
            baselines.single_numpy_19b(pos, com, h, cost)
        base_rounds.append((time.perf_counter() - start) / (number // 20))
    t_fast, t_base = statistics.median(fast_rounds), statistics.median(base_rounds)
    p99 = percentile(samples(lambda: fast.solve_one(pos, com, h, cost), number), 99)
    rows = [
        Row(
            "one problem in-process, n=2, diag costs (fast.solve_one)",
            t_fast * US,
            "µs",
            "numpy eq. 19b",
            t_base * US,
            t_base / t_fast,
            "≤ 5 µs and ≥ 4×",
            t_fast * US <= 5.0 and t_base / t_fast >= 4.0,
            f"median of {repeat} rounds; single-call p99 {p99 * US:.2f} µs; arrays in, φ out; "
            f"agrees with 19b to {agree:.1e} rel.; no cross-check (library call)",
        )
    ]
    cached = fast.CachedDistribution(pos, com, cost)
    d = cached.distribution
    out = np.empty((2, 6))
    t = interleaved(
        {
            "cached": lambda: cached.solve(h),
            "cached_out": lambda: cached.solve(h, out),
            "numpy": lambda: d @ h,
        },
        number,
        repeat,
    )
    rows.append(
        Row(
            "same geometry, new h (CachedDistribution.solve)",
            t["cached"] * US,
            "µs",
            "numpy D @ h",
            t["numpy"] * US,
            t["numpy"] / t["cached"],
            "≤ 2 µs",
            t["cached"] * US <= 2.0,
            f"into a preallocated out: {t['cached_out'] * US:.2f} µs; vs one full numpy 19b "
            f"solve {t_base / t['cached']:.0f}×",
        )
    )
    return rows


def _rate(fn: Callable[[], object], k: int, repeat: int) -> float:
    rounds = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        rounds.append(time.perf_counter() - start)
    return k / statistics.median(rounds)


def cvxpy_rate(n: int, count: int) -> float:
    """cvxpy problems/s over `count` solves of a parameterised problem (first solve excluded)."""
    problem, _phi, b, params = baselines.cvxpy_problem(n)
    w, hp = params  # type: ignore[misc]
    pos, com, h, cost = problems.columnar(count + 1, n, seed=5)
    assert cost is not None
    from allocsvc.core.grasp import grasp_matrix

    def solve(i: int) -> None:
        b.value = grasp_matrix(pos[i], com[i])  # type: ignore[attr-defined]
        w.value = np.sqrt(cost[i].reshape(-1))
        hp.value = h[i]
        problem.solve()  # type: ignore[attr-defined]

    solve(count)  # the first solve compiles the DPP problem
    start = time.perf_counter()
    for i in range(count):
        solve(i)
    return count / (time.perf_counter() - start)


def _batched_rates(
    n: int, k_fast: int, k_plain: int, repeat: int
) -> tuple[dict[str, float], float]:
    """Median M problems/s of the kernel, identity costs, plain numpy, numpy fallback."""
    pos, com, h, cost = problems.columnar(k_fast, n, seed=n)
    assert cost is not None
    out, res = batched.solve_batch(pos, com, h, cost)
    sub = slice(0, k_plain)
    small = (pos[sub], com[sub], h[sub], cost[sub])
    plain = baselines.batched_numpy_plain(*small)
    agree = float(np.max(np.abs(plain - out[sub])) / np.max(np.abs(plain)))
    calls: dict[str, tuple[Callable[[], object], int]] = {
        "kernel": (lambda: batched.solve_batch(pos, com, h, cost, out=out, residual=res), k_fast),
        "identity": (
            lambda: batched.solve_batch(pos, com, h, None, out=out, residual=res),
            k_fast,
        ),
        "plain": (lambda: baselines.batched_numpy_plain(*small), k_plain),
        "numpy": (lambda: batched.solve_batch_numpy(*small), k_plain),
    }
    rates: dict[str, list[float]] = {name: [] for name in calls}
    for _ in range(repeat):  # interleaved rounds: load from other processes hits all alike
        for name, (fn, k) in calls.items():
            rates[name].append(_rate(fn, k, 1))
    return {name: statistics.median(v) / 1e6 for name, v in rates.items()}, agree


def batched_rows(quick: bool, say: Callable[[str], None]) -> list[Row]:
    """Batched closed form at n = 2 and n = 4 against plain numpy and a cvxpy loop."""
    rows: list[Row] = []
    k_fast = 200_000 if quick else 2_000_000
    k_plain = 20_000 if quick else 200_000
    repeat = 3 if quick else 7
    cvx_count = 3 if quick else 20
    batched.warm_up()
    threads = 0
    if batched.HAVE_NUMBA:
        import numba

        threads = numba.get_num_threads()
    for n, target in ((2, 20.0), (4, 8.0)):
        say(f"batched n={n}")
        med, agree = _batched_rates(n, k_fast, k_plain, repeat)
        cvx = cvxpy_rate(n, cvx_count) / 1e6
        ratio = med["kernel"] / med["plain"]
        tech = f"numba, {threads} threads" if batched.HAVE_NUMBA else "numpy fallback (no numba)"
        rows.append(
            Row(
                f"batched closed form n={n}, diag costs (K={k_fast:,})",
                med["kernel"],
                "M/s",
                "plain batched numpy",
                med["plain"],
                ratio,
                f"≥ {target:g} M/s and ≥ 20×",
                med["kernel"] >= target and ratio >= 20,
                f"{tech}; solve phase only (JIT warm-up excluded, see the JIT rows); median of "
                f"{repeat}; plain numpy on K={k_plain:,}; agree to {agree:.1e} rel.",
            )
        )
        rows.append(
            Row(
                f"batched closed form n={n} vs a cvxpy loop",
                med["kernel"],
                "M/s",
                "cvxpy (DPP) loop",
                cvx,
                med["kernel"] / cvx,
                "≥ 10⁴×",
                med["kernel"] / cvx >= 1e4,
                f"cvxpy timed on {cvx_count} problems ({1 / (cvx * 1e6) * 1e3:.2f} ms each) and "
                "extrapolated; a parameterised problem, so no re-canonicalisation per solve",
            )
        )
        rows.append(
            Row(
                f"batched n={n}, identity costs (cost_diagonal omitted)",
                med["identity"],
                "M/s",
                "plain batched numpy",
                med["plain"],
                med["identity"] / med["plain"],
                note="informational",
            )
        )
        rows.append(
            Row(
                f"pure-numpy fallback n={n} (Schur, struct-of-arrays, chunked)",
                med["numpy"],
                "M/s",
                "plain batched numpy",
                med["plain"],
                med["numpy"] / med["plain"],
                note="the code path without numba (ALLOCSVC_NO_NUMBA=1); agrees to 1e-12 rel.",
            )
        )
    rows.extend(memory_rows(quick))
    return rows


def _peak_extra(fn: Callable[[], object]) -> int:
    tracemalloc.start()
    tracemalloc.reset_peak()
    base = tracemalloc.get_traced_memory()[0]
    fn()
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return peak - base


def memory_rows(quick: bool) -> list[Row]:
    """Peak memory allocated by a batched solve (outputs included) against the input size."""
    k = 100_000 if quick else 1_000_000
    pos, com, h, cost = problems.columnar(k, 2, seed=9)
    assert cost is not None
    input_bytes = pos.nbytes + com.nbytes + h.nbytes + cost.nbytes
    rows = []
    for name, fn in (
        ("kernel", lambda: batched.solve_batch(pos, com, h, cost)),
        ("numpy fallback", lambda: batched.solve_batch_numpy(pos, com, h, cost)),
    ):
        ratio = _peak_extra(fn) / input_bytes
        rows.append(
            Row(
                f"peak extra memory, {name}, n=2 (K={k:,})",
                ratio,
                "× input",
                target="≤ 2× input",
                met=ratio <= 2.0,
                note="tracemalloc peak of numpy allocations during the call, outputs (φ, "
                "residual) included; the kernel allocates nothing else",
            )
        )
    return rows


_JIT_SCRIPT = (
    "import sys, time; t = time.perf_counter(); import numba; t1 = time.perf_counter(); "
    "from allocsvc.kernels import batched, fast; "
    "w = fast.warm_up() + (0.0 if sys.argv[1] == 'quick' else batched.warm_up()); "
    "print(t1 - t, w)"
)
"""Prints `import numba`'s seconds and the kernels' warm-up seconds ('quick': `fast`'s only)."""


def jit_rows(quick: bool) -> list[Row]:
    """numba's compile time on a cold cache and its load time from a warm one (subprocesses).

    ``quick`` compiles the single-problem kernels (`kernels.fast`) only, a quarter of the
    whole compile: it proves the row works without paying for every signature.
    """
    if not batched.HAVE_NUMBA:
        return [Row("numba JIT", 0.0, "s", note="numba not installed: numpy fallback in use")]
    scope = "quick" if quick else "all"
    figures = []
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        for _ in range(2):
            done = subprocess.run(
                [sys.executable, "-c", _JIT_SCRIPT, scope],
                env=env,
                capture_output=True,
                text=True,
                check=True,
            )
            figures.append([float(v) for v in done.stdout.split()])
    (imp, cold), (_, warm) = figures
    only = "--quick: the single-problem kernels only"
    return [
        Row(
            f"numba JIT compile, cold cache ({only if quick else 'every kernel signature'})",
            cold,
            "s",
            note="once per machine and allocsvc version (cache=True); excluded from the "
            "throughput rows, included in the first CLI run",
        ),
        Row(
            f"numba kernels loaded from the cache (warm start{f'; {only}' if quick else ''})",
            warm,
            "s",
            note=f"paid by every new process that solves (the CLI rows include it); "
            f"`import numba` itself: {imp:.2f} s",
        ),
    ]


def rows(quick: bool, say: Callable[[str], None]) -> list[Row]:
    """All in-process rows."""
    say("single problem")
    out = single_rows(quick)
    out.extend(batched_rows(quick, say))
    say("JIT")
    out.extend(jit_rows(quick))
    return out
