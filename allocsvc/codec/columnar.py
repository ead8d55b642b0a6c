"""Columnar solve batches: the checks every ``.npz`` input gets, and the service's ``.npz`` replies.

One batch of K problems with n arms each, as arrays (``schemas/columnar.md`` states
the layout): ``grapple_positions`` (K, n, 3) and ``com`` (K, 3) in task coordinates [m],
``required_wrench`` (K, 6) at the CoM in task axes [N, N m], optional ``cost_diagonal``
(K, n, 6) in task axes. The answer: ``wrenches`` (K, n, 6) in solve's convention (arm on load,
grapple origin, task axes), ``residual`` (K,) = max|B·φ − h| and ``status`` (K,) per problem.

The CLI (``allocsvc solve IN.npz``) and the service (a query with the encoding
`NPZ_ENCODING` on ``<prefix>/solve``) share `checked_arrays` and `blame_non_finite`, so a bad
array gets the same error naming it on either path; the service solves with the compiled batched
kernel (`allocsvc.kernels.batched`, both cores, GIL released) and writes the reply once.
Only numpy, the ``.npz`` module and the errors are imported at module load: the CLI's lean
columnar entry point imports this module.
"""

from __future__ import annotations

import io
import logging
import zipfile
from collections.abc import Callable
from typing import Any, NamedTuple

import numpy as np

from ..errors import AllocError, InternalError, InvalidRequest, TooLarge
from ..tolerances import RELATIVE_RESIDUAL_THRESHOLD
from .columnar_decompose import (
    DECOMPOSE_ENTRIES_PER_ARM,
    check_decompose_names,
    decompose_columnar,
)
from .npz import (
    ColumnarError,
    PreparedNpz,
    array_named,
    check_names,
    npz_bytes,
    read_npy_header,
    read_npz,
)

LOG = logging.getLogger("allocsvc")

NPZ_ENCODING = "application/x-npz"
"""The Zenoh encoding of a columnar request and of its reply."""

OUTPUT_ARRAYS: tuple[str, ...] = ("wrenches", "residual", "status")
"""The arrays of a columnar answer, in their order."""

STATUS_OPTIMAL = 0
"""The problem is solved and its residual is within `RELATIVE_RESIDUAL_THRESHOLD` of max|h|."""

STATUS_INACCURATE = 1
"""Solved, but max|B·φ − h| exceeds `RELATIVE_RESIDUAL_THRESHOLD` · max|h| (1 when h = 0): the
JSON reply to the same problem would carry an ``ill_conditioned`` warning. The wrenches are
the closed form's answer; the residual says how far it is off."""

STATUS_DTYPE = np.int8

MAX_ITEM_BYTES = 16
"""Largest size of one entry of a real dtype (``longdouble``) [bytes]."""

MEMBER_OVERHEAD_BYTES = 1 << 16
"""What a member may hold beside its entries (the ``.npy`` header) [bytes]."""


def checked_arrays(
    arrays: dict[str, np.ndarray], check_costs: bool = True
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray | None]:
    """The input arrays as C-contiguous float64 with consistent shapes (copied only if not
    already so), their names, dtypes and shapes checked.

    Parameters
    ----------
    arrays
        The input arrays by name (module docstring).
    check_costs
        Check that every cost entry is > 0 here (one pass); False for a caller whose solve
        checks them slice by slice.

    Raises
    ------
    ColumnarError
        Naming the array that is missing, unknown, of a non-real dtype, of a wrong shape, or
        (with `check_costs`) the cost diagonal if an entry is not > 0.
    """
    from ..kernels.batched import check_batch

    load_state = check_input_names(arrays)
    for name, array in arrays.items():
        if not (np.issubdtype(array.dtype, np.floating) or np.issubdtype(array.dtype, np.integer)):
            raise ColumnarError(f"{name} must hold real numbers, not {array.dtype}", name)
    if load_state and "required_wrench" in arrays:
        raise ColumnarError(
            f"give required_wrench or the load state ({', '.join(load_state)}), not both",
            load_state[0],
        )
    h = arrays.get("required_wrench")
    if h is None:
        positions = arrays["grapple_positions"]
        if positions.ndim == 3:
            h = required_wrench_of_load_state(arrays, positions.shape[0])
        else:  # no K to shape the load state by: check_batch refuses grapple_positions first
            h = np.zeros((1, 6))
    try:
        return check_batch(
            arrays["grapple_positions"],
            arrays["com"],
            h,
            arrays.get("cost_diagonal"),
            check_costs=check_costs,
        )
    except ValueError as exc:
        raise ColumnarError(str(exc), array_named(str(exc))) from None


LOAD_STATE_COLUMNS: dict[str, tuple[int, ...]] = {
    "mass": (),
    "inertia": (3, 3),
    "orientation": (4,),
    "com_acceleration": (3,),
    "angular_velocity": (3,),
    "angular_acceleration": (3,),
    "gravity": (3,),
    "task_wrench": (6,),
}
"""The load-state arrays that stand for ``required_wrench`` (h from the dynamics, eq. 6), with
the shape of one problem's entry; ``gravity`` may also be one (3,) vector for every problem.
Their places in the request kernel's load row are filled in by `required_wrench_of_load_state`."""


LOAD_STATE_ENTRIES = sum(int(np.prod(shape)) for shape in LOAD_STATE_COLUMNS.values())
"""Numbers per problem in the load-state arrays (gravity counted per problem)."""


def check_input_names(arrays: dict[str, Any]) -> list[str]:
    """Check the names of a columnar request (`allocsvc.codec.npz.check_names`), the load-state
    arrays standing for ``required_wrench``; return the load-state names present.

    Raises
    ------
    ColumnarError
        Naming an unknown array, or a missing required one.
    """
    load_state = [name for name in LOAD_STATE_COLUMNS if name in arrays]
    named = {name: value for name, value in arrays.items() if name not in load_state}
    check_names({**named, "required_wrench": None} if load_state else named)
    return load_state


def required_wrench_of_load_state(arrays: dict[str, np.ndarray], k: int) -> np.ndarray:
    """h (K, 6) at the CoM in task axes [N, N m] from the load-state arrays (eq. 6).

    The request kernel computes it, exactly as for a JSON request stating the same load
    (`allocsvc.kernels.request_rows`: one load row per problem, one placeholder arm), and checks
    what it checks there: finite numbers, mass > 0, SPD inertia, unit quaternions.

    Raises
    ------
    ColumnarError
        Naming the array of a wrong shape or dtype, or the first problem it refuses.
    """
    from ..kernels import request_rows as rows
    from ..kernels.requests import solve_packed

    if "mass" not in arrays:
        raise ColumnarError("give required_wrench or the load state with its mass", "mass")
    places = {
        "mass": rows.LOAD_MASS,
        "inertia": rows.LOAD_INERTIA,
        "orientation": rows.LOAD_QUATERNION,
        "com_acceleration": rows.LOAD_ACCELERATION,
        "angular_velocity": rows.LOAD_ANGULAR_VELOCITY,
        "angular_acceleration": rows.LOAD_ANGULAR_ACCELERATION,
        "gravity": rows.LOAD_GRAVITY,
        "task_wrench": rows.LOAD_TASK_WRENCH,
    }
    loads = np.zeros((k, rows.LOAD_FIELDS))
    loads[:, rows.LOAD_QUATERNION + 3] = 1.0  # identity orientation
    loads[:, rows.LOAD_INERTIA : rows.LOAD_INERTIA + 9] = np.eye(3).reshape(9)
    loads[:, rows.LOAD_GRAVITY + 2] = -9.81
    loads[:, rows.LOAD_HAS_MASS] = 1.0
    loads[:, rows.LOAD_HAS_INERTIA] = 1.0 if "inertia" in arrays else 0.0
    for name, place in places.items():
        if name not in arrays:
            continue
        entry = LOAD_STATE_COLUMNS[name]
        array = np.asarray(arrays[name], dtype=np.float64)
        if name == "gravity" and array.shape == (3,):
            array = np.broadcast_to(array, (k, 3))
        if array.shape != (k, *entry):
            expected = ", ".join(str(d) for d in (k, *entry))
            raise ColumnarError(f"{name} must have shape ({expected}), not {array.shape}", name)
        loads[:, place : place + max(1, int(np.prod(entry)))] = array.reshape(k, -1)
    arms = np.zeros((k, rows.ARM_FIELDS))  # one arm at the CoM, identity cost: B = I, φ = h
    arms[:, rows.ARM_QUATERNION + 3] = 1.0
    arms[:, rows.ARM_COST : rows.ARM_COST + 36] = np.eye(6).reshape(36)
    arms[:, rows.ARM_COST_FRAME] = rows.COST_FRAME_TASK
    _, summary = solve_packed(loads, arms, np.arange(k + 1, dtype=np.int64))
    refused = np.flatnonzero(summary[:, rows.OUT_STATUS] != rows.SOLVED)
    if refused.size:
        index = int(refused[0])
        status = int(summary[index, rows.OUT_STATUS])
        field = int(summary[index, rows.OUT_STATUS_FIELD])
        name = next(
            (n for n, place in sorted(places.items(), key=lambda item: -item[1]) if field >= place),
            "mass",
        )
        reasons = {
            rows.NON_FINITE_LOAD: (name, "is not finite"),
            rows.LOAD_QUATERNION_NOT_UNIT: ("orientation", "is not a unit quaternion [x, y, z, w]"),
            rows.MASS_NOT_POSITIVE: ("mass", "must be > 0 [kg]"),
            rows.INERTIA_NOT_SPD: ("inertia", "must be symmetric positive definite"),
        }
        culprit, what = reasons.get(status, ("mass", "gives a required wrench beyond float64"))
        raise ColumnarError(f"problem {index}: {culprit} {what}", culprit)
    return summary[:, rows.OUT_REQUIRED_WRENCH : rows.OUT_REQUIRED_WRENCH + 6].copy()


def blame_non_finite(
    pos: np.ndarray, com: np.ndarray, h: np.ndarray, cost: np.ndarray | None, residual: np.ndarray
) -> None:
    """Refuse a batch with a non-finite residual, naming the first such problem's bad array.

    A non-finite input makes its residual non-finite, so this checks K values, not every input.

    Raises
    ------
    ColumnarError
        Naming the array and the problem, or the problem alone if its inputs are finite and
        the system is numerically singular.
    """
    bad = np.flatnonzero(~np.isfinite(residual))
    if not bad.size:
        return
    index = int(bad[0])
    named = [("grapple_positions", pos), ("com", com), ("required_wrench", h)]
    if cost is not None:
        named.append(("cost_diagonal", cost))
    culprit = next((name for name, a in named if not np.all(np.isfinite(a[index]))), None)
    what = "is not finite" if culprit else "gives a singular system"
    raise ColumnarError(f"problem {index}: {culprit or 'the input'} {what}", culprit)


def problem_status(
    h: np.ndarray, residual: np.ndarray, out: np.ndarray | None = None
) -> np.ndarray:
    """`STATUS_OPTIMAL` or `STATUS_INACCURATE` per problem (K,), from h (K, 6) and the residual,
    into `out` (K,) of `STATUS_DTYPE` when given.

    max|h| per problem is taken column by column: a reduction along numpy's short last axis
    costs several times the six passes over one column each.
    """
    scale = np.abs(h[:, 0]) if h.ndim == 2 and h.shape[1] else np.zeros(h.shape[0])
    for column in range(1, h.shape[1] if h.ndim == 2 else 0):
        np.maximum(scale, np.abs(h[:, column]), out=scale)
    scale[scale == 0.0] = 1.0
    status = np.empty(residual.shape, STATUS_DTYPE) if out is None else out
    np.greater(residual, RELATIVE_RESIDUAL_THRESHOLD * scale, out=status, casting="unsafe")
    return status


def check_caps(arrays: dict[str, np.ndarray], max_problems: int, max_arms: int) -> None:
    """The problem and arm caps, from the shape of ``grapple_positions``, before any pass over
    the data.

    Raises
    ------
    TooLarge
        Naming ``grapple_positions``.
    """
    positions = arrays.get("grapple_positions")
    if positions is not None and positions.ndim == 3:
        if positions.shape[0] > max_problems:
            raise TooLarge(
                f"{positions.shape[0]} problems exceed the cap of {max_problems}",
                "/grapple_positions",
            )
        if positions.shape[1] > max_arms:
            raise TooLarge(
                f"{positions.shape[1]} arms exceed the cap of {max_arms}", "/grapple_positions"
            )


def answer_layout(k: int, n: int) -> dict[str, tuple[tuple[int, ...], np.dtype]]:
    """Shape and dtype of each answer array (`OUTPUT_ARRAYS`) of K problems with n arms."""
    return {
        "wrenches": ((k, n, 6), np.dtype(np.float64)),
        "residual": ((k,), np.dtype(np.float64)),
        "status": ((k,), np.dtype(STATUS_DTYPE)),
    }


Allocate = Callable[[dict[str, tuple[tuple[int, ...], np.dtype]]], dict[str, np.ndarray]]
"""Where an answer's arrays go: given their shapes and dtypes by name, writable C-contiguous
arrays of them."""


def _fresh(specs: dict[str, tuple[tuple[int, ...], np.dtype]]) -> dict[str, np.ndarray]:
    return {name: np.empty(shape, dtype) for name, (shape, dtype) in specs.items()}


def solve_columnar(
    arrays: dict[str, np.ndarray], max_problems: int, max_arms: int, allocate: Allocate = _fresh
) -> dict[str, np.ndarray]:
    """The answer arrays (`OUTPUT_ARRAYS`) of a columnar batch, solved by the batched kernel
    straight into the arrays `allocate` gives (default: new ones); the service's are views of
    its reply (`allocsvc.codec.npz.PreparedNpz`).

    Raises
    ------
    ColumnarError
        For a bad array (named).
    TooLarge
        For more than `max_problems` problems or `max_arms` arms, naming ``grapple_positions``.
    """
    from ..kernels.batched import solve_batch

    check_caps(arrays, max_problems, max_arms)
    pos, com, h, cost = checked_arrays(arrays)
    answer = allocate(answer_layout(*pos.shape[:2]))
    residual = answer["residual"]
    solve_batch(pos, com, h, cost, out=answer["wrenches"], residual=residual)
    blame_non_finite(pos, com, h, cost, residual)
    problem_status(h, residual, out=answer["status"])
    return answer


class _InReply:
    """`Allocate` for the service: the answer's arrays laid out in the reply's ``.npz``."""

    def __init__(self) -> None:
        self.npz: PreparedNpz | None = None

    def __call__(self, specs: dict[str, tuple[tuple[int, ...], np.dtype]]) -> dict[str, np.ndarray]:
        self.npz = PreparedNpz(specs)
        return self.npz.arrays


def check_expansion(
    payload: bytes,
    max_problems: int,
    max_arms: int,
    names: Callable[[dict[str, Any]], object] | None = None,
    entries_per_arm: int = 9,
) -> None:
    """Refuse a compressed archive that would inflate beyond what its problems need, before
    `numpy.load` inflates it.

    Stored members are views of the payload (nothing grows), but a compressed one is inflated
    whole: a few megabytes of deflated zeros become gigabytes. K and n come from the header of
    ``grapple_positions`` alone (the problem and arm caps apply there first); the members'
    sizes in the zip directory, which bound what zipfile inflates, may then total no more than
    K problems of n arms in the widest real dtype: (9n + 9) · K entries of `MAX_ITEM_BYTES`, and
    `LOAD_STATE_ENTRIES` more per problem when the load state stands for h.

    Raises
    ------
    ColumnarError
        An unknown or missing member (as `check_names` says).
    TooLarge
        Over the problem or arm cap (``/grapple_positions``), or members that inflate beyond
        that bound.
    """
    try:
        archive = zipfile.ZipFile(io.BytesIO(payload))
        members = archive.infolist()
    except (zipfile.BadZipFile, OSError, ValueError):
        return  # not a zip: read_npz says so
    if all(info.compress_type == zipfile.ZIP_STORED for info in members):
        return
    by_name = {info.filename.removesuffix(".npy"): info for info in members}
    (names or check_input_names)(by_name)
    try:
        with archive.open(by_name["grapple_positions"]) as member:
            header = read_npy_header(member)  # by pattern: `ast` is not safe on threads
        shape = () if header is None else header[0]
    except (zipfile.BadZipFile, OSError, ValueError, RuntimeError, EOFError):
        shape = ()  # numpy.load reports the member; the bound below still holds
    problems, arms = (int(shape[0]), int(shape[1])) if len(shape) == 3 else (0, 0)
    if problems > max_problems:
        raise TooLarge(
            f"{problems} problems exceed the cap of {max_problems}", "/grapple_positions"
        )
    if arms > max_arms:
        raise TooLarge(f"{arms} arms exceed the cap of {max_arms}", "/grapple_positions")
    inflated = sum(info.file_size for info in members)
    # per arm: positions and costs (decompose: and wrenches); per problem: com, h or the load state
    entries = entries_per_arm * arms + 9 + LOAD_STATE_ENTRIES
    bound = len(members) * MEMBER_OVERHEAD_BYTES + entries * problems * MAX_ITEM_BYTES
    if inflated > bound:
        raise TooLarge(
            f"the archive's members inflate to {inflated} bytes, more than {problems} problems "
            f"of {arms} arms need ({bound})"
        )


def encode_arrays(arrays: dict[str, np.ndarray]) -> bytearray:
    """`arrays` as the bytes of one ``.npz`` (`allocsvc.codec.npz.npz_bytes`)."""
    return npz_bytes(arrays)


class ColumnarOutcome(NamedTuple):
    """Result of one columnar payload: ``ok`` with the answer's ``.npz``, or (``ok`` False)
    the JSON error object that the service sends with ``reply_err``."""

    ok: bool
    body: bytes | bytearray


def handle_columnar(
    operation: str, payload: bytes, max_problems: int, max_arms: int
) -> ColumnarOutcome:
    """One ``.npz`` payload for `operation`: the answer's ``.npz``, or the JSON error (its
    ``path`` naming the array).

    Never raises: anything unexpected is logged and answered as ``internal``.
    """
    from .json_io import dump_json

    try:
        if operation == "decompose":
            check_expansion(
                payload, max_problems, max_arms, check_decompose_names, DECOMPOSE_ENTRIES_PER_ARM
            )
            arrays = read_npz(payload)
            check_caps(arrays, max_problems, max_arms)
            return ColumnarOutcome(True, encode_arrays(decompose_columnar(arrays)))
        if operation != "solve":
            raise InvalidRequest(
                f"{NPZ_ENCODING} payloads are served on solve and decompose only, not on "
                f"{operation}"
            )
        check_expansion(payload, max_problems, max_arms)
        reply = _InReply()
        solve_columnar(read_npz(payload), max_problems, max_arms, reply)
        if reply.npz is None:  # solve_columnar allocates its answer or raises
            raise InternalError("the columnar answer was not laid out")
        return ColumnarOutcome(True, reply.npz.seal())
    except (ColumnarError, AllocError) as error:
        return ColumnarOutcome(False, dump_json(error.to_wire()))
    except Exception as exc:  # no traceback leaves the process
        LOG.exception("internal error in a columnar %s", operation)
        internal = InternalError(f"internal error ({type(exc).__name__}); see the service log")
        return ColumnarOutcome(False, dump_json(internal.to_wire()))


def warm_up() -> float:
    """Compile (or load from numba's cache) the batched kernel for what a service receives:
    read-only views of a received payload, with and without costs, serial and parallel sizes.
    Seconds taken (a service calls this in the background at start)."""
    import time

    from ..kernels.batched import HAVE_NUMBA, PARALLEL_MIN_PROBLEMS

    start = time.perf_counter()
    if not HAVE_NUMBA:
        return 0.0
    k = PARALLEL_MIN_PROBLEMS
    positions = np.zeros((k, 2, 3))
    positions[:, 0, 0] = 1.0
    arrays = {
        "grapple_positions": positions,
        "com": np.zeros((k, 3)),
        "required_wrench": np.zeros((k, 6)),
        "cost_diagonal": np.ones((k, 2, 6)),
    }
    for names in (tuple(arrays), tuple(arrays)[:3]):
        for size in (1, k):
            received = read_npz(bytes(npz_bytes({n: arrays[n][:size] for n in names})))
            solve_columnar(received, size, 2)
    return time.perf_counter() - start
