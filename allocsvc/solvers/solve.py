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
from numpy.typing import NDArray

from ..kernels.program_rows import power_of_two
from ..kernels.programs import kernel
from ..tolerances import certificate_tolerance
from . import get_solver
from .certificate import absent_parts, certify_arrays, certify_with_refit
from .quadratic_program import EqualityRows, QuadraticProgram
from .scaling import default_variable_scale, scale_program
from .solution import QPSolution

Array = NDArray[np.float64]
_EMPTY = np.zeros(0)  # zero-size: nothing writes it (not read-only: numba types those apart)

Runner = Callable[[QuadraticProgram], QPSolution]
"""Solves a (scaled) program: a registry backend's ``solve`` or a cached solver session's."""

EqualitySolver = Callable[[Array, Array, Array, Array], tuple[Array | None, Array | None, str]]
"""A backend's ``solve_equalities(P, q, A, b)``: x, the multipliers of A, and a status."""


def solve_program(
    program: QuadraticProgram | EqualityRows,
    solver: str,
    *,
    variable_scale: float | None = None,
    run: Runner | None = None,
) -> QPSolution:
    """Solve `program` with `solver` in scale-free units and certify the answer.

    Parameters
    ----------
    program
        The program in its own units; or the equality QP of a solved request as the request
        kernel's rows (`EqualityRows`: the cross-check's shape, built here).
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
    if isinstance(program, EqualityRows):
        fast = getattr(get_solver(solver), "solve_equalities", None)
        if run is None and fast is not None and variable_scale is not None and variable_scale > 0:
            return _solve_equality_rows(program, solver, variable_scale, fast, start)
        program = program.program()
    if run is None and _equalities_only(program):
        fast = getattr(get_solver(solver), "solve_equalities", None)
        if fast is not None:
            return _solve_equalities(program, solver, variable_scale, fast, start)
    try:
        scaled, scaling = scale_program(program, variable_scale)
        raw = (run or get_solver(solver).solve)(scaled)
    except Exception as exc:  # noqa: BLE001 — a backend's failure is a failed solve
        return QPSolution(solver, None, False, f"raised {type(exc).__name__}", _since(start))
    if not raw.found or raw.x is None:
        return replace(raw, x=None, found=False, duals=None)
    x_scaled = np.asarray(raw.x, dtype=float)
    if x_scaled.shape != (program.P.shape[0],):
        return QPSolution(solver, None, False, "malformed answer", raw.solve_time_s)
    # A non-finite x is not certifiable: the certificate fails it.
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
    return QPSolution(
        raw.solver,
        scaling.primal(x_scaled),
        True,
        raw.status,
        raw.solve_time_s,
        infeasible=raw.infeasible,
        certificate=certificate,
    )


def _equalities_only(program: QuadraticProgram) -> bool:
    return (
        program.A is not None
        and program.b is not None
        and program.G is None
        and program.lb is None
        and program.ub is None
        and not program.cones
    )


def _solve_equalities(
    program: QuadraticProgram,
    solver: str,
    variable_scale: float | None,
    solve_equalities: EqualitySolver,
    start: float,
) -> QPSolution:
    """The route of a program with equalities only (the cross-check, ``method: qp``): the same
    scaling and certificate as every program (`scaling`, `certificate`), straight from arrays.

    A backend that offers ``solve_equalities(P, q, A, b)`` (DAQP) takes such a program from the
    scaled arrays; no program, session or multiplier objects are built in between.
    """
    assert program.A is not None and program.b is not None  # _equalities_only
    s = (
        power_of_two(variable_scale)
        if variable_scale is not None and variable_scale > 0.0
        else default_variable_scale(program)
    )
    p = np.ascontiguousarray(program.P, dtype=float)
    q = np.ascontiguousarray(program.q, dtype=float)
    a = np.ascontiguousarray(program.A, dtype=float)
    b = np.ascontiguousarray(program.b, dtype=float)
    n, m = p.shape[0], a.shape[0]
    none, empty, _ = absent_parts(n)
    p_s, q_s, a_s, b_s = np.empty((n, n)), np.empty(n), np.empty((m, n)), np.empty(m)
    try:
        kernel("scale_program_arrays", variables=n)(
            p, q, a, b, none, empty, empty, empty, s, p_s, q_s, a_s, b_s, none, empty, empty, empty
        )
    except Exception as exc:  # noqa: BLE001 — a backend's failure is a failed solve
        return QPSolution(solver, None, False, f"raised {type(exc).__name__}", _since(start))
    return _equalities_scaled(p_s, q_s, a_s, b_s, s, solver, solve_equalities, start)


def _solve_equality_rows(
    rows: EqualityRows,
    solver: str,
    variable_scale: float,
    solve_equalities: EqualitySolver,
    start: float,
) -> QPSolution:
    """`_solve_equalities` for the equality QP still as the request kernel's rows: built and
    scaled in one compiled call (the same bits as building, then scaling), then solved and
    certified the same way."""
    s = power_of_two(variable_scale)
    n = rows.variables
    p, q, a = np.empty((n, n)), np.empty(n), np.empty((6, n))
    p_s, q_s, a_s, b_s = np.empty((n, n)), np.empty(n), np.empty((6, n)), np.empty(6)
    kernel("scaled_equality_program_of_rows", variables=n)(
        rows.arms, rows.arm_out, rows.first, rows.last, rows.has_internal, rows.required_wrench,
        s, p, q, a, p_s, q_s, a_s, b_s,
    )  # fmt: skip
    return _equalities_scaled(p_s, q_s, a_s, b_s, s, solver, solve_equalities, start)


def _equalities_scaled(
    p_s: Array,
    q_s: Array,
    a_s: Array,
    b_s: Array,
    s: float,
    solver: str,
    solve_equalities: EqualitySolver,
    start: float,
) -> QPSolution:
    """Solve the scaled equality program, certify the answer and map it back (x = s·x̃)."""
    n, m = p_s.shape[0], a_s.shape[0]
    try:
        x, y, status = solve_equalities(p_s, q_s, a_s, b_s)
    except Exception as exc:  # noqa: BLE001 — a backend's failure is a failed solve
        return QPSolution(solver, None, False, f"raised {type(exc).__name__}", _since(start))
    elapsed = _since(start)
    if x is None:
        return QPSolution(solver, None, False, status, elapsed)
    x = np.ascontiguousarray(x, dtype=float)
    if x.shape != (n,):
        return QPSolution(solver, None, False, "malformed answer", elapsed)
    certificate = certify_arrays(
        p_s, q_s, a_s, b_s, x, _EMPTY if y is None else y[:m], certificate_tolerance(solver)
    )
    if not certificate.ok:
        return QPSolution(
            solver,
            None,
            False,
            f"{status}, but {certificate.describe()}",
            elapsed,
            certificate=certificate,
        )
    return QPSolution(solver, x * s, True, status, elapsed, certificate=certificate)


def _since(start: float) -> float:
    return time.perf_counter() - start
