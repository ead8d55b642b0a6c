"""A limited request whose closed form breaks a linear limit, solved from its packed rows in one
compiled call: the QP built, scaled, solved by DAQP's C library, certified and checked.

The program is the allocation QP of `formulation` (P = 2C, q = −2Cφ_int, B φ = h, the limits'
rows G φ ≤ g), built from the request kernel's rows (`program_rows.equality_program_of_rows`)
and the packed limit rows (`LimitConstraints`), restated with the power-of-two scales of
`allocsvc.solvers.scaling` (`scale_program_arrays`, the variable scale of
`scaling.variable_scale_at` at the closed form), solved by ``daqp_quadprog``
(`allocsvc.solvers.daqp_native`, the same call as the ``daqp`` backend's), certified by the
KKT measures every answer passes (`certificate_measures`, DAQP's multipliers) and checked as
`verification.check_answer` checks: the limits within LIMIT_TOLERANCE · s and B φ = h within
RESIDUAL_TOLERANCE · max|h|. Its slacks and active limits come with it. That is the first
step of `allocate_with_limits` for a linear problem (its first solver, DAQP, on the same
program and the same certificate), without an `AllocationProblem`, a stream-cache entry, a
session or a Python call per step.

Anything this route does not settle — no certificate (or one that needs re-fitted
multipliers), a residual to polish, a failed check, DAQP finding nothing (an infeasible
request: its closest wrench is `allocate_with_limits`' to certify), a P without a Cholesky
factor, no scale to solve in — returns a status that sends the request to
`allocate_with_limits`, which answers as it always did.
"""

from __future__ import annotations

import math
import sys
import threading
from collections.abc import Callable
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from ...core.grasp import grasp_blocks as grasp_blocks_of
from ...kernels import limit_rows, programs
from ...kernels.compiled_set import CompiledSet, quiet
from ...kernels.limit_rows import (  # noqa: F401 - the compiled entry's helpers, by name
    CONES_PER_ARM,
    _put_row,
    buffer_sections,
    buffer_sizes,
    build_limit_rows,
    limit_standing,
    pack_limit_rows,
    pack_limit_standing,
    request_limit_standing,
    request_rotations,
    row_capacity,
    scale_of_arrays,
)
from ...kernels.program_rows import (  # noqa: F401 - the compiled entry's helpers, by name
    MEASURE_FINITE,
    MEASURE_GAP,
    MEASURE_NEEDS_FIT,
    MEASURE_PRIMAL,
    MEASURE_STATIONARITY,
    MEASURES,
    apply_grasp,
    certificate_measures,
    cholesky,
    equality_program_of_rows,
    largest_entry,
    largest_of,
    limit_slacks,
    power_of_two,
    scale_program_arrays,
    scale_rows,
)
from ...kernels.request_rows import (
    ARM_FIELDS,
    ARM_INTERNAL,
    ARM_OUT_COST,
    ARM_OUT_FIELDS,
    ARM_OUT_LEVER,
    ARM_OUT_WRENCH,
    OUT_FIELDS,
    OUT_REQUIRED_WRENCH,
)
from ...solvers import SOLVERS, daqp_native
from ...solvers.daqp_ import DAQP_INFINITY, EQUALITY_SENSE, SETTINGS, DaqpBackend
from ...solvers.daqp_native import (  # noqa: F401 - compiled helpers
    STRUCT_WORDS,
    daqp_quadprog,
    daqp_solve,
    daqp_update_ldp,
    fill_structs,
    free_daqp_eq,
    free_daqp_ldp,
    free_daqp_workspace,
    memset,
    quadprog,
    quadprog_kept,
    release_kept,
    reset_daqp_workspace,
    setup_daqp_main,
)
from ...tolerances import (
    ACTIVE_TOLERANCE,
    FAST_PATH_TOLERANCE,
    LIMIT_TOLERANCE,
    POLISH_THRESHOLD,
    RESIDUAL_TOLERANCE,
    certificate_tolerance,
)
from ..types import SolveOptions

Array = NDArray[np.float64]
IndexArray = NDArray[np.int64]
Kernel = Callable[..., Any]

# What `solve_limited_rows` settles (`SOLVED`) or why it leaves a request to
# `allocate_with_limits`.
SOLVED = 0
NO_SCALE = 1  # the closed form and P set no variable scale (h = 0 and no squeeze)
NOT_DEFINITE = 2  # P̃ has no Cholesky factor (the backend would switch settings)
NOT_FOUND = 3  # DAQP's exit flag is not optimal (infeasible, iteration limit, …)
NOT_CERTIFIED = 4  # the KKT measures fail, or DAQP's y needs re-fitting
NEEDS_POLISH = 5  # B x misses h by more than round-off
CHECK_FAILED = 6  # the limits or B φ = h fail their tolerance

# The `parameters` vector.
PARAMETER_CERTIFICATE = 0  # the DAQP backend's certificate tolerance
PARAMETER_LIMIT = 1  # LIMIT_TOLERANCE
PARAMETER_RESIDUAL = 2  # RESIDUAL_TOLERANCE
PARAMETER_POLISH = 3  # POLISH_THRESHOLD
PARAMETER_ACTIVE = 4  # ACTIVE_TOLERANCE
PARAMETER_FAST_PATH = 5  # FAST_PATH_TOLERANCE (`solve_request_limits`' standing test)
PARAMETERS = 6

# The `results` vector.
RESULT_STATUS = 0
RESULT_COST = 1  # φᵀCφ [N² or as C]
RESULT_RESIDUAL = 2  # max|Bφ − h| [N or N m]
RESULT_ACTIVE = 3  # the number of active rows (their positions in `active`)
RESULT_FLAG = 4  # DAQP's exit flag
RESULTS = 5


def solve_limited_rows(
    arms: Array,
    arm_out: Array,
    summary_row: Array,
    has_internal: bool,
    rows: Array,
    rhs: Array,
    row_arm: IndexArray,
    parameters: Array,
    settings: NDArray[np.int64],
    structs: NDArray[np.int64],
) -> tuple[Array, IndexArray, Array]:
    """The limited QP of one request from its rows, solved, certified and checked (module
    docstring): φ (6n), the active rows' positions (the first ``results[RESULT_ACTIVE]`` of
    m) and the `RESULT_*` vector.

    Parameters
    ----------
    arms, arm_out, summary_row
        The request kernel's rows of this request (`allocsvc.kernels.request_rows`).
    has_internal
        Whether the request commands an internal wrench (q = −2Cφ_int).
    rows, rhs, row_arm
        The packed limit rows (`LimitConstraints.arm_rows`, ``g``, ``row_arm``), m of them.
    parameters
        The tolerances (`PARAMETER_*`).
    settings, structs
        DAQP's settings words (`daqp_native.settings_buffer` of the backend's) and scratch:
        `STRUCT_WORDS`, then optionally a kept workspace (`daqp_native.quadprog_kept`), this
        thread's alone.
    """
    n = 6 * arm_out.shape[0]
    m = rows.shape[0]
    phi = np.zeros(n)
    slacks = np.empty(m)
    active = np.zeros(m, dtype=np.int64)
    results = np.zeros(RESULTS)
    results[RESULT_FLAG] = 0.0
    results[RESULT_ACTIVE] = 0.0
    p = np.empty((n, n))
    q = np.empty(n)
    a = np.empty((6, n))
    equality_program_of_rows(arms, arm_out, 0, arm_out.shape[0], has_internal, p, q, a)
    h = summary_row[OUT_REQUIRED_WRENCH : OUT_REQUIRED_WRENCH + 6]
    g = np.zeros((m, n))
    for r in range(m):
        for j in range(6):
            g[r, 6 * row_arm[r] + j] = rows[r, j]
    closed = np.empty(n)
    for k in range(arm_out.shape[0]):
        for j in range(6):
            closed[6 * k + j] = arm_out[k, ARM_OUT_WRENCH + j]
    # The variable scale of `scaling.variable_scale_at` at the closed form (½ x̃ᵀP̃x̃ = 1 there).
    p_max = largest_entry(p)
    size = largest_of(closed)
    if not (p_max > 0.0 and math.isfinite(p_max) and 0.0 < size < math.inf):
        results[RESULT_STATUS] = NO_SCALE
        return phi, active, results
    quadratic = 0.0
    for i in range(n):
        v = 0.0
        for j in range(n):
            v += p[i, j] * (closed[j] / size)
        quadratic += (closed[i] / size) * v
    quadratic *= 0.5
    if not (quadratic > 0.0 and math.isfinite(quadratic)):
        results[RESULT_STATUS] = NO_SCALE
        return phi, active, results
    s = power_of_two(size * math.sqrt(quadratic / power_of_two(p_max)))
    p_scaled = np.empty((n, n))
    q_scaled = np.empty(n)
    a_scaled = np.empty((6, n))
    b_scaled = np.empty(6)
    g_scaled = np.empty((m, n))
    g_rhs = np.empty(m)
    none = np.zeros(0)
    scale_program_arrays(
        p, q, a, h, g, rhs, none, none, s, p_scaled, q_scaled, a_scaled, b_scaled, g_scaled,
        g_rhs, none, none,
    )  # fmt: skip
    lower = np.empty((n, n))
    if not cholesky(p_scaled, n, lower):
        results[RESULT_STATUS] = NOT_DEFINITE
        return phi, active, results
    stacked = np.empty((6 + m, n))
    upper_bound = np.empty(6 + m)
    lower_bound = np.empty(6 + m)
    sense = np.zeros(6 + m, dtype=np.int32)
    for i in range(6):
        for j in range(n):
            stacked[i, j] = a_scaled[i, j]
        upper_bound[i] = b_scaled[i]
        lower_bound[i] = b_scaled[i]
        sense[i] = EQUALITY_SENSE
    for r in range(m):
        for j in range(n):
            stacked[6 + r, j] = g_scaled[r, j]
        upper_bound[6 + r] = g_rhs[r]
        lower_bound[6 + r] = -DAQP_INFINITY
    x = np.empty(n)
    lam = np.empty(6 + m)
    flag = quadprog_kept(
        p_scaled, q_scaled, stacked, upper_bound, lower_bound, sense, settings, x, lam,
        structs[:STRUCT_WORDS], structs[STRUCT_WORDS:],
    )  # fmt: skip
    results[RESULT_FLAG] = flag
    if flag not in (1, 2):
        results[RESULT_STATUS] = NOT_FOUND
        return phi, active, results
    for i in range(n):
        if not math.isfinite(x[i]):
            results[RESULT_STATUS] = NOT_FOUND
            return phi, active, results
    gradient = np.empty(n)
    measures = np.empty(MEASURES)
    certificate_measures(
        p_scaled, q_scaled, a_scaled, b_scaled, g_scaled, g_rhs, none, none, x, lam[:6],
        lam[6:], none, np.zeros(n + 2), parameters[PARAMETER_CERTIFICATE], gradient, measures,
    )  # fmt: skip
    tolerance = parameters[PARAMETER_CERTIFICATE]
    if not (
        measures[MEASURE_FINITE] == 1.0
        and measures[MEASURE_NEEDS_FIT] == 0.0
        and measures[MEASURE_PRIMAL] <= tolerance
        and measures[MEASURE_STATIONARITY] <= tolerance
        and measures[MEASURE_GAP] <= tolerance
    ):
        results[RESULT_STATUS] = NOT_CERTIFIED
        return phi, active, results
    for i in range(n):
        phi[i] = x[i] * s
    # B φ − h, as `allocate._polished` and `check_answer` measure it.
    net = np.zeros(6)
    for k in range(arm_out.shape[0]):
        for i in range(6):
            v = 0.0
            for j in range(6):
                v += a[i, 6 * k + j] * phi[6 * k + j]
            net[i] += v
    residual = 0.0
    for i in range(6):
        gap = abs(net[i] - h[i])
        if not gap <= residual:
            residual = gap
    unit = scale_of_arrays(h, phi)
    if residual > parameters[PARAMETER_POLISH] * unit:
        results[RESULT_STATUS] = NEEDS_POLISH
        return phi, active, results
    no_cones = np.zeros(0, dtype=np.int64)
    smallest = limit_slacks(
        rows, rhs, row_arm, np.zeros((0, 3, 3)), no_cones, np.zeros((0, 3)), np.zeros(0),
        no_cones, phi, slacks,
    )  # fmt: skip
    violation = math.inf if math.isnan(smallest) else max(0.0, -smallest)
    h_scale = scale_of_arrays(h, h[:0])
    if not (
        violation <= parameters[PARAMETER_LIMIT] * unit
        and residual <= parameters[PARAMETER_RESIDUAL] * h_scale
    ):
        results[RESULT_STATUS] = CHECK_FAILED
        return phi, active, results
    count = 0
    for r in range(m):
        if slacks[r] <= parameters[PARAMETER_ACTIVE] * unit:
            active[count] = r
            count += 1
    cost = 0.0
    for i in range(n):
        v = 0.0
        for j in range(n):
            v += p[i, j] * phi[j]
        cost += phi[i] * (0.5 * v)
    results[RESULT_COST] = cost
    results[RESULT_RESIDUAL] = residual
    results[RESULT_ACTIVE] = count
    results[RESULT_STATUS] = SOLVED
    return phi, active, results


# What `solve_request_limits` found.
STANDS = 0  # the closed form keeps every limit: the constrained optimum, its active limits
ROWS_SOLVED = 1  # the QP from the rows, solved, certified and checked (`solve_limited_rows`)
NOT_SETTLED = 2  # `allocate_with_limits` answers: a cone broken, no solve asked, or not SOLVED


def solve_request_limits(
    arms: Array,
    arm_out: Array,
    summary_row: Array,
    has_internal: bool,
    spec: Array,
    blocks: Array,
    block_start: IndexArray,
    solve: bool,
    parameters: Array,
    settings: NDArray[np.int64],
    structs: NDArray[np.int64],
    out: Array,
    labels: IndexArray,
) -> tuple[int, int]:
    """A request's limits from their spec rows, in one call: the rows and cones built
    (`limit_rows.request_limit_standing`), the closed form measured against them and, when it
    breaks a linear limit and `solve` is set, the QP solved from the rows
    (`solve_limited_rows`). Returns (verdict, number of labels).

    verdict is `STANDS` (the closed form keeps every limit; labels: its active limits),
    `ROWS_SOLVED` (the QP's answer, certified and checked: ``out`` holds the `RESULT_*`
    vector, then φ) or `NOT_SETTLED`. A label is a row of (arm, name code: `limit_rows.NAMES`,
    or a block row's `BLOCK_CODES + r`), in the order of the rows, then the cones; only the
    first len(labels) are written (the caller calls again with more room when there are more).

    Parameters
    ----------
    arms, arm_out, summary_row, has_internal
        The request kernel's rows of this request, as `solve_limited_rows`.
    spec, blocks, block_start
        The arms' limits (`limit_rows.SPEC_*` rows, FRAME_* codes) and row blocks
        (`limit_rows.build_limit_rows`).
    solve
        Whether a broken linear limit is solved here (the rows route: method auto, DAQP).
    parameters, settings, structs
        As `solve_limited_rows` (`PARAMETERS`, with the fast path's tolerance).
    out, labels
        Out: RESULTS + 6n numbers; (L, 2) labels.
    """
    n_arms = arm_out.shape[0]
    capacity = row_capacity(spec, blocks.shape[0])
    cones = CONES_PER_ARM * n_arms
    float_size, int_size = buffer_sizes(capacity, cones)
    rows = np.empty((capacity, 6))
    floats = np.empty(float_size)
    ints = np.empty(int_size, dtype=np.int64)
    m, k, _, count = request_limit_standing(
        spec, blocks, block_start, arm_out, summary_row, parameters[PARAMETER_FAST_PATH],
        parameters[PARAMETER_ACTIVE], rows, floats, ints,
    )  # fmt: skip
    room = labels.shape[0]
    if count >= 0:
        _, _, _, _, cone_ints, active = buffer_sections(capacity, cones)
        for i in range(min(count, room)):
            position = ints[active + i]
            if position < m:
                labels[i, 0] = ints[position]
                labels[i, 1] = ints[capacity + position]
            else:
                cone = cone_ints + position - m
                labels[i, 0] = ints[cone + 2 * cones]
                labels[i, 1] = ints[cone + 3 * cones]
        return STANDS, count
    if k > 0 or not solve:
        return NOT_SETTLED, 0
    phi, active_rows, results = solve_limited_rows(
        arms, arm_out, summary_row, has_internal, rows[:m], floats[:m], ints[:m], parameters,
        settings, structs,
    )  # fmt: skip
    if results[RESULT_STATUS] != SOLVED:
        return NOT_SETTLED, 0
    for i in range(RESULTS):
        out[i] = results[i]
    for i in range(6 * n_arms):
        out[RESULTS + i] = phi[i]
    count = int(results[RESULT_ACTIVE])
    for i in range(min(count, room)):
        labels[i, 0] = ints[active_rows[i]]
        labels[i, 1] = ints[capacity + active_rows[i]]
    return ROWS_SOLVED, count


ENTRIES = ("solve_limited_rows", "solve_request_limits")
"""The functions compiled here, with `HELPERS` inline."""

HELPERS = (
    "solve_limited_rows",
    "request_limit_standing",
    "request_rotations",
    "pack_limit_standing",
    "pack_limit_rows",
    "build_limit_rows",
    "_put_row",
    "limit_standing",
    "buffer_sections",
    "buffer_sizes",
    "row_capacity",
    *daqp_native.QUADPROG_HELPERS,
    "equality_program_of_rows",
    "apply_grasp",
    "scale_program_arrays",
    "scale_rows",
    "certificate_measures",
    "cholesky",
    "power_of_two",
    "largest_entry",
    "largest_of",
    "limit_slacks",
    "scale_of_arrays",
)
"""The functions the entry calls."""


class RowAnswer(NamedTuple):
    """A request settled from its rows (`answer_from_rows`)."""

    phi: Array
    """φ (6n), task axes [N, N m]."""
    cost: float
    residual: float
    """max|Bφ − h| [N or N m]."""
    active: tuple[tuple[str, ...], ...]
    """Per arm the limits whose slack is within ACTIVE_TOLERANCE · s."""


_PARAMETERS = np.array(
    [
        certificate_tolerance("daqp"),
        LIMIT_TOLERANCE,
        RESIDUAL_TOLERANCE,
        POLISH_THRESHOLD,
        ACTIVE_TOLERANCE,
        FAST_PATH_TOLERANCE,
    ]
)
_PARAMETERS.flags.writeable = False
_local = threading.local()


def answer_from_rows(
    constraints: Any, arms: Array, arm_out: Array, summary_row: Array, has_internal: bool
) -> RowAnswer | None:
    """The allocation QP of one request with linear limits (`constraints`, no cones) solved,
    certified and checked from its rows in one compiled call; None when this route does not
    settle it (the module docstring says when), and `allocate_with_limits` answers.

    Parameters
    ----------
    constraints
        The request's `LimitConstraints` (linear rows only).
    arms, arm_out, summary_row
        The request kernel's rows of this request.
    has_internal
        Whether the request commands an internal wrench.
    """
    solved = solve_from_rows(
        constraints.arm_rows, constraints.g, constraints.row_arm, arms, arm_out, summary_row,
        has_internal,
    )  # fmt: skip
    if solved is None:
        return None
    phi, active, cost, residual = solved
    return RowAnswer(phi, cost, residual, constraints.names_at(active))


def solve_from_rows(
    arm_rows: Array,
    g: Array,
    row_arm: IndexArray,
    arms: Array,
    arm_out: Array,
    summary_row: Array,
    has_internal: bool,
) -> tuple[Array, list[int], float, float] | None:
    """`answer_from_rows` on the linear rows themselves (arm_rows (m, 6) on arm row_arm[r]'s
    φ, ≤ g; `LimitConstraints`' arrays): φ (6n), the active rows' positions, φᵀCφ and
    max|Bφ − h|; None when this route does not settle the request. For a caller that holds the
    rows and their labels without a `LimitConstraints` (a robot request's effort rows)."""
    if not _daqp_serves():
        return None
    settings, structs = _daqp_words()
    phi, active, results = _kernel()(
        arms, arm_out, summary_row, has_internal, arm_rows, g, row_arm, _PARAMETERS, settings,
        structs,
    )  # fmt: skip
    values = results.tolist()  # one conversion to Python floats
    if values[RESULT_STATUS] != SOLVED:
        return None
    count = int(values[RESULT_ACTIVE])
    return phi, active[:count].tolist(), values[RESULT_COST], values[RESULT_RESIDUAL]


def answer_from_problem(
    constraints: Any,
    grasp_blocks: Array,
    cost_blocks: Array,
    internal_wrench: Array | None,
    h: Array,
    closed: Array,
) -> RowAnswer | None:
    """`answer_from_rows` of a library problem: its B_i, C_i (task axes), φ_int, h and closed
    form laid out as the request kernel's rows, so the library's `allocate_with_limits` and the
    codec settle a linear problem by the same compiled call. None when the rows do not settle
    it, or when a B_i is not a grasp block [[I, 0], [X(r), I]] (the rows carry lever arms)."""
    n = grasp_blocks.shape[0]
    levers = np.empty((n, 3))
    levers[:, 0] = grasp_blocks[:, 5, 1]
    levers[:, 1] = grasp_blocks[:, 3, 2]
    levers[:, 2] = grasp_blocks[:, 4, 0]
    if not np.array_equal(grasp_blocks_of(levers, np.zeros(3)), grasp_blocks):
        return None
    arms = np.zeros((n, ARM_FIELDS))
    arm_out = np.zeros((n, ARM_OUT_FIELDS))
    summary = np.zeros(OUT_FIELDS)
    if internal_wrench is not None:
        arms[:, ARM_INTERNAL : ARM_INTERNAL + 6] = np.reshape(internal_wrench, (n, 6))
    arm_out[:, ARM_OUT_COST : ARM_OUT_COST + 36] = np.reshape(cost_blocks, (n, 36))
    arm_out[:, ARM_OUT_LEVER : ARM_OUT_LEVER + 3] = levers
    arm_out[:, ARM_OUT_WRENCH : ARM_OUT_WRENCH + 6] = np.reshape(closed, (n, 6))
    summary[OUT_REQUIRED_WRENCH : OUT_REQUIRED_WRENCH + 6] = h
    return answer_from_rows(constraints, arms, arm_out, summary, internal_wrench is not None)


def _daqp_serves() -> bool:
    """True if the rows route may answer for the ``daqp`` backend: DAQP's C entry is known and
    the registry's ``daqp`` is the DAQP backend (one put in its place is what a caller wants
    run, and gets the general route)."""
    return type(SOLVERS.get("daqp")) is DaqpBackend and daqp_native.available()


def _daqp_words() -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """DAQP's settings (the backend's, for a P with a Cholesky factor) and a scratch block with
    a kept DAQP workspace, one per thread (DAQP writes both)."""
    words = getattr(_local, "words", None)
    if words is None:  # the scratch, then this thread's kept workspace (`quadprog_kept`)
        _local.kept = daqp_native.KeptWorkspace(STRUCT_WORDS)
        words = (daqp_native.settings_buffer(**SETTINGS), _local.kept.words)
        _local.words = words
    return words  # type: ignore[no-any-return]


class SettledLimits(NamedTuple):
    """What `solve_request_limits` found for one request (`settle_request_limits`)."""

    verdict: int
    """`STANDS`, `ROWS_SOLVED` or `NOT_SETTLED`."""
    labels: list[list[int]]
    """(arm, name code) of each active limit, in the order of the rows, then the cones."""
    phi: list[float] | None
    """With `ROWS_SOLVED`: φ (6n), task axes [N, N m], as Python floats (the reply's)."""
    cost: float
    residual: float


def settle_request_limits(
    arms: Array,
    arm_out: Array,
    summary_row: Array,
    has_internal: bool,
    spec: Array,
    blocks: Array,
    block_start: IndexArray,
    solve: bool,
) -> SettledLimits | None:
    """`solve_request_limits` of one request, compiled once the warm-up has run; None when the
    rows route may not answer (`_daqp_serves`: the caller then builds the rows with
    `LimitRowBuilder` and answers by the general route)."""
    if not _daqp_serves():
        return None
    n = 6 * arm_out.shape[0]
    settings, structs, out, labels = _scratch(RESULTS + n)
    entry = _kernel("solve_request_limits")
    verdict, count = entry(
        arms, arm_out, summary_row, has_internal, spec, blocks, block_start, solve, _PARAMETERS,
        settings, structs, out, labels,
    )  # fmt: skip
    if count > labels.shape[0]:  # more active limits than the scratch holds: again, with room
        labels = np.empty((count, 2), dtype=np.int64)
        verdict, count = entry(
            arms, arm_out, summary_row, has_internal, spec, blocks, block_start, solve,
            _PARAMETERS, settings, structs, out, labels,
        )  # fmt: skip
    found = labels[:count].tolist() if count else []
    if verdict != ROWS_SOLVED:
        return SettledLimits(verdict, found, None, 0.0, 0.0)
    values = out[: RESULTS + n].tolist()  # one conversion for φ, the cost and the residual
    return SettledLimits(
        verdict, found, values[RESULTS:], values[RESULT_COST], values[RESULT_RESIDUAL]
    )


_LABEL_ROOM = 32


def _scratch(size: int) -> tuple[NDArray[np.int64], NDArray[np.int64], Array, IndexArray]:
    """This thread's DAQP words (`_daqp_words`) and out buffers of `solve_request_limits`: ≥
    `size` numbers and room for `_LABEL_ROOM` labels (read before the thread's next call)."""
    scratch = getattr(_local, "scratch", None)
    if scratch is None or scratch[2].shape[0] < size:
        scratch = (
            *_daqp_words(),
            np.empty(max(size, RESULTS + 96)),
            np.empty((_LABEL_ROOM, 2), dtype=np.int64),
        )
        _local.scratch = scratch
    return scratch  # type: ignore[no-any-return]


def _kernel(name: str = "solve_limited_rows") -> Kernel:
    found = _kernels.find(name)
    if found is not None:
        return found
    if programs.installed():
        install()
        found = _kernels.find(name)
        if found is not None:
            return found
    return _kernels.interpreted[name]


def install() -> None:
    """Compile (or load from numba's cache) the entries with ``daqp_quadprog`` linked by name
    (as `daqp_native.install`) and run each once; once per process. A failure is logged and
    leaves the interpreted entries serving (the same ctypes call, the same bits)."""
    _kernels.install()


def _compile() -> dict[str, Kernel]:
    """The entries compiled with ``daqp_quadprog`` linked by name, and run once."""
    from ...kernels import program_rows
    from ...kernels.programs import compile_entry

    # base: `quadprog`'s layout constants; the program and limit kernels' constants (their
    # helpers read the request kernel's layout) join the compiled namespace.
    constants = {
        name: value
        for module in (program_rows, limit_rows)
        for name, value in vars(module).items()
        if name.isupper() and name not in ("ENTRIES", "HELPERS")
    }
    extra = {**constants, **daqp_native.native_externals()}
    module = sys.modules[__name__]
    entries = {name: compile_entry(module, name, base=daqp_native, extra=extra) for name in ENTRIES}
    _trivial_call(entries["solve_limited_rows"])
    _trivial_request_call(entries["solve_request_limits"])
    return entries


_kernels = CompiledSet(
    "the limited-rows solve",
    {name: quiet(globals()[name]) for name in ENTRIES},
    _compile,
    ready=daqp_native.available,
)
programs.also_install(install)  # compiled by the request kernel's warm-up, as DAQP's entries


def _trivial_call(function: Kernel) -> None:
    arm_out = np.zeros((1, ARM_OUT_FIELDS))
    arm_out[0, ARM_OUT_COST : ARM_OUT_COST + 36 : 7] = 1.0
    arm_out[0, ARM_OUT_WRENCH + 2] = 1.0
    summary = np.zeros(OUT_FIELDS)
    summary[OUT_REQUIRED_WRENCH + 2] = 1.0
    settings, structs = _daqp_words()
    function(
        np.zeros((1, ARM_FIELDS)), arm_out, summary, False, np.zeros((1, 6)), np.ones(1),
        np.zeros(1, dtype=np.int64), _PARAMETERS, settings, structs,
    )  # fmt: skip


def _trivial_request_call(function: Kernel) -> None:
    settings, structs = _daqp_words()
    function(
        np.zeros((1, ARM_FIELDS)), np.zeros((1, ARM_OUT_FIELDS)), np.zeros(OUT_FIELDS), False,
        np.zeros((1, limit_rows.SPEC_FIELDS)), np.zeros((0, limit_rows.BLOCK_FIELDS)),
        np.zeros(2, dtype=np.int64), True, _PARAMETERS, settings, structs, np.empty(RESULTS + 6),
        np.empty((1, 2), dtype=np.int64),
    )  # fmt: skip


def rows_route_allowed(options: SolveOptions) -> bool:
    """True if a request whose closed form breaks a linear limit may be solved from its rows:
    the automatic method with DAQP first (no other solver named), no cross-check (which compares
    two solvers' answers to the program every backend receives) and no D asked for (the rows'
    reply carries none). The one rule the codec and `allocate_with_limits` both follow, so the
    library and the service give a request the same bits."""
    return (
        options.method == "auto"
        and not options.cross_check
        and options.solver in (None, "daqp")
        and not options.return_distribution
    )
