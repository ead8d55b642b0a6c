"""The one way a program reaches a solver: scaled, solved, certified, mapped back.

Every caller — the closed form's cross-check, ``method: qp``, the limits path with its stream
cache sessions, both least-squares stages — goes through `solve_program`; no backend is called
on a program in its own units, and no answer leaves without its optimality certificate.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable
from dataclasses import replace
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from ..kernels import program_rows, request_rows, requests
from ..kernels.program_rows import power_of_two
from ..kernels.programs import equality_batch_layout, kernel
from ..tolerances import certificate_tolerance, cross_check_tolerance
from . import get_solver
from .certificate import absent_parts, certify_arrays, certify_with_refit
from .quadratic_program import EqualityBatch, EqualityRows, QuadraticProgram
from .scaling import default_variable_scale, scale_program
from .solution import Certificate, QPSolution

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


class EqualityBatchAnswers(NamedTuple):
    """What `solve_equality_batch` found, per request of the batch (lists of R)."""

    found: list[bool]
    """True where the backend's answer is certified."""
    statuses: list[str]
    """The backend's status, and why an answer was not taken."""
    units: list[float]
    """max|φ| over the request's closed-form wrenches (1 when φ = 0): the variable scale, and
    the unit of the cross-check's tolerance."""
    differences: list[float]
    """max|x − φ| [N or N m] against the closed form; NaN where nothing was found."""


def solve_equality_batch(batch: EqualityBatch, solver: str) -> EqualityBatchAnswers:
    """Solve the equality QPs of many solved requests, certify each answer and measure how far
    it is from the request's closed form: the cross-check of a gathered group.

    The batch form of `solve_program` on `EqualityRows`, with the same scaling (variable scale
    power_of_two(max|φ|)) and the same certificate. A backend that solves a whole batch in
    compiled code (DAQP's ``solve_equality_batch``: its C library called from the kernel) does
    it all in one call. Otherwise one compiled call builds and scales every request's program
    (`program_rows.equality_batch_programs`), the backend solves each from the scaled arrays
    (``solve_equalities``), and one compiled call measures every certificate and max|s·x̃ − φ|
    (`program_rows.equality_batch_verdicts`). A backend with neither gets each request's
    program through `solve_program`.
    """
    route = _route(get_solver(solver))
    if route.solve_equalities is None:
        return _equality_batch_one_by_one(batch, solver)
    positions = batch.positions.tolist()
    count = len(positions)
    if not count:
        return EqualityBatchAnswers([], [], [], [])
    starts = batch.arm_start.tolist()
    sizes = [6 * (starts[k + 1] - starts[k]) for k in positions]
    workspace = _workspace(sizes)
    tolerance = certificate_tolerance(solver)
    solved_whole = route.whole is not None and route.whole(
        batch, workspace.layout, workspace.work, tolerance, max(sizes)
    )
    statuses = (
        None
        if solved_whole
        else _solve_each(batch, workspace, sizes, route.solve_equalities, tolerance)
    )
    # Every verdict in one read: the sections from SECTION_UNIT on (program_rows' layout).
    verdicts = workspace.work[workspace.verdicts_from :].tolist()
    first = workspace.verdict_indices[0]  # the sections hold one entry a request, in order
    units = verdicts[first.unit : first.unit + count]
    flags = verdicts[first.exitflag : first.exitflag + count]
    found = [False] * count
    differences = [math.nan] * count
    for r, at in enumerate(workspace.verdict_indices):
        if verdicts[at.answered] != 1.0:
            continue
        primal, stationarity, gap = verdicts[at.primal], verdicts[at.stationarity], verdicts[at.gap]
        if verdicts[at.finite] == 1.0 and verdicts[at.needs_fit] == 0.0:
            if Certificate.holds(primal, stationarity, gap, tolerance):
                found[r] = True
                differences[r] = verdicts[at.difference]
                continue
            certificate = Certificate(primal, stationarity, gap, tolerance)
        else:  # the backend's y does not fit, or a measure is not finite
            certificate = _refitted_certificate(workspace, r, tolerance)
            if certificate.ok:
                found[r] = True
                differences[r] = verdicts[at.difference]
                continue
        if statuses is None:
            statuses = [_exitflag_status(flag) for flag in flags]
        statuses[r] = f"{statuses[r]}, but {certificate.describe()}"
    if statuses is None:  # every status is DAQP's exit flag
        statuses = [_exitflag_status(flag) for flag in flags]
    return EqualityBatchAnswers(found, statuses, units, differences)


class CheckedRequests(NamedTuple):
    """What `solve_requests_cross_checked` gives: the request kernel's outputs and the
    compiled call's verdicts."""

    arm_out: Array
    """(A, ARM_OUT_FIELDS), as `allocsvc.kernels.requests.solve_packed` gives it."""
    summary: Array
    """(K, OUT_FIELDS), as `allocsvc.kernels.requests.solve_packed` gives it."""
    verdicts: list[list[float]] | None
    """Per position asked for, `program_rows`' VERDICT_* row: decided (1: certified, so the
    difference max|x − φ|, the tolerance and agrees stand; 0: left to `solve_equality_batch`,
    which says why); None when a request asked for was refused by the request kernel."""


def solve_requests_cross_checked(
    loads: Array,
    arms: Array,
    arm_start: NDArray[np.int64],
    positions: list[int],
    variables: list[int],
    solver: str,
) -> CheckedRequests | None:
    """The request kernel's run on packed requests and the cross-check of the closed forms of
    its requests `positions` by `solver`, in one compiled call when the backend offers one
    (DAQP's C library called from the kernel: `daqp_native.solve_and_cross_check`).

    The same programs, scaling, certificate and tolerances as `solve_equality_batch` on the
    kernel's outputs, and the same bits. None when the backend has no such call (or it is not
    available in this process): the caller runs `allocsvc.kernels.requests.solve_packed` and
    `solve_equality_batch` apart.

    Parameters
    ----------
    variables
        Per position, its request's number of variables (6 per arm).
    """
    _check_positions(arm_start, positions, variables)
    route = _route(get_solver(solver))
    if route.with_requests is None:
        return None
    if len(positions) == 1:
        layout, work, chosen, verdicts = _lone_buffers(positions[0], variables[0])
    else:
        layout, work = equality_batch_layout(variables)
        chosen = np.array(positions, dtype=np.int64)
        verdicts = np.empty((len(positions), program_rows.VERDICTS))
    run = route.with_requests(
        loads, arms, arm_start, chosen, layout, work, certificate_tolerance(solver),
        cross_check_tolerance(solver), verdicts,
    )  # fmt: skip
    if run is None:
        return None
    return CheckedRequests(run[0], run[1], verdicts.tolist() if run[2] else None)


class LoneCrossCheck:
    """`solve_requests_cross_checked` of one lone request of `arm_count` arms, prepared: the
    backend's one-call route, the request's positions and arm offsets, this thread's workspace
    and verdict buffer are looked up once; where the backend hands out its compiled call
    (`one_call_parts`: DAQP's, its settings and the calling thread's native scratch) this
    calls it itself, so a call costs that call and little more (the service's default for a
    lone request is cross-checked; `prepare_lone_cross_check`).

    One per thread and arm count: the buffers are this thread's (`_lone_buffers`).
    """

    __slots__ = (
        "arm_count", "arm_start", "backend", "layout", "one_call_parts", "positions", "route",
        "solver", "verdicts", "work",
    )  # fmt: skip

    def __init__(
        self, solver: str, backend: object, route: Callable[..., Any], arm_count: int
    ) -> None:
        self.solver = solver
        self.backend = backend
        """The registry's backend this call was prepared for (the caller checks it is still
        the registry's)."""
        self.route = route
        self.arm_count = arm_count
        self.arm_start = np.array([0, arm_count], dtype=np.int64)
        self.layout, self.work, self.positions, self.verdicts = _lone_buffers(0, 6 * arm_count)
        self.one_call_parts: Callable[[], Any] | None = getattr(backend, "one_call_parts", None)
        """The backend's compiled call and this thread's buffers, asked for on each call."""

    def run(self, loads: Array, arms: Array) -> tuple[Array, Array, list[float] | None] | None:
        """The request kernel's outputs and the request's verdict row (`program_rows`'
        VERDICT_*), None in its place when the request kernel refused the request; None when
        the backend's call is not available now (the caller runs the two steps apart).

        Raises
        ------
        ValueError
            When `loads` is not 1 row or `arms` not `arm_count` rows: the compiled call reads
            the arms by arm_start with no bounds checks.
        """
        if loads.shape[0] != 1 or arms.shape[0] != self.arm_count:
            raise ValueError(
                f"{loads.shape[0]} requests of {arms.shape[0]} arms do not fit a lone "
                f"request of {self.arm_count} arms"
            )
        parts = None if self.one_call_parts is None else self.one_call_parts()
        if parts is None:
            run = self.route(
                loads, arms, self.arm_start, self.positions, self.layout, self.work,
                certificate_tolerance(self.solver), cross_check_tolerance(self.solver),
                self.verdicts,
            )  # fmt: skip
            if run is None:
                return None
            arm_out, summary, ran = run
        else:
            kernel, settings, native = parts
            arm_out = np.empty((self.arm_count, request_rows.ARM_OUT_FIELDS))
            summary = np.empty((1, request_rows.OUT_FIELDS))
            ran = kernel(
                loads, arms, self.arm_start, requests.PARAMETERS, arm_out, summary,
                self.positions, self.layout, self.work, settings, native,
                certificate_tolerance(self.solver), cross_check_tolerance(self.solver),
                self.verdicts,
            )  # fmt: skip
        return arm_out, summary, self.verdicts.tolist()[0] if ran else None

    def __call__(self, loads: Array, arms: Array) -> CheckedRequests | None:
        """The request kernel's run on the one request (`loads`: 1 row, `arms`: `arm_count`
        rows) and its cross-check; None when the backend's call is not available now (the
        caller runs the two steps apart), as `solve_requests_cross_checked`."""
        run = self.run(loads, arms)
        if run is None:
            return None
        return CheckedRequests(run[0], run[1], None if run[2] is None else [run[2]])


def prepare_lone_cross_check(solver: str, arm_count: int) -> LoneCrossCheck | None:
    """A lone request's `solve_requests_cross_checked` by `solver`, prepared for this thread
    (`LoneCrossCheck`); None when the backend has no one-call route.

    Raises
    ------
    SolverNotFound
        If `solver` is not installed.
    """
    backend = get_solver(solver)
    route = _route(backend).with_requests
    if route is None or arm_count < 1:
        return None
    return LoneCrossCheck(solver, backend, route, arm_count)


def _check_positions(
    arm_start: NDArray[np.int64], positions: list[int], variables: list[int]
) -> None:
    """Refuse `positions` and `variables` that do not fit `arm_start` before the compiled call
    runs: it lays its workspace out by `variables` and reads each position's arms by
    `arm_start`, with no bounds checks, so a misfit would write past the workspace."""
    starts = arm_start.tolist()
    if len(variables) != len(positions) or any(
        not 0 <= position < len(starts) - 1 or size != 6 * (starts[position + 1] - starts[position])
        for position, size in zip(positions, variables, strict=False)
    ):
        raise ValueError(
            f"positions {positions} with {variables} variables do not fit arm_start {starts}"
        )


def _lone_buffers(
    position: int, size: int
) -> tuple[NDArray[np.int64], Array, NDArray[np.int64], Array]:
    """This thread's layout, workspace, positions and verdicts for one request of `size`
    variables at `position` (kept: a lone request's cross-check allocates nothing)."""
    cache = getattr(_workspaces, "lone", None)
    if cache is None:
        cache = _workspaces.lone = {}
    found = cache.get((position, size))
    if found is None:
        workspace = _workspace([size])
        found = cache[(position, size)] = (
            workspace.layout,
            workspace.work,
            np.full(1, position, dtype=np.int64),
            np.empty((1, program_rows.VERDICTS)),
        )
    return found  # type: ignore[no-any-return]


class _Route(NamedTuple):
    """How a backend takes the cross-check's equality QPs (`solve_equality_batch`)."""

    solve_equalities: Callable[..., tuple[Array | None, Array | None, str]] | None
    """From the scaled arrays, one program a call; None: through `solve_program`."""
    whole: Callable[..., bool] | None
    """The whole batch in one compiled call (DAQP), or None."""
    with_requests: Callable[..., tuple[Array, Array, bool] | None] | None
    """The request kernel's run and the batch's cross-check in one compiled call (DAQP), or
    None (`solve_requests_cross_checked`)."""


_routes: dict[int, tuple[object, _Route]] = {}


def _route(backend: object) -> _Route:
    """`backend`'s route, looked up once per backend object."""
    found = _routes.get(id(backend))
    if found is None or found[0] is not backend:
        route = _Route(
            getattr(backend, "solve_equalities", None),
            getattr(backend, "solve_equality_batch", None),
            getattr(backend, "solve_and_cross_check", None),
        )
        found = _routes[id(backend)] = (backend, route)
    return found[1]


_EXITFLAG_STATUSES = {float(flag): f"exitflag {flag}" for flag in range(-12, 13)}


def _exitflag_status(flag: float) -> str:
    """A backend's status for DAQP's exit flag `flag` (kept as a float in the workspace)."""
    return _EXITFLAG_STATUSES.get(flag) or f"exitflag {int(flag)}"


def _solve_each(
    batch: EqualityBatch,
    workspace: _Workspace,
    sizes: list[int],
    solve_equalities: Callable[..., tuple[Array | None, Array | None, str]],
    tolerance: float,
) -> list[str]:
    """`solve_equality_batch`'s route around the backend's ``solve_equalities``: the programs
    built in one compiled call, solved one by one, measured in one compiled call; the
    backend's statuses."""
    layout, work, offsets = workspace.layout, workspace.work, workspace.offsets
    variables = max(sizes)
    kernel("equality_batch_programs", variables=variables)(
        batch.arms, batch.arm_out, batch.loads, batch.summary, batch.arm_start, batch.positions,
        layout, work,
    )  # fmt: skip
    answered, has_y = offsets[program_rows.SECTION_ANSWERED], offsets[program_rows.SECTION_HAS_Y]
    definite = offsets[program_rows.SECTION_DEFINITE]
    verdicts = work[definite : definite + len(sizes)].tolist()
    statuses = [""] * len(sizes)
    for r, (p, q, a, b) in enumerate(workspace.programs):
        n = sizes[r]
        try:
            x, y, statuses[r] = solve_equalities(p, q, a, b, definite=verdicts[r] == 1.0)
        except Exception as exc:  # noqa: BLE001 — a backend's failure is a failed solve
            statuses[r] = f"raised {type(exc).__name__}"
            continue
        if x is None:
            continue
        x = np.asarray(x, dtype=float)
        if x.shape != (n,):
            statuses[r] = "malformed answer"
            continue
        start = offsets[program_rows.SECTION_X] + workspace.vector_starts[r]
        work[start : start + n] = x
        if y is not None and y.shape[0] >= 6:
            start = offsets[program_rows.SECTION_Y] + 6 * r
            work[start : start + 6] = y[:6]
            work[has_y + r] = 1.0
        work[answered + r] = 1.0
    kernel("equality_batch_verdicts", variables=variables)(
        batch.arm_out, batch.arm_start, batch.positions, layout, work, tolerance
    )
    return statuses


class _Workspace(NamedTuple):
    """`program_rows.equality_batch_programs`' layout and buffer for requests of given sizes,
    with the views a backend is handed (P̃, q̃, Ã, b̃ per request)."""

    layout: NDArray[np.int64]
    work: Array
    offsets: list[int]
    vector_starts: list[int]
    programs: list[tuple[Array, Array, Array, Array]]
    verdicts_from: int
    """Where the verdict sections start (SECTION_UNIT's offset): one read gets them all."""
    verdict_indices: list[_VerdictIndices]
    """Per request, where its verdicts are in that read."""


class _VerdictIndices(NamedTuple):
    """Where one request's verdicts are in the read of the verdict sections."""

    unit: int
    exitflag: int
    answered: int
    primal: int
    stationarity: int
    gap: int
    finite: int
    needs_fit: int
    difference: int


_workspaces = threading.local()
"""Per thread, the workspace of a lone request of each size (reused: no allocation per
cross-check; per thread, since service threads cross-check concurrently)."""


def _workspace(sizes: list[int]) -> _Workspace:
    """A workspace for requests of `sizes` variables; a lone request's is kept per thread."""
    if len(sizes) == 1:
        cache = getattr(_workspaces, "by_size", None)
        if cache is None:
            cache = _workspaces.by_size = {}
        found: _Workspace | None = cache.get(sizes[0])
        if found is None:
            found = cache[sizes[0]] = _new_workspace(sizes)
        return found
    return _new_workspace(sizes)


def _new_workspace(sizes: list[int]) -> _Workspace:
    layout, work = equality_batch_layout(sizes)
    offsets = layout.tolist()
    sections = program_rows.SECTIONS
    programs = []
    vector_starts = []
    for r, n in enumerate(sizes):
        v0, m0 = offsets[sections + 2 * r], offsets[sections + 2 * r + 1]
        vector_starts.append(v0)
        p = offsets[program_rows.SECTION_P] + m0
        a = offsets[program_rows.SECTION_A] + 6 * v0
        q = offsets[program_rows.SECTION_Q] + v0
        b = offsets[program_rows.SECTION_B] + 6 * r
        programs.append(
            (
                work[p : p + n * n].reshape(n, n),
                work[q : q + n],
                work[a : a + 6 * n].reshape(6, n),
                work[b : b + 6],
            )
        )
    tail = offsets[program_rows.SECTION_UNIT]
    indices = []
    for r in range(len(sizes)):
        measures = offsets[program_rows.SECTION_MEASURES] - tail + program_rows.MEASURES * r
        indices.append(
            _VerdictIndices(
                offsets[program_rows.SECTION_UNIT] - tail + r,
                offsets[program_rows.SECTION_EXITFLAG] - tail + r,
                offsets[program_rows.SECTION_ANSWERED] - tail + r,
                measures + program_rows.MEASURE_PRIMAL,
                measures + program_rows.MEASURE_STATIONARITY,
                measures + program_rows.MEASURE_GAP,
                measures + program_rows.MEASURE_FINITE,
                measures + program_rows.MEASURE_NEEDS_FIT,
                offsets[program_rows.SECTION_DIFFERENCE] - tail + r,
            )
        )
    return _Workspace(layout, work, offsets, vector_starts, programs, tail, indices)


def _refitted_certificate(workspace: _Workspace, r: int, tolerance: float) -> Certificate:
    """Request r's certificate by the one-program route (`certify_arrays`: y re-fitted), for
    an answer whose y does not fit or whose batch measures are not finite."""
    p, q, a, b = workspace.programs[r]
    n = p.shape[0]
    work, offsets = workspace.work, workspace.offsets
    x = offsets[program_rows.SECTION_X] + workspace.vector_starts[r]
    y = offsets[program_rows.SECTION_Y] + 6 * r
    has_y = work[offsets[program_rows.SECTION_HAS_Y] + r] == 1.0
    return certify_arrays(
        p, q, a, b, work[x : x + n].copy(), work[y : y + 6].copy() if has_y else _EMPTY, tolerance
    )


def _equality_batch_one_by_one(batch: EqualityBatch, solver: str) -> EqualityBatchAnswers:
    """`solve_equality_batch` for a backend without ``solve_equalities``: each program built
    and solved through `solve_program`."""
    found, statuses, units, differences = [], [], [], []
    h_at = request_rows.OUT_REQUIRED_WRENCH
    arm_start = batch.arm_start.tolist()
    for k in batch.positions.tolist():
        first, last = arm_start[k], arm_start[k + 1]
        phi = batch.arm_out[first:last, :6].reshape(-1)
        size = float(np.abs(phi).max()) if phi.size else 0.0
        unit = size if size > 0.0 else 1.0
        rows = EqualityRows(
            batch.arms, batch.arm_out, first, last,
            bool(batch.loads[k, request_rows.LOAD_HAS_INTERNAL] != 0.0),
            batch.summary[k, h_at : h_at + 6],
        )  # fmt: skip
        solution = solve_program(rows, solver, variable_scale=unit)
        ok = solution.found and solution.x is not None
        found.append(ok)
        statuses.append(solution.status)
        units.append(unit)
        differences.append(
            float(np.abs(solution.x - phi).max()) if ok and solution.x is not None else math.nan
        )
    return EqualityBatchAnswers(found, statuses, units, differences)
