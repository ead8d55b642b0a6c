"""Plain solve requests, as `marshal` bytes, checked against the schema and packed into rows.

The codec hands each parsed request over as ``marshal.dumps(request, 2)``: a byte string that
holds every float as its 8 IEEE bytes and every string as UTF-8, written in C. One pass over
those bytes (`pack_requests`, compiled by numba in `allocsvc.kernels.requests`, interpreted
without it) checks what ``solve.request.schema.json`` states of a request without limits or
robots — every key known, every type, every length, every bound and enum, the required fields —
and writes its numbers straight into the request kernel's load row and arm rows
(`allocsvc.kernels.request_rows`), defaults as the schema states them. No number becomes a
Python object on the way, and nothing is checked twice.

A request this pass does not take — limits, robots, anything the schema refuses, and what it
accepts but this pass does not read (an integer beyond 32 bits, a float where the schema wants
an integer, a tuple, a number that is not finite) — is marked `PLAIN_NO`, and the codec's general
decoder (`allocsvc.codec.solve.decode_request`) checks it against the JSON schema and packs it.
So every refusal keeps its error, message and JSON pointer, and this pass only needs to be
right about what it takes.

marshal's format (version 2: no back references) as read here: ``{`` a dict, its key and value
pairs ended by ``0``; ``[`` a list and ``(`` a tuple, each with an int32 count; ``u`` and ``t``
a string, int32 byte count then UTF-8; ``g`` a float, 8 bytes little endian; ``i`` an int32;
``l`` a longer integer; ``T``, ``F``, ``N`` True, False, None. Counts are little endian.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .request_rows import (
    ARM_COST,
    ARM_COST_FRAME,
    ARM_FIELDS,
    ARM_INTERNAL,
    ARM_POSITION,
    ARM_QUATERNION,
    COST_FRAME_GRAPPLE,
    COST_FRAME_LOAD,
    COST_FRAME_TASK,
    LOAD_ACCELERATION,
    LOAD_COM,
    LOAD_FIELDS,
    LOAD_GIVEN_H,
    LOAD_GRAVITY,
    LOAD_HAS_INERTIA,
    LOAD_HAS_INTERNAL,
    LOAD_HAS_MASS,
    LOAD_INERTIA,
    LOAD_MASS,
    LOAD_POSITION,
    LOAD_QUATERNION,
    LOAD_REQUIRED_WRENCH,
    LOAD_TASK_WRENCH,
    LOAD_VELOCITY,
    LOAD_WANTS_DISTRIBUTION,
)

Bytes = NDArray[np.uint8]
Array = NDArray[np.float64]
IndexArray = NDArray[np.int64]

# Per request, what the pass found (`plain` in `pack_requests`).
PLAIN_YES = 1  # packed: its rows are the request kernel's input
PLAIN_NO = 0  # not taken: the general decoder checks and packs it

# Per arm, the cost form (`cost_kinds` in `pack_requests`).
COST_IDENTITY = 0
COST_DIAGONAL = 1
COST_MATRIX = 2
COST_WEIGHT = 3

STANDARD_GRAVITY_Z = -9.81  # the schema's default gravity, [0, 0, -9.81] [m/s²]
LARGEST = 1.7976931348623157e308  # a float beyond it (or NaN) is not finite

# The keys the pass knows, as one byte string; each object's keys are a range of KEYS.
_KEY_TEXT = (
    "id schema_version load gravity task_wrench required_wrench arms internal_wrench options "
    "mass inertia com pose twist acceleration "
    "position orientation "
    "linear angular "
    "force torque "
    "name grapple cost cost_frame limits robot "
    "diagonal matrix weight "
    "method solver cross_check_solver cross_check strict return_distribution on_infeasible "
    "deadline_ms "
    "task load grapple "
    "auto closed_form qp "
    "report least_squares"
).split()
KEY_BYTES = np.frombuffer("".join(_KEY_TEXT).encode(), dtype=np.uint8).copy()
KEY_START = np.cumsum([0] + [len(key) for key in _KEY_TEXT]).astype(np.int64)
KEY_BYTES.flags.writeable = False
KEY_START.flags.writeable = False

K_ID, K_VERSION, K_LOAD, K_GRAVITY, K_TASK_WRENCH, K_REQUIRED_WRENCH, K_ARMS, K_INTERNAL = range(8)
K_OPTIONS = 8
K_MASS, K_INERTIA, K_COM, K_POSE, K_TWIST, K_ACCELERATION = range(9, 15)
K_POSITION, K_ORIENTATION = 15, 16
K_LINEAR, K_ANGULAR = 17, 18
K_FORCE, K_TORQUE = 19, 20
K_NAME, K_GRAPPLE, K_COST, K_COST_FRAME, K_LIMITS, K_ROBOT = range(21, 27)
K_DIAGONAL, K_MATRIX, K_WEIGHT = 27, 28, 29
K_METHOD, K_SOLVER, K_CROSS_SOLVER, K_CROSS_CHECK, K_STRICT, K_DISTRIBUTION = range(30, 36)
K_ON_INFEASIBLE, K_DEADLINE = 36, 37
K_TASK, K_LOAD_FRAME, K_GRAPPLE_FRAME = 38, 39, 40
K_AUTO, K_CLOSED_FORM, K_QP = 41, 42, 43
K_REPORT, K_LEAST_SQUARES = 44, 45
KEYS = 46

_FAIL = -1


def read_int32(buf: Bytes, pos: int) -> int:
    """The little-endian signed int32 at buf[pos:pos + 4]."""
    value = np.int64(buf[pos]) | (np.int64(buf[pos + 1]) << 8) | (np.int64(buf[pos + 2]) << 16)
    value |= np.int64(buf[pos + 3]) << 24
    if value >= 2147483648:
        value -= 4294967296
    return int(value)


def read_key(buf: Bytes, pos: int, first: int, last: int) -> tuple[int, int]:
    """(the key code in first..last, the position after it) of the string at `pos`; the code is
    −1 if it is no string or none of those keys."""
    if pos + 5 > buf.shape[0] or (buf[pos] != 117 and buf[pos] != 116):  # 'u', 't'
        return _FAIL, pos
    length = read_int32(buf, pos + 1)
    start = pos + 5
    end = start + length
    if length < 0 or end > buf.shape[0]:
        return _FAIL, pos
    for key in range(first, last + 1):
        key_start = KEY_START[key]
        if KEY_START[key + 1] - key_start != length:
            continue
        same = True
        for offset in range(length):
            if buf[start + offset] != KEY_BYTES[key_start + offset]:
                same = False
                break
        if same:
            return key, end
    return _FAIL, end


def skip_string(buf: Bytes, pos: int, min_length: int) -> int:
    """The position after the string at `pos` of at least `min_length` bytes; −1 otherwise."""
    if pos + 5 > buf.shape[0] or (buf[pos] != 117 and buf[pos] != 116):
        return _FAIL
    length = read_int32(buf, pos + 1)
    end = pos + 5 + length
    if length < min_length or end > buf.shape[0]:
        return _FAIL
    return end


def read_numbers(
    buf: Bytes, pos: int, count: int, minimum: float, out: Array, at: int, bits: NDArray[np.uint64]
) -> int:
    """Read a list of exactly `count` finite numbers > `minimum` (−inf: any) into out[at:];
    the position after it, or −1."""
    if pos + 5 > buf.shape[0] or buf[pos] != 91 or read_int32(buf, pos + 1) != count:  # '['
        return _FAIL
    pos += 5
    for index in range(count):
        pos = read_number(buf, pos, minimum, out, at + index, bits)
        if pos < 0:
            return _FAIL
    return pos


def read_number(
    buf: Bytes, pos: int, minimum: float, out: Array, at: int, bits: NDArray[np.uint64]
) -> int:
    """Read one finite number > `minimum` into out[at]: a float's 8 bytes as they are, an
    int32 converted exactly; the position after it, or −1."""
    if pos >= buf.shape[0]:
        return _FAIL
    kind = buf[pos]
    if kind == 103 and pos + 9 <= buf.shape[0]:  # 'g'
        word = np.uint64(0)
        for offset in range(8):
            word |= np.uint64(buf[pos + 1 + offset]) << np.uint64(8 * offset)
        bits[0] = word
        value = bits.view(np.float64)[0]
        pos += 9
    elif kind == 105 and pos + 5 <= buf.shape[0]:  # 'i'
        value = float(read_int32(buf, pos + 1))
        pos += 5
    else:
        return _FAIL
    if not (abs(value) <= LARGEST and value > minimum):
        return _FAIL
    out[at] = value
    return pos


def read_pair(
    buf: Bytes, pos: int, first_key: int, out: Array, at: int, bits: NDArray[np.uint64]
) -> int:
    """Read an object of two optional 3-vectors, keys first_key and first_key + 1, into
    out[at:at + 3] and out[at + 3:at + 6] (left as they are when omitted); −1 if it is none."""
    if pos >= buf.shape[0] or buf[pos] != 123:  # '{'
        return _FAIL
    pos += 1
    while pos < buf.shape[0] and buf[pos] != 48:  # '0' ends a dict
        key, pos = read_key(buf, pos, first_key, first_key + 1)
        if key < 0:
            return _FAIL
        pos = read_numbers(buf, pos, 3, -np.inf, out, at + 3 * (key - first_key), bits)
        if pos < 0:
            return _FAIL
    return pos + 1 if pos < buf.shape[0] else _FAIL


def read_pose(buf: Bytes, pos: int, out: Array, at: int, bits: NDArray[np.uint64]) -> int:
    """Read a pose object into out[at:at + 3] (position) and out[at + 3:at + 7] (orientation);
    −1 if it is none."""
    if pos >= buf.shape[0] or buf[pos] != 123:
        return _FAIL
    pos += 1
    while pos < buf.shape[0] and buf[pos] != 48:
        key, pos = read_key(buf, pos, K_POSITION, K_ORIENTATION)
        if key < 0:
            return _FAIL
        if key == K_POSITION:
            pos = read_numbers(buf, pos, 3, -np.inf, out, at, bits)
        else:
            pos = read_numbers(buf, pos, 4, -np.inf, out, at + 3, bits)
        if pos < 0:
            return _FAIL
    return pos + 1 if pos < buf.shape[0] else _FAIL


def read_matrix(
    buf: Bytes, pos: int, size: int, out: Array, at: int, bits: NDArray[np.uint64]
) -> int:
    """Read a list of `size` rows of `size` numbers into out[at:], row-major; −1 if it is
    none."""
    if pos + 5 > buf.shape[0] or buf[pos] != 91 or read_int32(buf, pos + 1) != size:
        return _FAIL
    pos += 5
    for row in range(size):
        pos = read_numbers(buf, pos, size, -np.inf, out, at + size * row, bits)
        if pos < 0:
            return _FAIL
    return pos


def skip_choice(buf: Bytes, pos: int, first: int, last: int) -> tuple[int, int]:
    """(the enum value's key code, the position after it) of a string that must be one of
    the keys first..last; (−1, −1) otherwise."""
    key, end = read_key(buf, pos, first, last)
    if key < 0:
        return _FAIL, _FAIL
    return key, end


def skip_options(buf: Bytes, pos: int, flags: IndexArray) -> int:
    """Check an ``options`` object; flags[0] = 1 if it asks for D, flags[1] = 1 if it sets a
    deadline. The position after it, or −1."""
    if pos >= buf.shape[0] or buf[pos] != 123:
        return _FAIL
    pos += 1
    scratch = np.empty(1)
    scratch_bits = np.zeros(1, dtype=np.uint64)
    while pos < buf.shape[0] and buf[pos] != 48:
        key, pos = read_key(buf, pos, K_METHOD, K_DEADLINE)
        if key < 0 or pos >= buf.shape[0]:
            return _FAIL
        kind = buf[pos]
        # Plain comparisons, not `in` on tuples: the same code compiles with numba.
        if key == K_METHOD:
            _, pos = skip_choice(buf, pos, K_AUTO, K_QP)
        elif key == K_ON_INFEASIBLE:
            _, pos = skip_choice(buf, pos, K_REPORT, K_LEAST_SQUARES)
        elif key == K_SOLVER or key == K_CROSS_SOLVER:  # noqa: PLR1714
            pos = pos + 1 if kind == 78 else skip_string(buf, pos, 0)  # 'N'
        elif key == K_CROSS_CHECK:
            pos = pos + 1 if kind == 78 or kind == 84 or kind == 70 else _FAIL  # noqa: PLR1714
        elif key == K_STRICT or key == K_DISTRIBUTION:  # noqa: PLR1714
            if kind != 84 and kind != 70:  # noqa: PLR1714 - 'T', 'F'
                return _FAIL
            if key == K_DISTRIBUTION and kind == 84:
                flags[0] = 1
            pos += 1
        elif kind == 78:  # deadline_ms null
            pos += 1
        else:  # deadline_ms: a number > 0
            pos = read_number(buf, pos, 0.0, scratch, 0, scratch_bits)
            flags[1] = 1
        if pos < 0:
            return _FAIL
    return pos + 1 if pos < buf.shape[0] else _FAIL


def read_arm(
    buf: Bytes, pos: int, arm: Array, kinds: IndexArray, at: int, bits: NDArray[np.uint64]
) -> int:
    """Read one arm object into its arm row (defaults first: identity cost, task frame);
    kinds[at] its cost form. The position after it, or −1 (also for limits or a robot)."""
    if pos >= buf.shape[0] or buf[pos] != 123:
        return _FAIL
    pos += 1
    for field in range(ARM_FIELDS):
        arm[field] = 0.0
    arm[ARM_QUATERNION + 3] = 1.0
    for axis in range(6):
        arm[ARM_COST + 7 * axis] = 1.0
    arm[ARM_COST_FRAME] = COST_FRAME_TASK
    kinds[at] = COST_IDENTITY
    has_name = False
    has_grapple = False
    while pos < buf.shape[0] and buf[pos] != 48:
        key, pos = read_key(buf, pos, K_NAME, K_COST_FRAME)
        if key < 0:
            return _FAIL  # limits, robot or an unknown key: the general decoder
        if key == K_NAME:
            pos = skip_string(buf, pos, 1)
            has_name = True
        elif key == K_GRAPPLE:
            pos = read_pose(buf, pos, arm, ARM_POSITION, bits)
            has_grapple = True
        elif key == K_COST_FRAME:
            frame, pos = skip_choice(buf, pos, K_TASK, K_GRAPPLE_FRAME)
            if frame == K_LOAD_FRAME:
                arm[ARM_COST_FRAME] = COST_FRAME_LOAD
            elif frame == K_GRAPPLE_FRAME:
                arm[ARM_COST_FRAME] = COST_FRAME_GRAPPLE
        else:  # cost: exactly one form (the schema's oneOf)
            if pos + 1 >= buf.shape[0] or buf[pos] != 123:
                return _FAIL
            form, pos = read_key(buf, pos + 1, K_DIAGONAL, K_WEIGHT)
            if form < 0:
                return _FAIL
            for field in range(36):
                arm[ARM_COST + field] = 0.0
            if form == K_DIAGONAL:
                kinds[at] = COST_DIAGONAL
                pos = read_numbers(buf, pos, 6, 0.0, arm, ARM_COST, bits)
                if pos >= 0:
                    for axis in range(5, 0, -1):  # spread onto the diagonal, last first
                        arm[ARM_COST + 7 * axis] = arm[ARM_COST + axis]
                        arm[ARM_COST + axis] = 0.0
            elif form == K_MATRIX:
                kinds[at] = COST_MATRIX
                pos = read_matrix(buf, pos, 6, arm, ARM_COST, bits)
            else:
                kinds[at] = COST_WEIGHT
                pos = read_number(buf, pos, 0.0, arm, ARM_COST, bits)
                for axis in range(1, 6):
                    arm[ARM_COST + 7 * axis] = arm[ARM_COST]
            if pos < 0 or pos >= buf.shape[0] or buf[pos] != 48:  # one key only
                return _FAIL
            pos += 1
        if pos < 0:
            return _FAIL
    if not (has_name and has_grapple) or pos >= buf.shape[0]:
        return _FAIL
    return pos + 1


def pack_request(
    buf: Bytes,
    pos: int,
    end: int,
    load: Array,
    arms: Array,
    kinds: IndexArray,
    first_arm: int,
    arm_count: int,
    bits: NDArray[np.uint64],
) -> bool:
    """Check and pack the one request in buf[pos:end] (arm_count arms, rows from first_arm
    on); False if the pass does not take it."""
    if pos >= end or buf[pos] != 123:
        return False
    pos += 1
    for field in range(LOAD_FIELDS):
        load[field] = 0.0
    load[LOAD_QUATERNION + 3] = 1.0
    load[LOAD_MASS] = 1.0
    for axis in range(3):
        load[LOAD_INERTIA + 4 * axis] = 1.0
    load[LOAD_GRAVITY + 2] = STANDARD_GRAVITY_Z
    given_h = False
    has_load = False
    has_arms = False
    has_mass = False
    has_inertia = False
    internal_at = -1
    flags = np.zeros(2, dtype=np.int64)
    while pos < end and buf[pos] != 48:
        key, pos = read_key(buf, pos, K_ID, K_OPTIONS)
        if key < 0 or pos >= end:
            return False
        kind = buf[pos]
        if key == K_ID:  # a string or an int32 (a longer one: the general decoder)
            pos = pos + 5 if kind == 105 else skip_string(buf, pos, 0)
        elif key == K_VERSION:
            pos = pos + 5 if kind == 105 and read_int32(buf, pos + 1) == 1 else _FAIL
        elif key == K_GRAVITY:
            pos = read_numbers(buf, pos, 3, -np.inf, load, LOAD_GRAVITY, bits)
        elif key == K_TASK_WRENCH:
            pos = read_pair(buf, pos, K_FORCE, load, LOAD_TASK_WRENCH, bits)
        elif key == K_REQUIRED_WRENCH:
            pos = read_pair(buf, pos, K_FORCE, load, LOAD_REQUIRED_WRENCH, bits)
            given_h = True
        elif key == K_INTERNAL:
            if kind == 78:  # null
                pos += 1
            else:
                internal_at = pos
                pos = read_numbers_skip(buf, pos, 6 * arm_count)
        elif key == K_OPTIONS:
            pos = skip_options(buf, pos, flags)
        elif key == K_ARMS:
            if kind != 91 or pos + 5 > end or read_int32(buf, pos + 1) != arm_count:
                return False
            if arm_count < 1:
                return False
            pos += 5
            for arm in range(arm_count):
                pos = read_arm(buf, pos, arms[first_arm + arm], kinds, first_arm + arm, bits)
                if pos < 0:
                    return False
            has_arms = True
        else:  # load
            if kind != 123:
                return False
            pos += 1
            has_load = True
            while pos < end and buf[pos] != 48:
                field, pos = read_key(buf, pos, K_MASS, K_ACCELERATION)
                if field < 0:
                    return False
                if field == K_MASS:
                    pos = read_number(buf, pos, 0.0, load, LOAD_MASS, bits)
                    has_mass = True
                elif field == K_INERTIA:
                    pos = read_matrix(buf, pos, 3, load, LOAD_INERTIA, bits)
                    has_inertia = True
                elif field == K_COM:
                    pos = read_numbers(buf, pos, 3, -np.inf, load, LOAD_COM, bits)
                elif field == K_POSE:
                    pos = read_pose(buf, pos, load, LOAD_POSITION, bits)
                elif field == K_TWIST:
                    pos = read_pair(buf, pos, K_LINEAR, load, LOAD_VELOCITY, bits)
                else:
                    pos = read_pair(buf, pos, K_LINEAR, load, LOAD_ACCELERATION, bits)
                if pos < 0:
                    return False
            if pos >= end:
                return False
            pos += 1
        if pos < 0:
            return False
    if pos + 1 != end or not (has_load and has_arms):
        return False
    if not given_h and not (has_mass and has_inertia):
        return False  # the schema's if/then: the dynamics need both
    if internal_at >= 0:
        at = internal_at + 5
        for arm in range(arm_count):
            for axis in range(6):
                at = read_number(buf, at, -np.inf, arms[first_arm + arm], ARM_INTERNAL + axis, bits)
                if at < 0:
                    return False
    if given_h:  # gravity and task_wrench are then not used (the schema says so)
        for axis in range(3):
            load[LOAD_GRAVITY + axis] = 0.0
        load[LOAD_GRAVITY + 2] = STANDARD_GRAVITY_Z
        for axis in range(6):
            load[LOAD_TASK_WRENCH + axis] = 0.0
    else:
        for axis in range(6):
            load[LOAD_REQUIRED_WRENCH + axis] = 0.0
    load[LOAD_GIVEN_H] = 1.0 if given_h else 0.0
    load[LOAD_HAS_MASS] = 1.0 if has_mass or not given_h else 0.0
    load[LOAD_HAS_INERTIA] = 1.0 if has_inertia else 0.0
    load[LOAD_HAS_INTERNAL] = 1.0 if internal_at >= 0 else 0.0
    load[LOAD_WANTS_DISTRIBUTION] = 1.0 if flags[0] else 0.0
    return True


def read_numbers_skip(buf: Bytes, pos: int, count: int) -> int:
    """The position after a list of exactly `count` finite numbers (read later); −1 if it is
    none."""
    scratch = np.empty(1)
    bits = np.zeros(1, dtype=np.uint64)
    if pos + 5 > buf.shape[0] or buf[pos] != 91 or read_int32(buf, pos + 1) != count:
        return _FAIL
    pos += 5
    for _ in range(count):
        pos = read_number(buf, pos, -np.inf, scratch, 0, bits)
        if pos < 0:
            return _FAIL
    return pos


def pack_requests(
    buf: Bytes,
    starts: IndexArray,
    arm_start: IndexArray,
    loads: Array,
    arms: Array,
    kinds: IndexArray,
    plain: IndexArray,
) -> int:
    """Check and pack every request: request k is buf[starts[k]:starts[k + 1]] with
    arm_start[k + 1] − arm_start[k] arms (its list's length, as the caller read it).

    Fills loads[k], arms[arm_start[k]:arm_start[k + 1]], kinds of those arms, and
    plain[k] = `PLAIN_YES` or `PLAIN_NO` (then its rows are garbage). Returns the number taken.
    """
    bits = np.zeros(1, dtype=np.uint64)
    taken = 0
    for k in range(loads.shape[0]):
        ok = pack_request(
            buf, starts[k], starts[k + 1], loads[k], arms, kinds, arm_start[k],
            arm_start[k + 1] - arm_start[k], bits,
        )  # fmt: skip
        plain[k] = PLAIN_YES if ok else PLAIN_NO
        taken += 1 if ok else 0
    return taken


HELPERS = (
    "read_int32",
    "read_key",
    "skip_string",
    "read_number",
    "read_numbers",
    "read_numbers_skip",
    "read_pair",
    "read_pose",
    "read_matrix",
    "skip_choice",
    "skip_options",
    "read_arm",
    "pack_request",
)
"""The functions `pack_requests` calls (`kernels.programs.compile_entry`)."""

CALLED = (
    "skip_string",
    "read_numbers_skip",
    "read_pair",
    "read_pose",
    "read_matrix",
    "skip_choice",
    "skip_options",
    "read_arm",
    "pack_request",
)
"""The helpers compiled once as functions of their own and called, not inlined: the readers of
whole fields and objects, used at many call sites, whose inlined copies (each with its own
copies of the number and key readers) were typed, lowered and optimised again and again — most
of the pass's compile time. The innermost readers (`read_int32`, `read_number`, `read_numbers`,
`read_key`) stay inlined into them: calling those too cost run time (docs/performance.md has
the figures)."""
