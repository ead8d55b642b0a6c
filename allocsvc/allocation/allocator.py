"""Allocation as the library offers it: closed form or solver, cross-checked on request.

No I/O here. The codec turns requests into `AllocationProblem` + `SolveOptions`, calls
`allocate`, and turns the `Allocation` back into a reply. The types are in
`allocsvc.allocation.types`.
"""

from __future__ import annotations

import threading
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..core.distribution import (
    Diagnostic,
    accuracy_diagnostics,
    finite_cost,
    solve_closed_form,
)
from ..core.problem import AllocationProblem
from ..errors import InvalidRequest, SolverFailed
from ..solvers import (
    CROSS_CHECK_PREFERENCE,
    SOLVERS,
    cross_check_tolerance,
    default_cross_check_solver,
    equality_qp,
    get_solver,
)
from ..solvers.cross_check import CrossCheck, cross_check, cross_check_batch
from ..solvers.quadratic_program import EqualityBatch, EqualityRows, QuadraticProgram
from ..solvers.solve import (
    LoneCrossCheck,
    prepare_lone_cross_check,
    solve_program,
    solve_requests_cross_checked,
)
from ..tolerances import FEASIBILITY_TOLERANCE
from .limits import allocate_with_limits
from .types import Allocation, SolveOptions

Array = NDArray[np.float64]


def allocate(problem: AllocationProblem, options: SolveOptions | None = None) -> Allocation:
    """Solve one allocation problem as `options` say."""
    options = options or SolveOptions()
    if problem.has_limits:
        return allocate_with_limits(problem, options)
    if options.method == "qp":
        return _allocate_by_solver(problem, options)
    closed = solve_closed_form(problem)
    check = None
    status = "optimal"
    if options.cross_check:
        check, status = cross_check_closed_form(problem, closed.phi, options.cross_check_solver)
    return Allocation(
        status=status,
        method="closed_form",
        wrenches=closed.wrenches,
        required_wrench=problem.required_wrench,
        cost=closed.cost,
        residual=closed.residual,
        cross_check=check,
        distribution=closed.distribution if options.return_distribution else None,
        diagnostics=closed.diagnostics,
    )


def cross_check_closed_form(
    problem: AllocationProblem, phi: Array, solver: str | None = None
) -> tuple[CrossCheck, str]:
    """Re-solve an unconstrained problem as the equivalent QP and compare with its closed form.

    Parameters
    ----------
    phi
        The closed-form answer, stacked (6n,) [N, N m].
    solver
        The backend (`options.cross_check_solver`); None: the fastest exact one installed.

    Returns
    -------
    check, status
        The comparison, and ``optimal`` or ``cross_check_failed``.
    """
    return cross_check_equality_program(equality_qp(problem), phi, solver)


def cross_check_equality_program(
    program: QuadraticProgram | EqualityRows, phi: Array, solver: str | None = None
) -> tuple[CrossCheck, str]:
    """`cross_check_closed_form` with the equality QP already built (min ½φᵀPφ + qᵀφ, Aφ = h,
    P = 2C; the codec builds it from the request kernel's arrays)."""
    return _with_status(cross_check(program, phi, _cross_check_solver(solver)))


def _with_status(check: CrossCheck) -> tuple[CrossCheck, str]:
    """A closed form's cross-check and the status it gives the answer."""
    return check, "optimal" if check.agrees else "cross_check_failed"


def cross_check_closed_forms(
    batch: EqualityBatch, solver: str | None = None
) -> list[tuple[CrossCheck, str]]:
    """`cross_check_equality_program` for many solved requests at once (their equality QPs as
    the request kernel's rows, φ their closed forms): per request its check and status."""
    return [_with_status(check) for check in cross_check_batch(batch, _cross_check_solver(solver))]


def solve_and_cross_check_closed_forms(
    loads: Array,
    arms: Array,
    arm_start: NDArray[np.int64],
    positions: list[int],
    variables: list[int],
    solver: str | None = None,
) -> tuple[Array, Array, dict[int, tuple[CrossCheck, str]]] | None:
    """The request kernel's run on packed requests with the cross-check of the closed forms of
    its requests `positions`, in one compiled call where the solver offers one
    (`allocsvc.solvers.solve.solve_requests_cross_checked`): the kernel's outputs and, by
    position, each check and status that call decided — the same as `cross_check_closed_forms`
    gives on the same outputs.

    None when the solver has no such call: the caller runs the request kernel alone. A
    position missing from the checks (refused by the kernel, or an answer the call could not
    certify as it stood) goes through `cross_check_closed_forms`, which says why.

    Parameters
    ----------
    variables
        Per position, its request's number of variables (6 per arm).
    """
    name = _cross_check_solver(solver)
    run = solve_requests_cross_checked(loads, arms, arm_start, positions, variables, name)
    if run is None:
        return None
    checks = {}
    if run.verdicts is not None:
        for position, (decided, difference, tolerance, agrees) in zip(
            positions, run.verdicts, strict=True
        ):
            if decided == 1.0:
                checks[position] = _with_status(
                    CrossCheck(name, difference, tolerance, agrees == 1.0)
                )
    return run.arm_out, run.summary, checks


_lone_calls = threading.local()
"""Per thread, the prepared lone cross-check of each (solver, arm count)."""


def solve_and_cross_check_lone(
    loads: Array, arms: Array
) -> tuple[Array, Array, tuple[CrossCheck, str] | None] | None:
    """`solve_and_cross_check_closed_forms` of ONE packed request by the default cross-check
    solver, its call prepared once per thread and arm count (`LoneCrossCheck`): the request
    kernel's outputs and the check and status that call decided, or None in their place when
    it did not decide one (a refusal, an answer not certifiable as it stands: the caller
    goes through `cross_check_closed_forms`, which says why).

    The same compiled call, rules and bits as `solve_and_cross_check_closed_forms` with
    positions [0]; None when that would be None (no such call, or no solver installed: the
    caller runs the request kernel alone and `cross_check_closed_forms` raises the error).
    """
    name = default_cross_check_solver()
    if name is None:
        return None
    key = (name, arms.shape[0])
    calls: dict[tuple[str, int], LoneCrossCheck] | None = getattr(_lone_calls, "calls", None)
    if calls is None:
        calls = _lone_calls.calls = {}
    prepared = calls.get(key)
    if prepared is None or prepared.backend is not SOLVERS.get(name):
        prepared = prepare_lone_cross_check(name, arms.shape[0])
        if prepared is None:
            return None
        calls[key] = prepared
    run = prepared.run(loads, arms)
    if run is None:
        return None
    arm_out, summary, verdict = run
    if verdict is None or verdict[0] != 1.0:  # refused, or not decided as it stands
        return arm_out, summary, None
    _, difference, tolerance, agrees = verdict
    return arm_out, summary, _with_status(CrossCheck(name, difference, tolerance, agrees == 1.0))


def _cross_check_solver(name: str | None) -> str:
    """The solver named for the cross-check, else the fastest exact one installed."""
    if name is not None:
        get_solver(name)  # raises SolverNotFound
        return name
    solver = default_cross_check_solver()
    if solver is None:
        raise InvalidRequest("no solver is installed for the cross-check", "/options/cross_check")
    return solver


def _size(vector: Array) -> float:
    """max|v|, or 1 for a zero vector: the unit a relative tolerance is measured in."""
    size = float(np.max(np.abs(vector), initial=0.0))
    return size if size > 0.0 else 1.0


def _verified_solution(
    problem: AllocationProblem, program: Any, names: list[str]
) -> tuple[str, Array, list[str]]:
    """The first solver in `names` whose answer is certified and satisfies B·φ = h.

    A solver that raises, finds nothing, or returns an answer that fails the certificate or
    the check is skipped (its failure is returned, and named in the error if every one
    fails): never a wrong φ.
    """
    h = problem.required_wrench
    unit = _size(h)
    bound = FEASIBILITY_TOLERANCE * unit
    failures: list[str] = []
    for name in names:
        solution = solve_program(program, name, variable_scale=unit)
        if not solution.found or solution.x is None:
            failures.append(f"{name}: {solution.status}")
            continue
        x = solution.x
        residual = float(np.max(np.abs(problem.grasp @ x - h)))
        if residual > bound:
            failures.append(f"{name}: answer violates B·phi = h by {residual:.3g}")
            continue
        return name, x, failures
    raise SolverFailed("no solver produced a valid answer (" + "; ".join(failures) + ")")


def _allocate_by_solver(problem: AllocationProblem, options: SolveOptions) -> Allocation:
    # A named solver is used alone (as with limits): the caller asked for it. Automatic choice
    # walks the preference list and says so in a `solver_fallback` warning when it had to.
    if options.solver is not None:
        get_solver(options.solver)
        chain = [options.solver]
    else:
        chain = [s for s in CROSS_CHECK_PREFERENCE if s in SOLVERS]
        if not chain:
            raise InvalidRequest("no QP solver is installed", "/options/solver")
    program = equality_qp(problem)
    name, phi, failures = _verified_solution(problem, program, chain)
    fallback = (
        (Diagnostic("solver_fallback", f"answered by {name} after: {'; '.join(failures)}"),)
        if failures
        else ()
    )
    b_blocks = problem.grasp_blocks
    wrenches = phi.reshape(-1, 6)
    net = np.einsum("nij,nj->i", b_blocks, wrenches)
    residual = float(np.max(np.abs(net - problem.required_wrench)))
    closed = solve_closed_form(problem)
    check = None
    status = "optimal"
    if options.cross_check:
        # The closed form is the independent answer for an unconstrained problem.
        diff = float(np.max(np.abs(phi - closed.phi)))
        tolerance = cross_check_tolerance(name) * _size(closed.phi)
        check = CrossCheck("closed_form", diff, tolerance, diff <= tolerance)
        status = "optimal" if check.agrees else "cross_check_failed"
    return Allocation(
        status=status,
        method=name,
        wrenches=wrenches,
        required_wrench=problem.required_wrench,
        cost=finite_cost(float(phi @ problem.cost @ phi)),
        residual=residual,
        cross_check=check,
        distribution=closed.distribution if options.return_distribution else None,
        diagnostics=fallback
        + accuracy_diagnostics(residual, problem.required_wrench, closed.condition_number),
    )
