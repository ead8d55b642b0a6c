"""``solve`` requests → packed rows → the request kernel → replies: the one path of every solve.

Each item of a batch (a lone request is a batch of one) is validated once — the envelope, the
JSON schema, the arm cap, unique names, known solvers, the internal wrench's length, the
deadline — and its numbers are packed into the rows of `allocsvc.kernels.requests`, defaults as
the schema states them. One kernel call then checks and solves every request (unit
quaternions, mass, SPD inertia and costs, h, costs in task axes, the closed form, residual,
cost, condition bound) and says per request why it refuses one; `refusal` turns that code into
the error and JSON pointer a caller sees. An item with limits whose closed form keeps them
(`allocsvc.allocation.limits.verification.fast_path`, on the kernel's φ) is answered from the
arrays with its active limits; other items with limits, and ``method: qp``, get their
`AllocationProblem` from the kernel's arrays and go to `allocsvc.allocation.allocate`; the
rest are answered from the arrays directly, cross-checked (the equality QP re-solved by a
solver from the kernel's rows) when asked or by default.
"""

from __future__ import annotations

import logging
import marshal
import math
from collections.abc import Callable, Sequence
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from ..allocation import (
    Allocation,
    SolveOptions,
    allocate,
    cross_check_closed_forms,
    cross_check_equality_program,
    solve_and_cross_check_closed_forms,
    solve_and_cross_check_lone,
)
from ..allocation.limits import ArmLimits, allocate_with_limits
from ..allocation.limits.constraints import LimitConstraints, LimitRowBuilder
from ..allocation.limits.row_program import (
    STANDS,
    RowAnswer,
    answer_from_rows,
    rows_route_allowed,
    settle_request_limits,
)
from ..allocation.limits.solver_choice import solver_chain
from ..core.distribution import (
    Diagnostic,
    accuracy_diagnostics,
    finite_cost,
    scaled_condition_number,
)
from ..core.grasp import grasp_blocks
from ..core.load import STANDARD_GRAVITY_IN_TASK
from ..core.problem import AllocationProblem
from ..errors import (
    AllocError,
    Infeasible,
    InternalError,
    InvalidRequest,
    OutOfRange,
    SolverFailed,
    TooLarge,
)
from ..kernels import request_bytes
from ..kernels import request_rows as kernel
from ..kernels import requests as requests_kernel
from ..kernels.limit_rows import BLOCK_CODES, NAMES, SPEC_FIELDS
from ..kernels.request_bytes import PLAIN_YES
from ..kernels.requests import PackedRequests, solve_packed
from ..solvers import get_solver
from ..solvers.cross_check import CrossCheck
from ..solvers.quadratic_program import EqualityBatch, EqualityRows
from ..tolerances import (
    ILL_CONDITIONED_THRESHOLD,
    QUATERNION_NORM_TOLERANCE,
    RELATIVE_RESIDUAL_THRESHOLD,
)
from .deadline import check_deadline, deadline_checker
from .envelope import check_envelope, envelope
from .geometry import encode_wrench
from .limits import RequestLimitSpec, decode_limit_rows, request_limit_spec
from .schemas import validator

LOG = logging.getLogger("allocsvc")

Array = NDArray[np.float64]

SOLVE_REQUEST_MAX_DEPTH = 6
"""Levels a schema-valid solve request nests at most (the request object is level 1).

Deepest paths: /arms/i/cost/matrix/row (request, arms, arm, cost, matrix, row) and
/arms/i/limits/force_min (5). A test checks the deepest valid request.
"""

_validate_solve = validator("solve.request.schema.json")

_ZERO3 = (0.0, 0.0, 0.0)
_ZERO6 = (0.0,) * 6
_IDENTITY_QUATERNION = (0.0, 0.0, 0.0, 1.0)
_IDENTITY3 = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)
_IDENTITY6 = tuple(1.0 if i == j else 0.0 for i in range(6) for j in range(6))
_GRAVITY = tuple(float(g) for g in STANDARD_GRAVITY_IN_TASK)
_EMPTY: dict[str, Any] = {}
_FRAME_CODES = {
    "task": kernel.COST_FRAME_TASK,
    "load": kernel.COST_FRAME_LOAD,
    "grapple": kernel.COST_FRAME_GRAPPLE,
}
_LOAD_FIELD_PATHS = (
    (kernel.LOAD_POSITION, "/load/pose/position"),
    (kernel.LOAD_QUATERNION, "/load/pose/orientation"),
    (kernel.LOAD_COM, "/load/com"),
    (kernel.LOAD_VELOCITY, "/load/twist/linear"),
    (kernel.LOAD_ANGULAR_VELOCITY, "/load/twist/angular"),
    (kernel.LOAD_ACCELERATION, "/load/acceleration/linear"),
    (kernel.LOAD_ANGULAR_ACCELERATION, "/load/acceleration/angular"),
    (kernel.LOAD_MASS, "/load/mass"),
    (kernel.LOAD_INERTIA, "/load/inertia"),
    (kernel.LOAD_GRAVITY, "/gravity"),
    (kernel.LOAD_TASK_WRENCH, "/task_wrench/force"),
    (kernel.LOAD_TASK_WRENCH + 3, "/task_wrench/torque"),
    (kernel.LOAD_REQUIRED_WRENCH, "/required_wrench/force"),
    (kernel.LOAD_REQUIRED_WRENCH + 3, "/required_wrench/torque"),
)
"""Where each load-row field comes from: (first field, JSON pointer), in row order."""


class DecodedRequest(NamedTuple):
    """What the codec keeps of one request while the kernel runs (its numbers are in rows).

    A named tuple: one is built per request on the hot path, at a fraction of a frozen
    dataclass's cost.
    """

    item_index: int
    raw: dict[str, Any]
    names: tuple[str, ...]
    cost_kinds: tuple[str, ...]
    options: SolveOptions
    given_h: bool
    has_limits: bool
    robots: Any = None
    """The arms' robots (`allocsvc.codec.robot.RequestRobots`: per arm its
    `allocsvc.robots.ArmRobot` or None); None when no arm has a robot."""
    limit_spec: RequestLimitSpec | None = None
    """The arms' limits packed in the request's pass (`request_limit_spec`); None without
    limits, or with robots (their effort rows need the kernel's poses)."""
    timed: bool = False
    """True if the request states ``options.deadline_ms`` (only then is the clock read)."""
    arm_limited: bool = False
    """True if an arm carries a ``limits`` object (not only its robot's effort limits)."""

    @property
    def needs_solver(self) -> bool:
        """Limits, or ``method: qp``: the answer comes from `allocsvc.allocation.allocate`."""
        return self.has_limits or self.options.method == "qp"


def solve_items(
    items: Sequence[Any],
    default_cross_check: bool,
    max_arms: int,
    received_at: float | None = None,
) -> list[dict[str, Any] | AllocError]:
    """A reply object or the error to send, for each solve request of `items`, in order.

    Parameters
    ----------
    items
        Parsed solve requests (a batch, or one request as a list of one).
    default_cross_check
        What an omitted or null ``options.cross_check`` means for these items (on for a lone
        request to the service, off for batches and the CLI).
    max_arms
        The arm cap (`Caps.max_arms`): more arms are ``too_large``.
    received_at
        `time.monotonic()` at receipt [s], for ``options.deadline_ms``.
    """
    results: list[dict[str, Any] | AllocError | None] = [None] * len(items)
    late: dict[int, AllocError] = {}
    decoded: list[DecodedRequest] = []
    values: list[Any] = []  # every load row, then every arm row
    arm_values: list[Any] = []
    spec_values: list[float] = []  # every limited request's spec rows (`RequestLimitSpec`)
    spec_start: list[int] = []
    arm_start = [0]
    plain = plain_pass(items, max_arms)
    plain_kinds: list[int] = [] if plain is None else plain.cost_kinds.tolist()
    plain_arm_start: list[int] = [] if plain is None else plain.arm_start.tolist()
    plain_taken: list[int] = [] if plain is None else plain.plain.tolist()
    from_plain: list[int] = []  # per decoded request its index in `plain`, or −1
    for index, item in enumerate(items):
        try:
            entry = None
            if plain is not None and plain_taken[index] == PLAIN_YES:
                first, last = plain_arm_start[index], plain_arm_start[index + 1]
                entry = _plain_entry(index, item, plain_kinds[first:last], default_cross_check)
            if entry is not None:
                load_row = arm_rows = _NO_ROWS
                from_plain.append(index)
            else:
                entry, load_row, arm_rows = decode_request(
                    index, item, default_cross_check, max_arms
                )
                from_plain.append(-1)
        except Exception as error:  # noqa: BLE001 - every item gets an answer
            results[index] = _as_alloc_error(error)
            continue
        if entry.timed:
            try:
                check_deadline(item, received_at, "before solving")
            except SolverFailed as error:
                # Late, but a request the kernel refuses gets its refusal: never answerable.
                late[index] = _as_alloc_error(error)
        decoded.append(entry)
        values += load_row
        arm_values += arm_rows
        arm_start.append(arm_start[-1] + len(entry.names))
        spec_start.append(len(spec_values) // SPEC_FIELDS)
        if entry.limit_spec is not None:
            spec_values += entry.limit_spec.values
    if decoded:
        k = len(decoded)
        if plain is not None and plain.taken == len(items) == k:
            # Every request packed by the plain pass: its arrays are the kernel's input.
            loads, arms, specs = plain.loads, plain.arms, _NO_SPECS
        else:
            if plain is not None and plain.taken:
                values, arm_values = _with_plain_rows(
                    decoded, from_plain, plain, values, arm_values
                )
            values += arm_values
            values += spec_values
            try:
                # fromiter: the same conversions and errors as np.array, without its shape
                # search.
                numbers = np.fromiter(values, dtype=float, count=len(values))
            except (OverflowError, TypeError, ValueError):
                # A number float64 cannot hold (a 400-digit JSON integer, say): find its
                # request.
                return solve_items_one_by_one(items, default_cross_check, max_arms, received_at)
            loads = numbers[: k * kernel.LOAD_FIELDS].reshape(k, kernel.LOAD_FIELDS)
            spec_at = k * kernel.LOAD_FIELDS + arm_start[-1] * kernel.ARM_FIELDS
            arms = numbers[k * kernel.LOAD_FIELDS : spec_at].reshape(-1, kernel.ARM_FIELDS)
            specs = numbers[spec_at:].reshape(-1, SPEC_FIELDS)
        starts = _LONE_STARTS.get(arm_start[-1]) if k == 1 else None
        if starts is None:
            starts = np.array(arm_start, dtype=np.int64)
        arm_out, summary, checks = _solve_and_cross_check(decoded, loads, arms, starts, late)
        solved = _Solved(loads, arms, arm_out, summary, specs, spec_start)
        checks = _cross_checks(decoded, solved, starts, late, checks)
        for position, entry in enumerate(decoded):
            try:
                if entry.item_index in late and _refused(solved, position) is None:
                    raise late[entry.item_index]
                reply = _answer(entry, solved, position, arm_start[position], checks, received_at)
                if entry.timed:
                    check_deadline(entry.raw, received_at, "while solving")
                results[entry.item_index] = reply
            except Exception as error:  # noqa: BLE001 - every item gets an answer
                results[entry.item_index] = _as_alloc_error(error)
    return results  # type: ignore[return-value]


def solve_items_one_by_one(
    items: Sequence[Any],
    default_cross_check: bool,
    max_arms: int,
    received_at: float | None = None,
) -> list[dict[str, Any] | AllocError]:
    """`solve_items` item by item: a number out of float64's range fails its own item only."""
    results: list[dict[str, Any] | AllocError] = []
    for item in items:
        try:
            _, load_row, arm_rows = decode_request(0, item, default_cross_check, max_arms)
            np.array(load_row + arm_rows, dtype=float)
        except (OverflowError, TypeError, ValueError):
            results.append(InvalidRequest("numbers must be finite and within the float64 range"))
            continue
        except Exception as error:  # noqa: BLE001 - every item gets an answer
            results.append(_as_alloc_error(error))
            continue
        results.extend(solve_items([item], default_cross_check, max_arms, received_at))
    return results


_NO_ROWS: list[Any] = []
_COST_KIND_NAMES = {
    request_bytes.COST_IDENTITY: "identity",
    request_bytes.COST_DIAGONAL: "diagonal",
    request_bytes.COST_MATRIX: "matrix",
    request_bytes.COST_WEIGHT: "weight",
}


PLAIN_PASS_MIN_REQUESTS = 2
"""Payloads of at least this many requests (a batch, a gathered group of the service, a JSON
Lines chunk) go the plain pass. Its fixed cost per call (the marshal bytes, the arrays, numba's
dispatch) is not repaid by one request: side by side a lone request measured the same or slower
with it, gathered groups and batches faster per request (the figures: docs/performance.md)."""


def plain_pass(items: Sequence[Any], max_arms: int) -> PackedRequests | None:
    """The plain pass over `items` (`allocsvc.kernels.request_bytes`): each request that has
    no limits and no robots checked against the schema and packed into the request kernel's
    rows in one compiled call, from its marshal bytes; None for fewer than
    `PLAIN_PASS_MIN_REQUESTS` requests and until that call is compiled.

    A request the pass does not take (marked `PLAIN_NO`) goes `decode_request`.
    """
    if len(items) < PLAIN_PASS_MIN_REQUESTS or not requests_kernel.ready():
        return None
    encoded: list[bytes] = []
    arm_counts: list[int] = []
    for item in items:
        arms = item.get("arms") if type(item) is dict else None
        if type(arms) is list and 0 < len(arms) <= max_arms:
            try:
                encoded.append(marshal.dumps(item, 2))
                arm_counts.append(len(arms))
                continue
            except ValueError:  # not plain data (numpy numbers, say): the general decoder
                pass
        encoded.append(b"")
        arm_counts.append(0)
    return requests_kernel.pack_requests(encoded, arm_counts)


def _plain_entry(
    index: int, item: dict[str, Any], cost_kinds: list[int], default_cross_check: bool
) -> DecodedRequest | None:
    """The `DecodedRequest` of a request the plain pass packed; None if its arm names repeat
    (`decode_request` then says where)."""
    names = tuple([arm["name"] for arm in item["arms"]])
    if len(names) > 1 and len(set(names)) < len(names):
        return None
    raw_options = item.get("options")
    options = (
        _decode_options(raw_options, default_cross_check)
        if raw_options
        else _DEFAULT_OPTIONS[default_cross_check]
    )
    return DecodedRequest(
        index,
        item,
        names,
        tuple([_COST_KIND_NAMES[kind] for kind in cost_kinds]),
        options,
        "required_wrench" in item,
        False,
        timed=raw_options is not None and raw_options.get("deadline_ms") is not None,
    )


def _with_plain_rows(
    decoded: Sequence[DecodedRequest],
    from_plain: Sequence[int],
    plain: PackedRequests,
    values: list[Any],
    arm_values: list[Any],
) -> tuple[list[Any], list[Any]]:
    """The load and arm values of `decoded` in order, the plain pass's rows among the general
    decoder's lists (a payload that mixes the two)."""
    loads: list[Any] = []
    arms: list[Any] = []
    general_load = general_arm = 0
    for entry, index in zip(decoded, from_plain, strict=True):
        n = len(entry.names)
        if index >= 0:
            loads += plain.loads[index].tolist()
            first = int(plain.arm_start[index])
            arms += plain.arms[first : first + n].reshape(-1).tolist()
        else:
            loads += values[general_load : general_load + kernel.LOAD_FIELDS]
            arms += arm_values[general_arm : general_arm + n * kernel.ARM_FIELDS]
            general_load += kernel.LOAD_FIELDS
            general_arm += n * kernel.ARM_FIELDS
    return loads, arms


_LONE_STARTS = {n: np.array([0, n], dtype=np.int64) for n in range(1, 17)}
"""arm_start of a lone request with n arms (read only by the kernel): one array less per call."""


def _as_alloc_error(error: BaseException) -> AllocError:
    """The error to send for `error`, without its traceback.

    A kept traceback holds the frame of `solve_items`, and so the whole payload, in a
    reference cycle that only the cyclic collector frees — which is paused for large payloads.
    """
    if isinstance(error, AllocError):
        error.__traceback__ = None
        return error
    if isinstance(error, RecursionError):
        return TooLarge("request nests too deeply")
    LOG.error("internal error in solve", exc_info=error)
    return InternalError(f"internal error ({type(error).__name__}); see the service log")


def decode_request(
    index: int, item: Any, default_cross_check: bool, max_arms: int
) -> tuple[DecodedRequest, list[Any], list[Any]]:
    """Validate one request and pack its load row and arm rows (`allocsvc.kernels.request_rows`).

    One pass over the parsed JSON: each number is touched once, on its way into a row (the hot
    path of every solve; written for few Python operations per value).

    Raises
    ------
    AllocError
        What the request breaks, with a JSON pointer.
    """
    check_envelope(item)
    arms = item.get("arms")
    if isinstance(arms, (list, tuple)) and len(arms) > max_arms:
        raise TooLarge(f"{len(arms)} arms exceed the cap of {max_arms}", "/arms")
    _validate_solve(item)
    raw_options = item.get("options")
    options = (
        _decode_options(raw_options, default_cross_check)
        if raw_options
        else _DEFAULT_OPTIONS[default_cross_check]
    )
    internal = item.get("internal_wrench")
    n = len(arms)
    if internal is not None and len(internal) != 6 * n:
        raise InvalidRequest(f"must be an array of {6 * n} numbers", "/internal_wrench")
    names: list[str] = []
    kinds: list[str] = []
    arm_rows: list[Any] = []
    has_limits = False
    has_robot = False
    arm_limits: list[Any] | None = None
    for arm_index, arm in enumerate(arms):
        name = arm["name"]
        if name in names:
            raise InvalidRequest(f"arm name {name!r} is used twice", f"/arms/{arm_index}/name")
        names.append(name)
        grapple = arm["grapple"]
        arm_rows += grapple.get("position", _ZERO3)
        arm_rows += grapple.get("orientation", _IDENTITY_QUATERNION)
        cost = arm.get("cost")
        if cost is None:
            kinds.append("identity")
            arm_rows += _IDENTITY6
        elif "diagonal" in cost:
            kinds.append("diagonal")
            d = cost["diagonal"]
            z = 0.0
            arm_rows += (d[0], z, z, z, z, z, z, d[1], z, z, z, z, z, z, d[2], z, z, z,
                         z, z, z, d[3], z, z, z, z, z, z, d[4], z, z, z, z, z, z, d[5])  # fmt: skip
        elif "weight" in cost:
            kinds.append("weight")
            w = cost["weight"]
            z = 0.0
            arm_rows += (w, z, z, z, z, z, z, w, z, z, z, z, z, z, w, z, z, z,
                         z, z, z, w, z, z, z, z, z, z, w, z, z, z, z, z, z, w)  # fmt: skip
        else:
            kinds.append("matrix")
            for matrix_row in cost["matrix"]:
                arm_rows += matrix_row
        arm_rows.append(_FRAME_CODES[arm.get("cost_frame", "task")])
        arm_rows += _ZERO6 if internal is None else internal[6 * arm_index : 6 * arm_index + 6]
        limits = arm.get("limits")
        if limits:
            has_limits = True
            if arm_limits is None:
                arm_limits = [None] * n
            arm_limits[arm_index] = limits
        if not has_robot and "robot" in arm:
            has_robot = True
    robots = None
    limit_spec = None
    if has_robot:
        robots = _robot_codec().decode_arm_robots(arms)
        has_limits = has_limits or (robots is not None and robots.enforcing)
    elif arm_limits is not None:
        limit_spec = request_limit_spec(arm_limits)
    given_h = "required_wrench" in item
    load_row = _load_row(item, given_h, internal is not None, options.return_distribution)
    timed = bool(raw_options) and raw_options.get("deadline_ms") is not None
    entry = DecodedRequest(
        index,
        item,
        tuple(names),
        tuple(kinds),
        options,
        given_h,
        has_limits,
        robots,
        limit_spec,
        timed,
        arm_limits is not None,
    )
    return entry, load_row, arm_rows


def _load_row(
    item: dict[str, Any], given_h: bool, has_internal: bool, wants_distribution: bool
) -> list[Any]:
    """The kernel's load row of a request (defaults as the schema states them)."""
    load = item["load"]
    pose = load.get("pose") or _EMPTY
    twist = load.get("twist") or _EMPTY
    acceleration = load.get("acceleration") or _EMPTY
    inertia = load.get("inertia")
    gravity: Any = _GRAVITY
    task: dict[str, Any] = _EMPTY
    given: dict[str, Any] = _EMPTY
    if given_h:  # gravity and task_wrench are then not used (the schema says so)
        given = item["required_wrench"]
    else:
        gravity = item.get("gravity", _GRAVITY)
        task = item.get("task_wrench") or _EMPTY
    return [
        *pose.get("position", _ZERO3),
        *pose.get("orientation", _IDENTITY_QUATERNION),
        *load.get("com", _ZERO3),
        *twist.get("linear", _ZERO3),
        *twist.get("angular", _ZERO3),
        *acceleration.get("linear", _ZERO3),
        *acceleration.get("angular", _ZERO3),
        load.get("mass", 1.0),
        *(_IDENTITY3 if inertia is None else (*inertia[0], *inertia[1], *inertia[2])),
        *gravity,
        *task.get("force", _ZERO3),
        *task.get("torque", _ZERO3),
        *given.get("force", _ZERO3),
        *given.get("torque", _ZERO3),
        1.0 if given_h else 0.0,
        1.0 if "mass" in load or not given_h else 0.0,
        1.0 if inertia is not None else 0.0,
        1.0 if has_internal else 0.0,
        1.0 if wants_distribution else 0.0,
    ]


_DEFAULT_OPTIONS = {True: SolveOptions(cross_check=True), False: SolveOptions()}
"""The options of a request that states none (frozen: shared)."""


def _decode_options(options: dict[str, Any], default_cross_check: bool) -> SolveOptions:
    if not options:
        return _DEFAULT_OPTIONS[default_cross_check]
    for name in ("solver", "cross_check_solver"):
        if options.get(name) is not None:
            get_solver(options[name])  # a typo is an error even when no solver runs
    cross = options.get("cross_check")
    return SolveOptions(
        method=options.get("method", "auto"),
        solver=options.get("solver"),
        cross_check=default_cross_check if cross is None else bool(cross),
        cross_check_solver=options.get("cross_check_solver"),
        strict=bool(options.get("strict", False)),
        return_distribution=bool(options.get("return_distribution", False)),
        on_infeasible=options.get("on_infeasible", "report"),
    )


_NO_SPECS = np.zeros((0, SPEC_FIELDS))


class _Solved:
    """The kernel's outputs for a payload, with the lists every reply is built from (converted
    once for the whole payload, not per request)."""

    __slots__ = (
        "arm_out", "arms", "loads", "spec_start", "specs", "summary", "summary_rows",
        "wrench_rows",
    )  # fmt: skip

    def __init__(
        self,
        loads: Array,
        arms: Array,
        arm_out: Array,
        summary: Array,
        specs: Array = _NO_SPECS,
        spec_start: Sequence[int] = (),
    ) -> None:
        self.loads = loads
        self.arms = arms
        self.arm_out = arm_out
        self.summary = summary
        self.specs = specs
        """The limited requests' spec rows (`RequestLimitSpec.values`), arm by arm."""
        self.spec_start = spec_start
        """Per request its first row of `specs`."""
        self.wrench_rows = arm_out[:, kernel.ARM_OUT_WRENCH : kernel.ARM_OUT_WRENCH + 6].tolist()
        self.summary_rows = summary[:, : kernel.OUT_STATUS + 1].tolist()


def _refused(solved: _Solved, position: int) -> int | None:
    """The kernel's refusal code for request `position`, None if it solved it."""
    status = int(solved.summary_rows[position][kernel.OUT_STATUS])
    return None if status == kernel.SOLVED else status


_LONE_POSITION = np.zeros(1, dtype=np.int64)
"""The positions of a lone request's cross-check batch (read only by the kernels)."""


def _solve_and_cross_check(
    decoded: Sequence[DecodedRequest],
    loads: Array,
    arms: Array,
    arm_start: NDArray[np.int64],
    late: dict[int, AllocError],
) -> tuple[Array, Array, dict[int, tuple[CrossCheck, str]]]:
    """The request kernel's outputs for every request, with the cross-checks of the plain
    closed forms that ask for the default cross-check solver run in the same compiled call
    where that solver offers one (`allocation.solve_and_cross_check_closed_forms`); by
    position the checks it decided (the others go through `_cross_checks`)."""
    if len(decoded) == 1:  # a lone request (the service's default is cross-checked)
        if _in_one_call(decoded[0], late):
            try:
                lone = solve_and_cross_check_lone(loads, arms)
            except Exception:  # the request is answered as without this call
                LOG.exception("the one-call cross-check of a lone request failed")
                lone = None
            if lone is not None:
                arm_out, summary, check = lone
                return arm_out, summary, {} if check is None else {0: check}
        arm_out, summary = solve_packed(loads, arms, arm_start)
        return arm_out, summary, {}
    positions = [position for position, entry in enumerate(decoded) if _in_one_call(entry, late)]
    if positions:
        variables = [6 * len(decoded[position].names) for position in positions]
        try:
            run = solve_and_cross_check_closed_forms(loads, arms, arm_start, positions, variables)
        except AllocError:
            run = None  # no solver for the cross-check: each reply raises it (`_cross_checks`)
        except Exception:  # the requests are answered as without this call
            LOG.exception("the one-call cross-check of %d requests failed", len(positions))
            run = None
        if run is not None:
            return run
    arm_out, summary = solve_packed(loads, arms, arm_start)
    return arm_out, summary, {}


def _in_one_call(entry: DecodedRequest, late: dict[int, AllocError]) -> bool:
    """True if a request's cross-check runs in the request kernel's own call: cross-checked by
    the default solver, answered by the closed form (no limits, no ``method: qp``, no robots)
    and not late."""
    return (
        entry.options.cross_check
        and entry.options.cross_check_solver is None
        and not entry.needs_solver
        and entry.robots is None
        and entry.item_index not in late
    )


def _cross_checks(
    decoded: Sequence[DecodedRequest],
    solved: _Solved,
    arm_start: NDArray[np.int64],
    late: dict[int, AllocError],
    checks: dict[int, tuple[CrossCheck, str]],
) -> dict[int, tuple[CrossCheck, str]]:
    """`checks` with the cross-checks of every other request the closed form answers, by
    position: one `cross_check_closed_forms` call per cross-check solver named (the default's
    for most).

    A request whose solver name is refused is left out: its own reply raises that error. A
    group whose batch fails otherwise is left out too: each of its requests is then
    cross-checked alone (`_closed_form_reply`), so each gets its own reply or its own error.
    """
    groups: dict[str | None, list[int]] = {}
    for position, entry in enumerate(decoded):
        if (
            entry.options.cross_check
            and position not in checks
            and (not entry.needs_solver or _effort_only(entry))
            and entry.item_index not in late
            and solved.summary_rows[position][kernel.OUT_STATUS] == kernel.SOLVED
        ):
            groups.setdefault(entry.options.cross_check_solver, []).append(position)
    for solver, positions in groups.items():
        chosen = _LONE_POSITION if positions == [0] else np.array(positions, dtype=np.int64)
        batch = EqualityBatch(
            solved.loads, solved.arms, solved.arm_out, solved.summary, arm_start, chosen
        )
        try:
            answers = cross_check_closed_forms(batch, solver)
        except AllocError:
            continue  # each request's reply raises it (a solver named but not installed)
        except Exception:  # a failed group must not take its replies with it
            LOG.exception("the cross-check of a group of %d requests failed", len(positions))
            continue  # each request is cross-checked alone, and gets its own answer or error
        checks.update(zip(positions, answers, strict=True))
    return checks


def _answer(
    entry: DecodedRequest,
    solved: _Solved,
    position: int,
    first: int,
    checks: dict[int, tuple[CrossCheck, str]] | None = None,
    received_at: float | None = None,
) -> dict[str, Any]:
    """The reply to request `position` of the kernel's run (or the error it must get); its arms
    are rows first:first + n; `checks` holds cross-checks already run (`_cross_checks`);
    `received_at` for ``options.deadline_ms`` (checked between the limits' solver stages)."""
    last = first + len(entry.names)
    summary = solved.summary_rows[position]
    if summary[kernel.OUT_STATUS] != kernel.SOLVED:
        raise refusal(entry, solved.arms[first:last], solved.summary[position])
    try:
        robots = None
        if entry.robots is not None:
            robots = _robot_arms(
                entry, solved.arms[first:last], solved.arm_out[first:last],
                solved.loads[position], solved.summary[position],
            )  # fmt: skip
        if entry.needs_solver:
            limit_spec = entry.limit_spec
            if (
                limit_spec is not None
                and entry.options.method == "auto"
                and not entry.options.cross_check
            ):
                settled = _settled_by_rows(
                    entry, solved, position, first, last, limit_spec, received_at
                )
                if settled is not None:
                    return settled
            summary_row = solved.summary[position]
            arm_out = solved.arm_out[first:last]
            # Only robots' effort limits: the closed form answers whenever it keeps every joint
            # within them, cross-checked or not (its cross-check is then the equality QP's);
            # their constraints come straight from the packed effort rows, and the limits
            # problem is built only when the closed form breaks one.
            effort_only = robots is not None and not entry.arm_limited
            standing = None
            constraints: Callable[[], LimitConstraints] | None = None
            if entry.options.method == "auto" and (
                (effort_only and entry.has_limits)
                or (not entry.options.cross_check and entry.arm_limited)
            ):
                # The limits' fast path on the kernel's φ, before any AllocationProblem: a
                # closed form within every limit is the constrained optimum. The limits are
                # decoded in one pass into packed rows; a solver the request names is refused
                # as `allocate_with_limits` refuses it.
                if effort_only and robots is not None:
                    # The robot kernel measured φ against the effort rows (`fast_path`'s test).
                    solver_chain(False, entry.options.solver)
                    standing = robots.standing
                    constraints = robots.effort_constraints
                else:
                    rows = _limit_rows(entry, arm_out, summary_row, robots)
                    solver_chain(rows.has_cones, entry.options.solver)
                    standing, constraints = rows.standing()
            answer = None
            if standing is None and constraints is not None and rows_route_allowed(entry.options):
                # A linear QP: solved, certified and checked from the rows in one call; what
                # that does not settle goes to `allocate` below, as it always did.
                has_internal = bool(solved.loads[position, kernel.LOAD_HAS_INTERNAL] != 0.0)
                if effort_only and robots is not None:  # the robot kernel's rows as they are
                    answer = robots.answer_from_rows(
                        solved.arms[first:last], arm_out, summary_row, has_internal
                    )
                else:
                    limited = constraints()
                    if not limited.has_cones:
                        answer = answer_from_rows(
                            limited, solved.arms[first:last], arm_out, summary_row, has_internal
                        )
            at_closed_form = standing is not None
            wrenches = None if answer is None else answer.phi.reshape(-1, 6)
            if standing is not None:
                check = None if checks is None or not effort_only else checks.get(position)
                reply = _closed_form_reply(entry, solved, position, first, last, standing, check)
            elif answer is not None:
                reply = _row_answer_reply(entry, solved, position, answer)
            else:
                reply = _allocated_reply(entry, solved, position, first, last, robots, received_at)
        else:
            at_closed_form, wrenches = True, None
            check = None if checks is None else checks.get(position)
            reply = _closed_form_reply(entry, solved, position, first, last, None, check)
        if robots is not None:
            robots.annotate(reply, entry.names, at_closed_form, wrenches)
        return reply
    except OutOfRange as error:
        raise locate_out_of_range(error, entry.given_h) from None


def _allocated_reply(
    entry: DecodedRequest,
    solved: _Solved,
    position: int,
    first: int,
    last: int,
    robots: Any = None,
    received_at: float | None = None,
    rows_tried: bool = False,
) -> dict[str, Any]:
    """The reply of a request that `allocsvc.allocation.allocate` answers: its
    `AllocationProblem` from the kernel's arrays and its limits decoded as `ArmLimits`; a
    limited one's solver stages each check the request's deadline first. `rows_tried`: the
    rows route has not settled it already (`allocate_with_limits` does not try it again)."""
    summary_row = solved.summary[position]
    arm_out = solved.arm_out[first:last]
    h = summary_row[kernel.OUT_REQUIRED_WRENCH : kernel.OUT_REQUIRED_WRENCH + 6]
    limits = _limits(entry, arm_out, summary_row, robots)
    problem = _problem(entry, solved.arms[first:last], arm_out, h, limits)
    if problem.has_limits:
        checkpoint = deadline_checker(entry.raw, received_at)
        allocation = allocate_with_limits(
            problem, entry.options, checkpoint=checkpoint, rows_first=not rows_tried
        )
    else:
        allocation = allocate(problem, entry.options)
    if allocation.status == "infeasible" and entry.options.strict:
        raise Infeasible("no wrench distribution satisfies B·φ = h and the limits")
    return encode_solve(entry.raw, entry.names, allocation)


def _settled_by_rows(
    entry: DecodedRequest,
    solved: _Solved,
    position: int,
    first: int,
    last: int,
    limit_spec: RequestLimitSpec,
    received_at: float | None = None,
) -> dict[str, Any] | None:
    """The reply of a limited request (method auto, no cross-check, no robots) from one
    compiled call on its spec rows (`row_program.solve_request_limits`): the closed form
    within every limit, or the QP solved from the rows when the request may take that route
    (`rows_route_allowed`), or else `allocate`'s answer. None without DAQP's C entry (the rows are
    then built by `LimitRowBuilder`)."""
    if limit_spec.error is not None:
        raise limit_spec.error
    options = entry.options
    solver_chain(limit_spec.has_cones, options.solver)  # a solver that cannot take the limits
    arms, arm_out, specs = solved.arms, solved.arm_out, solved.specs
    if last - first != arms.shape[0]:  # one request of several: its rows
        spec_row = solved.spec_start[position]
        arms, arm_out = arms[first:last], arm_out[first:last]
        specs = specs[spec_row : spec_row + last - first]
    settled = settle_request_limits(
        arms, arm_out, solved.summary[position], entry.raw.get("internal_wrench") is not None,
        specs, limit_spec.blocks, limit_spec.block_start, rows_route_allowed(options),
    )  # fmt: skip
    if settled is None:
        return None
    if settled.verdict == STANDS:
        active = _label_names(settled.labels, last - first, limit_spec.block_names)
        return _closed_form_reply(entry, solved, position, first, last, active)
    phi = settled.phi
    if phi is not None:
        rows = [phi[i : i + 6] for i in range(0, len(phi), 6)]
        active = _label_names(settled.labels, last - first, limit_spec.block_names)
        return _rows_reply(entry, solved, position, rows, settled.cost, settled.residual, active)
    return _allocated_reply(entry, solved, position, first, last, None, received_at, True)


def _label_names(
    labels: list[list[int]], n_arms: int, block_names: Sequence[str]
) -> Sequence[Sequence[str]]:
    """Per arm the names of the limits of `labels` ((arm, name code) pairs, in row order), each
    name once per arm."""
    if not labels:
        return ((),) * n_arms
    names: list[list[str]] = [[] for _ in range(n_arms)]
    for arm, code in labels:
        name = NAMES[code] if code < BLOCK_CODES else block_names[code - BLOCK_CODES]
        arm_names = names[arm]
        if name not in arm_names:
            arm_names.append(name)
    return names


def _effort_only(entry: DecodedRequest) -> bool:
    """True if a request's only limits are its robots' effort limits and the closed form may
    answer it (method auto): its cross-check, should the closed form keep every joint within
    them, is the equality QP's, so it joins the payload's batched cross-checks
    (`_cross_checks`; unused when the closed form breaks a limit)."""
    return entry.robots is not None and entry.options.method == "auto" and not entry.arm_limited


def _row_answer_reply(
    entry: DecodedRequest, solved: _Solved, position: int, answer: RowAnswer
) -> dict[str, Any]:
    """The reply of a request solved from its rows (`answer_from_rows`): `_rows_reply`."""
    return _rows_reply(
        entry, solved, position, answer.phi.reshape(-1, 6).tolist(), answer.cost,
        answer.residual, answer.active,
    )  # fmt: skip


def _rows_reply(
    entry: DecodedRequest,
    solved: _Solved,
    position: int,
    wrench_rows: list[list[float]],
    cost: float,
    residual: float,
    active: Sequence[Sequence[str]],
) -> dict[str, Any]:
    """The reply of a request solved from its rows (per arm [f; t], task axes; φᵀCφ; max|Bφ −
    h|; per arm its active limits): the fields of `encode_solve` for the `Allocation` that
    `allocate_with_limits` makes of the same certified DAQP answer."""
    summary = solved.summary_rows[position]
    h_row = summary[kernel.OUT_REQUIRED_WRENCH : kernel.OUT_REQUIRED_WRENCH + 6]
    warnings: list[dict[str, Any]] = []
    # A cheap filter first, as for the closed form; `accuracy_diagnostics` decides.
    if summary[kernel.OUT_CONDITION_BOUND] > ILL_CONDITIONED_THRESHOLD or (
        residual > RELATIVE_RESIDUAL_THRESHOLD * max(map(abs, h_row))
    ):
        m = solved.summary[position, kernel.OUT_M : kernel.OUT_M + 36].reshape(6, 6)
        h = np.array(h_row)
        warnings = encode_warnings(accuracy_diagnostics(residual, h, scaled_condition_number(m)))
    reply = solve_reply(
        entry.raw, "optimal", "daqp", entry.names, wrench_rows, h_row, finite_cost(cost),
        residual,
    )  # fmt: skip
    reply["active_limits"] = [
        {"name": name, "limits": list(limits)}
        for name, limits in zip(entry.names, active, strict=True)
    ]
    reply["warnings"] = warnings
    return reply


def _robot_arms(
    entry: DecodedRequest, arms: Array, arm_out: Array, load_row: Array, summary_row: Array
) -> Any:
    """The request's `allocsvc.codec.robot.RobotArms` (its robots at the closed form φ), from
    the request kernel's rows of this request. The robots weigh under the request's gravity:
    the load row's, unless ``required_wrench`` replaced the load's dynamics (the row then
    holds the default)."""
    codec = _robot_codec()
    gravity = (
        codec.request_gravity(entry.raw)
        if entry.given_h
        else load_row[kernel.LOAD_GRAVITY : kernel.LOAD_GRAVITY + 3]
    )
    return codec.RobotArms(entry.robots, arms, arm_out, load_row, summary_row, gravity)


_ROBOT_CODEC: list[Any] = []


def _robot_codec() -> Any:
    """`allocsvc.codec.robot`, imported at the first request with a robot (kept: an import
    statement on every request costs more than the lookup)."""
    if not _ROBOT_CODEC:
        from . import robot

        _ROBOT_CODEC.append(robot)
    return _ROBOT_CODEC[0]


def _limits(
    entry: DecodedRequest, arm_out: Array, summary_row: Array, robots: Any = None
) -> tuple[ArmLimits | None, ...] | None:
    """Per arm its decoded `ArmLimits` (None for an arm without), task axes from the kernel's
    rotations; with `robots` (`allocsvc.codec.robot.RobotArms`) their effort limits join.
    None when the request has no limits."""
    if not entry.has_limits:
        return None
    from .limits import decode_arm_limits

    rotation_load = summary_row[kernel.OUT_LOAD_ROTATION : kernel.OUT_LOAD_ROTATION + 9]
    limits = tuple(
        decode_arm_limits(
            arm.get("limits"),
            arm_out[
                index, kernel.ARM_OUT_GRAPPLE_ROTATION : kernel.ARM_OUT_GRAPPLE_ROTATION + 9
            ].reshape(3, 3),
            rotation_load.reshape(3, 3),
            f"/arms/{index}/limits",
        )
        for index, arm in enumerate(entry.raw["arms"])
    )
    if robots is not None:
        limits = robots.with_effort_limits(limits)
    return limits  # type: ignore[no-any-return]


def _limit_rows(
    entry: DecodedRequest, arm_out: Array, summary_row: Array, robots: Any = None
) -> LimitRowBuilder:
    """Every arm's limits (with `robots`' effort rows) packed for the compiled row builder in
    one pass (`allocsvc.codec.limits.decode_limit_rows`), task axes from the kernel's
    rotations."""
    return decode_limit_rows(entry.raw["arms"], arm_out, summary_row, robots)


def _problem(
    entry: DecodedRequest,
    arms: Array,
    arm_out: Array,
    h: Array,
    limits: Sequence[ArmLimits | None] | None,
) -> AllocationProblem:
    """The `AllocationProblem` of a request, from the kernel's arrays (task axes) and its
    decoded limits (`_limits`)."""
    internal = entry.raw.get("internal_wrench")
    return AllocationProblem(
        grasp_blocks=grasp_blocks(
            arm_out[:, kernel.ARM_OUT_LEVER : kernel.ARM_OUT_LEVER + 3], np.zeros(3)
        ),
        cost_blocks=arm_out[:, kernel.ARM_OUT_COST : kernel.ARM_OUT_COST + 36].reshape(-1, 6, 6),
        required_wrench=h.copy(),
        arm_names=entry.names,
        internal_wrench=None
        if internal is None
        else arms[:, kernel.ARM_INTERNAL : kernel.ARM_INTERNAL + 6].reshape(-1).copy(),
        limits=None if limits is None else tuple(limits),
    )


def _closed_form_reply(
    entry: DecodedRequest,
    solved: _Solved,
    position: int,
    first: int,
    last: int,
    active: Sequence[Sequence[str]] | None = None,
    checked: tuple[CrossCheck, str] | None = None,
) -> dict[str, Any]:
    """The reply of a request answered by the closed form (eq. 24b): without limits, or with
    limits it satisfies (`active`: per arm the limits it touches); `checked`: its cross-check
    and status when already run for the payload (`_cross_checks`).

    Built from the kernel's lists in one pass (the hot path's reply), its fields by
    `solve_reply` as every solve reply's.
    """
    options = entry.options
    summary = solved.summary_rows[position]
    h_row = summary[kernel.OUT_REQUIRED_WRENCH : kernel.OUT_REQUIRED_WRENCH + 6]
    residual = summary[kernel.OUT_RESIDUAL]
    warnings: list[dict[str, Any]] = []
    # A cheap filter first (most answers owe no warning); `accuracy_diagnostics` decides.
    if summary[kernel.OUT_CONDITION_BOUND] > ILL_CONDITIONED_THRESHOLD or (
        residual > RELATIVE_RESIDUAL_THRESHOLD * max(map(abs, h_row))
    ):
        m = solved.summary[position, kernel.OUT_M : kernel.OUT_M + 36].reshape(6, 6)
        warnings = encode_warnings(
            accuracy_diagnostics(residual, np.array(h_row), scaled_condition_number(m))
        )
    status = "optimal"
    check: CrossCheck | None = None
    if checked is not None:
        check, status = checked
    elif options.cross_check:
        wrenches = solved.arm_out[first:last, kernel.ARM_OUT_WRENCH : kernel.ARM_OUT_WRENCH + 6]
        check, status = cross_check_equality_program(
            equality_program(solved, position, first, last),
            wrenches.reshape(-1),
            options.cross_check_solver,
        )
    reply = solve_reply(
        entry.raw, status, "closed_form", entry.names, solved.wrench_rows[first:last], h_row,
        summary[kernel.OUT_COST], residual,
    )  # fmt: skip
    if check is not None:
        reply["cross_check"] = encode_cross_check(check)
    if active is not None:
        reply["active_limits"] = [
            {"name": name, "limits": list(limits)}
            for name, limits in zip(entry.names, active, strict=True)
        ]
    reply["warnings"] = warnings
    if options.return_distribution:
        distribution = solved.arm_out[
            first:last, kernel.ARM_OUT_DISTRIBUTION : kernel.ARM_OUT_DISTRIBUTION + 36
        ]
        reply["distribution"] = distribution.reshape(-1, 6).tolist()
    return reply


def equality_program(solved: _Solved, position: int, first: int, last: int) -> EqualityRows:
    """The equality QP of request `position` (arms first:last) as the kernel's arrays: P = 2C,
    q = −2C·φ_int, A = B, b = h, task axes (`solve_program` builds it from them)."""
    has_internal = bool(solved.loads[position, kernel.LOAD_HAS_INTERNAL] != 0.0)
    h = solved.summary[position, kernel.OUT_REQUIRED_WRENCH : kernel.OUT_REQUIRED_WRENCH + 6]
    return EqualityRows(solved.arms, solved.arm_out, first, last, has_internal, h)


def refusal(entry: DecodedRequest, arms: Array, summary_row: Array) -> AllocError:
    """The error of a request the kernel refused, pointing at the field to blame."""
    status = int(summary_row[kernel.OUT_STATUS])
    arm = int(summary_row[kernel.OUT_STATUS_ARM])
    field = int(summary_row[kernel.OUT_STATUS_FIELD])
    arm_path = f"/arms/{arm}"
    blame_h = "/required_wrench" if entry.given_h else "/load"
    if status == kernel.NON_FINITE_LOAD:
        path = _LOAD_FIELD_PATHS[0][1]
        for start, where in _LOAD_FIELD_PATHS:
            if field >= start:
                path = where
        if path == "/load/mass":
            return InvalidRequest("mass must be a finite number > 0 [kg]", path)
        if path == "/load/inertia":
            return InvalidRequest("inertia about the CoM must be finite", path)
        return InvalidRequest("numbers must be finite", path)
    if status == kernel.NON_FINITE_ARM:
        if field < kernel.ARM_QUATERNION:
            return InvalidRequest("numbers must be finite", arm_path + "/grapple/position")
        if field < kernel.ARM_COST:
            return InvalidRequest("numbers must be finite", arm_path + "/grapple/orientation")
        if field < kernel.ARM_COST_FRAME:
            return _cost_error(entry.cost_kinds[arm], arm_path + "/cost", finite=False)
        return InvalidRequest("numbers must be finite", "/internal_wrench")
    if status == kernel.LOAD_QUATERNION_NOT_UNIT:
        quaternion = (entry.raw["load"].get("pose") or _EMPTY).get("orientation")
        return _not_unit(quaternion, "/load/pose/orientation")
    if status == kernel.ARM_QUATERNION_NOT_UNIT:
        quaternion = entry.raw["arms"][arm]["grapple"].get("orientation")
        return _not_unit(quaternion, arm_path + "/grapple/orientation")
    if status == kernel.MASS_NOT_POSITIVE:
        return InvalidRequest("mass must be a finite number > 0 [kg]", "/load/mass")
    if status == kernel.INERTIA_NOT_SPD:
        return InvalidRequest(
            "inertia about the CoM must be symmetric positive definite", "/load/inertia"
        )
    if status == kernel.COST_NOT_SPD:
        return _cost_error(entry.cost_kinds[arm], arm_path + "/cost", finite=True)
    if status == kernel.REQUIRED_WRENCH_OVERFLOW:
        return OutOfRange(
            "the required wrench overflows the floating-point range", "required_wrench", blame_h
        )
    if status == kernel.DISTRIBUTION_SINGULAR:
        return OutOfRange(
            "M = B C^-1 B^T is numerically singular: the lever arms or the costs span more "
            "than floating-point precision",
            "distribution",
            "/arms",
        )
    if status == kernel.WRENCH_OVERFLOW:
        return OutOfRange("the wrenches overflow the floating-point range", "wrenches", blame_h)
    if status == kernel.COST_OVERFLOW:
        return OutOfRange(
            "the cost phi^T C phi overflows the floating-point range: the required wrench and "
            "the costs are too large together; state them in other units",
            "cost",
            blame_h,
        )
    return InternalError(f"the request kernel returned an unknown status {status}")


def _cost_error(kind: str, path: str, finite: bool) -> InvalidRequest:
    if kind == "weight":
        return InvalidRequest("weight must be a finite number > 0", path + "/weight")
    if kind == "diagonal":
        if not finite:
            return InvalidRequest("numbers must be finite", path + "/diagonal")
        return InvalidRequest("every diagonal entry must be > 0", path + "/diagonal")
    if not finite:
        return InvalidRequest("cost matrix must be finite", path + "/matrix")
    return InvalidRequest("cost matrix must be symmetric positive definite", path + "/matrix")


def _not_unit(quaternion: Any, path: str) -> InvalidRequest:
    norm = math.sqrt(sum(float(value) * float(value) for value in quaternion))  # inf, not raise
    return InvalidRequest(
        f"quaternion [x, y, z, w] must have unit norm (|q| = {norm:.9g}, "
        f"tolerance {QUATERNION_NORM_TOLERANCE:g})",
        path,
    )


def locate_out_of_range(error: OutOfRange, given_h: bool) -> OutOfRange:
    """Point an `OutOfRange` from the core at the request field to blame.

    The distribution D depends on the arms only (lever arms and costs, through M); the
    wrenches and their cost on h as well — the load's dynamics, or ``required_wrench`` when the
    request gives h itself.
    """
    if error.path is None:
        if error.quantity == "distribution":
            error.path = "/arms"
        else:
            error.path = "/required_wrench" if given_h else "/load"
    return error


def _finite_or_none(value: float | None) -> float | None:
    return None if value is None or not math.isfinite(value) else float(value)


def encode_cross_check(check: CrossCheck) -> dict[str, Any]:
    """The reply's ``cross_check`` object."""
    return {
        "solver": check.solver,
        "max_abs_diff": _finite_or_none(check.max_abs_diff),
        "tolerance": check.tolerance,
        "agrees": check.agrees,
    }


def solve_reply(
    raw: dict[str, Any],
    status: str,
    method: str,
    names: Sequence[str],
    wrench_rows: list[list[float]] | None,
    required_wrench_row: list[float],
    cost: float | None,
    residual: float | None,
) -> dict[str, Any]:
    """The fields every solve reply starts with, from plain numbers.

    Parameters
    ----------
    raw
        The request (for ``id``).
    wrench_rows
        Per arm [f; t] (task axes, arm on load at the grapple origin) [N, N m], or None when
        there is no answer (``arms`` is then empty).
    required_wrench_row
        h = [force; torque] at the CoM, task axes [N, N m].
    """
    reply = envelope(raw)
    reply["status"] = status
    reply["method"] = method
    reply["arms"] = (
        []
        if wrench_rows is None
        else [
            {"name": name, "force": row[:3], "torque": row[3:]}
            for name, row in zip(names, wrench_rows, strict=True)
        ]
    )
    reply["required_wrench"] = {
        "force": required_wrench_row[:3],
        "torque": required_wrench_row[3:],
    }
    reply["cost"] = _finite_or_none(cost)
    reply["residual"] = _finite_or_none(residual)
    return reply


def encode_warnings(diagnostics: Sequence[Diagnostic]) -> list[dict[str, Any]]:
    """The reply's ``warnings``."""
    return [
        {
            "code": d.code,
            "message": d.message,
            **(
                {"condition_number": _finite_or_none(d.condition_number)}
                if d.condition_number is not None
                else {}
            ),
        }
        for d in diagnostics
    ]


def encode_solve(
    raw: dict[str, Any], names: Sequence[str], allocation: Allocation
) -> dict[str, Any]:
    """The reply object of one solved request (docs/design.md §4, solve.reply.schema.json)."""
    reply = solve_reply(
        raw,
        allocation.status,
        allocation.method,
        names,
        None if allocation.wrenches is None else np.asarray(allocation.wrenches).tolist(),
        np.asarray(allocation.required_wrench, dtype=float).tolist(),
        allocation.cost,
        allocation.residual,
    )
    if allocation.cross_check is not None:
        reply["cross_check"] = encode_cross_check(allocation.cross_check)
    if allocation.active_limits is not None:
        reply["active_limits"] = [
            {"name": name, "limits": list(active)}
            for name, active in zip(names, allocation.active_limits, strict=True)
        ]
    if allocation.unallocated_wrench is not None:
        reply["unallocated_wrench"] = encode_wrench(allocation.unallocated_wrench)
    reply["warnings"] = encode_warnings(allocation.diagnostics)
    if allocation.distribution is not None:
        reply["distribution"] = np.asarray(allocation.distribution).tolist()
    return reply


def problem_of(request: dict[str, Any]) -> tuple[AllocationProblem, SolveOptions]:
    """The `AllocationProblem` and options of one valid solve request (library and tests).

    Raises
    ------
    AllocError
        The error the service would send for this request.
    """
    entry, load_row, arm_rows = decode_request(0, request, False, 1 << 30)
    try:
        np.array(load_row + arm_rows, dtype=float)
    except (OverflowError, TypeError, ValueError):
        raise InvalidRequest("numbers must be finite and within the float64 range") from None
    loads = np.array(load_row, dtype=float).reshape(1, kernel.LOAD_FIELDS)
    arms = np.array(arm_rows, dtype=float).reshape(-1, kernel.ARM_FIELDS)
    arm_out, summary = solve_packed(loads, arms, np.array([0, len(entry.names)]))
    if int(summary[0, kernel.OUT_STATUS]) != kernel.SOLVED:
        raise refusal(entry, arms, summary[0])
    h = summary[0, kernel.OUT_REQUIRED_WRENCH : kernel.OUT_REQUIRED_WRENCH + 6]
    robots = None
    if entry.robots is not None:
        robots = _robot_arms(entry, arms, arm_out, loads[0], summary[0])
    limits = _limits(entry, arm_out, summary[0], robots)
    return _problem(entry, arms, arm_out, h, limits), entry.options
