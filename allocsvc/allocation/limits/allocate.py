"""Allocation with limits: fast path, exact solver, verification, infeasibility, cross-check.

The order of things (docs/design.md §2 "Limits"):

1. The closed form φ* = D h (+ squeeze) — if it satisfies every limit it is the constrained
   optimum (it minimises the cost over the larger set B φ = h), so it is returned as
   ``closed_form`` without a solver call.
2. Otherwise the fastest exact solver for the program (QP for linear limits, SOCP for cones),
   or the one the request names. Its answer is checked here — limits and B φ = h — before it is
   believed; a residual above round-off is first polished by φ ← φ + D(h − Bφ), the C-metric
   projection onto B φ = h.
3. A failed or rejected answer triggers the closest-wrench problem (min ‖Bφ − h‖ over the
   limits), which certifies infeasibility independently of the solver that failed. Feasible:
   the remaining solvers of the chain are tried (not when the request named one: then it is
   ``solver_failed``). Infeasible: status ``infeasible``, and with ``on_infeasible:
   least_squares`` the cheapest φ reaching the closest wrench plus ``unallocated_wrench``.

Decision on the least-squares status: it stays ``infeasible`` (B φ = h does not hold, so calling
it optimal would mislead a client that checks status only); the reply then carries the wrenches
and ``unallocated_wrench`` = h − Bφ, and ``strict`` still turns it into an error.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from ...core.distribution import Diagnostic, accuracy_diagnostics, finite_cost
from ...core.problem import AllocationProblem
from ...errors import InvalidRequest, SolverFailed
from ...solvers.cross_check import CrossCheck
from ...solvers.quadratic_program import QuadraticProgram
from ...solvers.scaling import variable_scale_at
from ...solvers.solve import solve_program
from ...tolerances import (
    ACTIVE_TOLERANCE,
    POLISH_THRESHOLD,
    REMAINDER_CROSS_CHECK_TOLERANCE,
    limits_cross_check_tolerance,
)
from ..types import Allocation, SolveOptions
from .formulation import linear_cost, with_request
from .least_squares import ClosestWrench, closest_wrench, stage1_solvers
from .row_program import RowAnswer, answer_from_problem, rows_route_allowed
from .solver_choice import conic_chain, cross_check_solver, solve_safely, solver_chain
from .stream_cache import STREAM_CACHE, PreparedProblem, StreamCache
from .verification import check_answer, fast_path, scale_of

Array = NDArray[np.float64]


def allocate_with_limits(
    problem: AllocationProblem,
    options: SolveOptions | None = None,
    cache: StreamCache | None = None,
    checkpoint: Callable[[str], None] | None = None,
    rows_first: bool = True,
) -> Allocation:
    """Solve one allocation problem whose arms carry limits.

    Parameters
    ----------
    problem
        B_i, C_i, h, optional φ_int, and per-arm `ArmLimits` (None for an arm without).
    options
        method (``auto``: fast path then solver; ``qp``: always the solver; ``closed_form`` is
        refused), solver, cross_check, cross_check_solver, on_infeasible.
    cache
        The stream cache; default the process-wide `STREAM_CACHE`.
    checkpoint
        Called with a stage's name before each solver stage (the codec's deadline check,
        which raises `SolverFailed` once the request's time is up).
    rows_first
        Try the rows route first (`row_program`) where it applies; False when the caller has
        already run it on the same rows (the codec, for a request it did not settle).

    Returns
    -------
    Allocation
        status ``optimal`` (φ satisfies the limits and B φ = h), ``infeasible`` (none does;
        wrenches None, or the least-squares φ with `unallocated_wrench`), or
        ``cross_check_failed``; `active_limits` per arm.

    Raises
    ------
    InvalidRequest
        method closed_form, or a solver that cannot take the problem (path /options/solver).
    SolverFailed
        The problem is feasible but no solver produced an answer that passes the checks.
    """
    options = options or SolveOptions()
    if options.method == "closed_form":
        raise InvalidRequest(
            "method closed_form cannot honour limits; use auto (closed form when it satisfies "
            "them, else a solver) or qp",
            "/options/method",
        )
    prepared = (cache if cache is not None else STREAM_CACHE).get(problem)
    needs_cones = prepared.needs_cones
    chain = solver_chain(needs_cones, options.solver)
    h = np.asarray(problem.required_wrench, dtype=float)
    constraints = prepared.constraints
    diagnostics: list[Diagnostic] = []

    phi: Array | None = None
    slacks: Array | None = None
    method = "closed_form"
    closed = prepared.closed_form(h, problem.internal_wrench).reshape(-1)
    # The size of the unconstrained optimum: the unit of the tolerances, and (through the cost
    # there) the unit the solvers' programs are scaled to.
    unit = scale_of(h, closed)
    if options.method == "auto":
        standing = fast_path(constraints, closed, h)
        if standing is not None:
            phi, slacks = closed, standing.slacks
            if not options.cross_check:  # the fast path: no program is needed
                return _optimal(problem, prepared, h, phi, slacks, method, diagnostics, options)
        elif rows_first and _rows_first(options, needs_cones):
            # A linear QP: first solved, certified and checked from its rows in one compiled
            # call, the stage the codec's requests take (`row_program`); what that does not
            # settle goes on below.
            answer = answer_from_problem(
                constraints, problem.grasp_blocks, prepared.cost_blocks,
                problem.internal_wrench, h, closed,
            )  # fmt: skip
            if answer is not None:
                return _from_rows(problem, prepared, h, answer, options)
    q = linear_cost(prepared.cost, problem.internal_wrench)
    program = with_request(prepared.template, h, q)
    # With h = 0 and no squeeze the closed form is 0 and tells no size: then the limits do
    # (normal_min), and `solve_program` derives the scale from the program's data.
    solver_unit = variable_scale_at(program, closed) or (
        unit if np.abs(h).max() > 0.0 or np.abs(closed).max() > 0.0 else None
    )

    closest: ClosestWrench | None = None
    failures: list[str] = []
    check = checkpoint or _no_checkpoint
    if phi is None:
        check("before the first solver of the limits")
        phi, method = _first_good(prepared, program, h, solver_unit, chain[:1], failures)
    if phi is None:
        check("before certifying infeasibility")
        # A solver that claimed success with a bad answer does not certify anything either.
        stage1 = stage1_solvers(prepared, conic_chain())
        independent = [
            s for s in stage1 if not any(f.startswith(s + ": claimed") for f in failures)
        ]
        closest = closest_wrench(prepared, h, q, independent or stage1, chain, solver_unit)
        if closest.feasible(h):
            if options.solver is not None:
                raise SolverFailed(
                    f"solver {options.solver!r} found no answer that satisfies the limits and "
                    f"B phi = h, although one exists ({'; '.join(failures)})"
                )
            check("before the fallback solvers")
            phi, method = _first_good(prepared, program, h, solver_unit, chain[1:], failures)
            # Stage 2's φ minimised the cost (within its band) and was certified: it may stand
            # in. Stage 1's alone only reaches h — feasible, not optimal — so it may not.
            if phi is None and closest.cheapest and closest.phi is not None:
                if check_answer(constraints, prepared.grasp, h, closest.phi).ok:
                    phi, method = closest.phi, closest.phi_solver or chain[0]
            if phi is None:
                raise SolverFailed(
                    "no solver found an answer that satisfies the limits and B phi = h "
                    f"({'; '.join(failures + list(closest.attempts))})"
                )
            diagnostics.append(
                Diagnostic(
                    "solver_fallback",
                    f"answered by {method} after: {'; '.join(failures)}",
                )
            )

    if phi is not None:
        allocation = _optimal(problem, prepared, h, phi, slacks, method, diagnostics, options)
        if options.cross_check:
            check("before the cross-check")
            allocation = _cross_check_optimal(
                allocation, program, h, solver_unit, needs_cones, options
            )
        return allocation
    assert closest is not None
    allocation = _infeasible(problem, prepared, h, closest, chain, diagnostics, options)
    if options.cross_check and closest.remainder is not None:
        check("before the cross-check")
        allocation = _cross_check_infeasible(allocation, prepared, h, q, closest)
    return allocation


def _no_checkpoint(stage: str) -> None:
    """No time budget: every stage may run."""


def _rows_first(options: SolveOptions, needs_cones: bool) -> bool:
    """True if a problem whose closed form breaks a limit is first solved from its rows: linear
    limits, and the rows route's own rule (`rows_route_allowed`)."""
    return not needs_cones and rows_route_allowed(options)


def _from_rows(
    problem: AllocationProblem,
    prepared: PreparedProblem,
    h: Array,
    answer: RowAnswer,
    options: SolveOptions,
) -> Allocation:
    """The `Allocation` of a problem settled from its rows (DAQP's certified answer)."""
    return Allocation(
        status="optimal",
        method="daqp",
        wrenches=answer.phi.reshape(-1, 6).copy(),
        required_wrench=problem.required_wrench,
        cost=finite_cost(answer.cost),
        residual=answer.residual,
        distribution=prepared.distribution_blocks.reshape(-1, 6)
        if options.return_distribution
        else None,
        diagnostics=accuracy_diagnostics(answer.residual, h, prepared.condition_number),
        active_limits=answer.active,
    )


def _first_good(
    prepared: PreparedProblem,
    program: QuadraticProgram,
    h: Array,
    unit: float | None,
    solvers: list[str],
    failures: list[str],
) -> tuple[Array | None, str]:
    """The first solver's answer that passes the checks (polished if need be), and its name.

    `unit` is the variable scale the program is solved in [N or N m] (`solve_program`).
    """
    for name in solvers:
        solution = solve_safely(prepared, "allocation", name, program, unit)
        if solution.x is None:
            failures.append(f"{name}: {solution.status}")
            continue
        candidate = _polished(prepared, h, solution.x)
        check = check_answer(prepared.constraints, prepared.grasp, h, candidate)
        if not check.ok and candidate is not solution.x:
            raw = check_answer(prepared.constraints, prepared.grasp, h, solution.x)
            if raw.ok:
                candidate, check = solution.x, raw
        if check.ok:
            return candidate, name
        failures.append(f"{name}: claimed {solution.status} but {check.describe()}")
    return None, ""


def _polished(prepared: PreparedProblem, h: Array, x: Array) -> Array:
    """x + D(h − Bx) when x misses B x = h by more than round-off (moves x by ≤ ‖D‖·residual)."""
    gap = h - prepared.grasp @ x
    if float(np.max(np.abs(gap))) <= POLISH_THRESHOLD * scale_of(h, x):
        return x
    return x + (prepared.distribution_blocks @ gap).reshape(-1)


def _optimal(
    problem: AllocationProblem,
    prepared: PreparedProblem,
    h: Array,
    phi: Array,
    slacks: Array | None,
    method: str,
    diagnostics: list[Diagnostic],
    options: SolveOptions,
) -> Allocation:
    residual = float(np.abs(prepared.grasp @ phi - h).max())
    constraints = prepared.constraints
    if slacks is None:
        slacks = constraints.all_slacks(phi)
    active = constraints.active_of(slacks, ACTIVE_TOLERANCE * scale_of(h, phi))
    return Allocation(
        status="optimal",
        method=method,
        wrenches=phi.reshape(-1, 6).copy(),
        required_wrench=problem.required_wrench,
        cost=finite_cost(float(phi @ prepared.cost @ phi)),
        residual=residual,
        distribution=prepared.distribution_blocks.reshape(-1, 6)
        if options.return_distribution
        else None,
        diagnostics=tuple(diagnostics)
        + accuracy_diagnostics(residual, h, prepared.condition_number),
        active_limits=active,
    )


def _infeasible(
    problem: AllocationProblem,
    prepared: PreparedProblem,
    h: Array,
    closest: ClosestWrench,
    chain: list[str],
    diagnostics: list[Diagnostic],
    options: SolveOptions,
) -> Allocation:
    names = problem.arm_names
    if closest.remainder is None or closest.phi is None:
        why = (
            "the limits alone admit no wrench (e.g. a bound that contradicts normal_min)"
            if closest.limits_empty
            else "no solver could solve the closest-wrench problem: " + "; ".join(closest.attempts)
        )
        diagnostics.append(Diagnostic("infeasible", f"no phi satisfies B phi = h: {why}"))
        if not closest.limits_empty:
            raise SolverFailed(f"infeasibility could not be established: {why}")
        return _infeasible_without_wrenches(problem, chain[0], diagnostics)
    phi = closest.phi
    active = prepared.constraints.active(phi, ACTIVE_TOLERANCE * scale_of(h, phi))
    binding = ", ".join(
        f"{name}: {'/'.join(limits)}" for name, limits in zip(names, active, strict=True) if limits
    )
    diagnostics.append(
        Diagnostic(
            "infeasible",
            "no phi satisfies B phi = h within the limits; the closest achievable net wrench "
            f"misses h by {math.hypot(*closest.remainder):.6g} (2-norm, N and N m)"
            + (f"; binding there: {binding}" if binding else ""),
        )
    )
    if not closest.cheapest:
        diagnostics.append(
            Diagnostic(
                "least_squares_cost_not_minimised",
                "the closest wrench was found but minimising the cost at it failed: "
                + "; ".join(closest.attempts),
            )
        )
    least_squares = options.on_infeasible == "least_squares"
    if not least_squares:
        return _infeasible_without_wrenches(problem, closest.solver or chain[0], diagnostics)
    return Allocation(
        status="infeasible",
        method=closest.phi_solver or chain[0],
        wrenches=phi.reshape(-1, 6).copy(),
        required_wrench=problem.required_wrench,
        cost=finite_cost(float(phi @ prepared.cost @ phi)),
        residual=float(np.max(np.abs(closest.remainder))),
        diagnostics=tuple(diagnostics),
        active_limits=active,
        unallocated_wrench=closest.remainder.copy(),
    )


def _with_check(allocation: Allocation, check: CrossCheck) -> Allocation:
    from dataclasses import replace

    status = allocation.status if check.agrees else "cross_check_failed"
    return replace(allocation, cross_check=check, status=status)


def _cross_check_optimal(
    allocation: Allocation,
    program: QuadraticProgram,
    h: Array,
    solver_unit: float | None,
    needs_cones: bool,
    options: SolveOptions,
) -> Allocation:
    """Re-solve the same program with a second solver (uncached: independent) and compare φ."""
    assert allocation.wrenches is not None
    phi = allocation.wrenches.reshape(-1)
    name = cross_check_solver(needs_cones, allocation.method, options.cross_check_solver)
    # Uncached: an independent re-solve (scaled and certified like every solve).
    solution = solve_program(program, name, variable_scale=solver_unit)
    tolerance = _tolerance(allocation.method, name) * scale_of(h, phi)
    if solution.x is None:
        return _with_check(allocation, CrossCheck(name, float("nan"), tolerance, False))
    diff = float(np.max(np.abs(solution.x - phi)))
    return _with_check(allocation, CrossCheck(name, diff, tolerance, diff <= tolerance))


def _cross_check_infeasible(
    allocation: Allocation, prepared: PreparedProblem, h: Array, q: Array, closest: ClosestWrench
) -> Allocation:
    """Compare the unallocated remainder h − Bφ (unique) with a second conic solver's."""
    assert closest.remainder is not None
    others = [s for s in stage1_solvers(prepared, conic_chain()) if s != closest.solver]
    if not others:
        return allocation
    name = others[0]
    check = closest_wrench(prepared, h, q, [name], [])
    tolerance = REMAINDER_CROSS_CHECK_TOLERANCE * scale_of(h)
    if check.remainder is None:
        return _with_check(allocation, CrossCheck(name, float("nan"), tolerance, False))
    diff = float(np.max(np.abs(check.remainder - closest.remainder)))
    return _with_check(allocation, CrossCheck(name, diff, tolerance, diff <= tolerance))


def _tolerance(primary: str, check: str) -> float:
    """The looser of the two solvers' tolerances (the closed form is exact: it adds none)."""
    tolerances = [limits_cross_check_tolerance(check)]
    if primary != "closed_form":
        tolerances.append(limits_cross_check_tolerance(primary))
    return max(tolerances)


def _infeasible_without_wrenches(
    problem: AllocationProblem, method: str, diagnostics: list[Diagnostic]
) -> Allocation:
    """Status ``infeasible`` with no wrenches (``on_infeasible: report``)."""
    return Allocation(
        status="infeasible",
        method=method,
        wrenches=None,
        required_wrench=problem.required_wrench,
        cost=None,
        residual=None,
        diagnostics=tuple(diagnostics),
        active_limits=tuple(() for _ in range(problem.n_arms)),
    )
