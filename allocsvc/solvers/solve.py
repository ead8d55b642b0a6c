"""The one way a program reaches a solver: scaled, solved, certified, mapped back.

Every caller — the closed form's cross-check, ``method: qp``, the limits path with its stream
cache sessions, both least-squares stages — goes through `solve_program`; no backend is called
on a program in its own units, and no answer leaves without its optimality certificate.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import replace

import numpy as np

from ..tolerances import certificate_tolerance
from . import get_solver
from .certificate import certify_with_refit
from .quadratic_program import QuadraticProgram
from .scaling import scale_program
from .solution import QPSolution

Runner = Callable[[QuadraticProgram], QPSolution]
"""Solves a (scaled) program: a registry backend's ``solve`` or a cached solver session's."""


def solve_program(
    program: QuadraticProgram,
    solver: str,
    *,
    variable_scale: float | None = None,
    run: Runner | None = None,
) -> QPSolution:
    """Solve `program` with `solver` in scale-free units and certify the answer.

    Parameters
    ----------
    program
        The program in its own units.
    solver
        Registry name of the backend (names the tolerance and, without `run`, the backend).
    variable_scale
        The expected magnitude of the answer [units of x], e.g. max|h| for an allocation; None
        derives one from the program (see `scaling.default_variable_scale`).
    run
        What solves the scaled program; default the registry backend's ``solve``. The stream
        cache passes its session here (sessions are set up on scaled programs).

    Returns
    -------
    QPSolution
        ``found`` only for a finite answer of the right shape whose certificate holds; x in the
        program's own units. Never raises for a backend's fault: an exception, a malformed or
        an uncertified answer is a solution with ``found=False`` and a status that says why.
    """
    start = time.perf_counter()
    try:
        scaled, scaling = scale_program(program, variable_scale)
        raw = (run or get_solver(solver).solve)(scaled)
    except Exception as exc:  # noqa: BLE001 — a backend's failure is a failed solve
        return QPSolution(solver, None, False, f"raised {type(exc).__name__}", _since(start))
    if not raw.found or raw.x is None:
        return replace(raw, x=None, found=False, duals=None)
    x_scaled = np.asarray(raw.x, dtype=float)
    if x_scaled.shape != (program.P.shape[0],) or not np.all(np.isfinite(x_scaled)):
        return QPSolution(solver, None, False, "malformed answer", raw.solve_time_s)
    certificate = certify_with_refit(scaled, x_scaled, raw.duals, certificate_tolerance(solver))
    if not certificate.ok:
        return QPSolution(
            solver,
            None,
            False,
            f"{raw.status}, but {certificate.describe()}",
            raw.solve_time_s,
            certificate=certificate,
        )
    return replace(raw, x=scaling.primal(x_scaled), duals=None, certificate=certificate)


def _since(start: float) -> float:
    return time.perf_counter() - start
