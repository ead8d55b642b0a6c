"""``--plot FILE.png``: time per problem vs the number of arms n, closed forms and QP solvers."""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from allocsvc.core.grasp import grasp_blocks
from allocsvc.core.problem import AllocationProblem
from allocsvc.kernels import batched, fast

from . import baselines, problems
from .timing import per_call

ARM_COUNTS = (1, 2, 3, 4, 6, 8)
QP_SOLVERS = ("daqp", "quadprog", "clarabel", "osqp")


def _times_for(n: int, number: int, solvers: Any, equality_qp: Any) -> dict[str, float]:
    pos, com, h, cost = problems.columnar(100_000, n, seed=11)
    assert cost is not None
    p, c, hh, cc = pos[0], com[0], h[0], cost[0]
    out = {"fast.solve_one": per_call(lambda: fast.solve_one(p, c, hh, cc), number * 10, 3)}
    batched.solve_batch(pos, com, h, cost)
    start = time.perf_counter()
    batched.solve_batch(pos, com, h, cost)
    out["batched kernel (per problem)"] = (time.perf_counter() - start) / len(pos)
    out["numpy eq. 19b"] = per_call(lambda: baselines.single_numpy_19b(p, c, hh, cc), number, 3)
    blocks = np.zeros((n, 6, 6))
    blocks[:, np.arange(6), np.arange(6)] = cc
    problem = AllocationProblem(grasp_blocks(p, c), blocks, hh, tuple(f"a{i}" for i in range(n)))
    program = equality_qp(problem)
    for name in QP_SOLVERS:
        backend = solvers.get(name)
        if backend is None:
            out[f"{name} (QP)"] = float("nan")
            continue

        def solve(backend: Any = backend) -> object:
            return backend.solve(program)

        out[f"{name} (QP)"] = per_call(solve, max(3, number // 10), 3)
    from .core_rows import cvxpy_rate

    out["cvxpy (DPP)"] = 1.0 / cvxpy_rate(n, 3 if number < 100 else 10)
    return out


def solver_times(quick: bool = False) -> dict[str, list[float]]:
    """Seconds per problem for each method and each n in `ARM_COUNTS` (NaN: not available)."""
    from allocsvc.solvers import SOLVERS, equality_qp

    number = 20 if quick else 200
    series: dict[str, list[float]] = {}

    for n in ARM_COUNTS:
        for name, value in _times_for(n, number, SOLVERS, equality_qp).items():
            series.setdefault(name, []).append(value)
    return series


def plot_solver_times(path: str, quick: bool = False) -> None:
    """Draw `solver_times` on a log scale into the PNG `path` (matplotlib, Agg, no display)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    series = solver_times(quick)
    figure = Figure(figsize=(7.5, 4.8))
    FigureCanvasAgg(figure)
    axes = figure.add_subplot()
    for name, values in series.items():
        axes.plot(ARM_COUNTS, np.asarray(values) * 1e6, marker="o", label=name)
    axes.set_yscale("log")
    axes.set_xlabel("arms n")
    axes.set_ylabel("time per problem [µs]")
    axes.set_title("allocsvc: closed forms vs QP solvers (n = 1 … 8 arms, diagonal costs)")
    axes.grid(True, which="both", alpha=0.3)
    axes.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.0, 1.0))
    figure.tight_layout()
    figure.savefig(path, dpi=120)
