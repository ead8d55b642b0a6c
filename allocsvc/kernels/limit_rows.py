"""The packed limit rows against a wrench: the closed form's standing, in one compiled call.

A request's limits are packed per arm (`allocsvc.allocation.limits.constraints`
`LimitConstraints`: row r is rows[r]·φ_a ≤ rhs[r] on arm a = row_arm[r]; cones
‖M_c·φ_a[p : p + 3]‖ ≤ d_cᵀ f_a + b_c). `limit_standing` measures the closed form φ (the
request kernel's `ARM_OUT_WRENCH`) against them: every slack, the scale s = max(max|h|, max|φ|)
the tolerances are relative to (1 when both are zero), whether every limit holds within the fast
path's tolerance and which limits are active — the whole test of
`allocsvc.allocation.limits.verification.fast_path`, with no numpy call on tiny arrays.

Like `allocsvc.kernels.program_rows`: plain Python written as scalar loops, compiled by numba
unchanged (`compiled`) and run interpreted without it — the same operations in the same order,
the same bits (a test checks).
"""

from __future__ import annotations

import math
import sys
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .compiled_set import CompiledSet, quiet
from .program_rows import limit_slacks
from .request_rows import (
    ARM_OUT_FIELDS,
    ARM_OUT_GRAPPLE_ROTATION,
    ARM_OUT_WRENCH,
    OUT_FIELDS,
    OUT_LOAD_ROTATION,
    OUT_REQUIRED_WRENCH,
)

Array = NDArray[np.float64]
IndexArray = NDArray[np.int64]
Kernel = Callable[..., Any]

# One arm's limits as a spec row of float64 (`SPEC_FIELDS`), +inf where a member is absent or
# unbounded (an infinite bound gives no row, as an absent one).
SPEC_HAS = 0  # 1 when the arm has limits
SPEC_FORCE_MIN = 1  # 3 components along the bound frame's axes, -inf where unbounded [N]
SPEC_FORCE_MAX = 4  # +inf where unbounded
SPEC_TORQUE_MIN = 7  # [N m]
SPEC_TORQUE_MAX = 10
SPEC_FORCE_NORM_MAX = 13  # [N], inf for none
SPEC_TORQUE_NORM_MAX = 14  # [N m], inf for none
SPEC_HAS_FRICTION = 15
SPEC_MU = 16
SPEC_NORMAL_MIN = 17  # [N]
SPEC_NORMAL_MAX = 18  # [N], inf for none
SPEC_MODEL = 19  # MODEL_CONE, MODEL_PYRAMID, MODEL_PYRAMID_OUTER or MODEL_SURFACE
SPEC_FACETS = 20
SPEC_TORSION_MU = 21  # [m], inf for none
SPEC_FRAME = 22  # FRAME_GIVEN, or where `request_rotations` takes R_F from
SPEC_FIELDS = 23

# An arm's rotations (`rotations`, ROTATION_FIELDS a row), task axes, row-major.
ROTATION_FRAME = 0  # R_F, the bound frame's axes (9)
ROTATION_GRAPPLE = 9  # R_G, the grapple's (9)
ROTATION_FIELDS = 18

FRAME_GIVEN = 0.0  # R_F and R_G are given (`rotations`)
FRAME_GRAPPLE = 1.0  # from the request kernel's outputs: R_F = R_G
FRAME_LOAD = 2.0  # R_F = R_L
FRAME_TASK = 3.0  # R_F = I

# A row block (`blocks`, BLOCK_FIELDS a row): 6 coefficients on the arm's φ_a, the right-hand
# side, and its axes: BLOCK_GRAPPLE (a surface pad's rows, rotated by R_G here, placed with the
# contact's rows) or BLOCK_TASK (a robot's effort rows, placed after the arm's own).
BLOCK_RHS = 6
BLOCK_AXES = 7
BLOCK_FIELDS = 8
BLOCK_TASK = 0.0
BLOCK_GRAPPLE = 1.0

MODEL_CONE = 0
MODEL_PYRAMID = 1
MODEL_PYRAMID_OUTER = 2
MODEL_SURFACE = 3

# The name of each row or cone (`NAMES[code]`); a row block given by the caller (a surface pad's
# rows, a robot's effort rows) has codes from BLOCK_CODES on, in the caller's order.
NAMES = (
    "force_max.x", "force_max.y", "force_max.z", "force_min.x", "force_min.y", "force_min.z",
    "torque_max.x", "torque_max.y", "torque_max.z", "torque_min.x", "torque_min.y",
    "torque_min.z", "normal_min", "normal_max", "friction_pyramid", "torsion", "friction_cone",
    "force_norm_max", "torque_norm_max",
)  # fmt: skip
CODE_FORCE_MAX = 0  # + axis; force_min + 3, torque_max + 6, torque_min + 9
CODE_NORMAL_MIN = 12
CODE_NORMAL_MAX = 13
CODE_PYRAMID = 14
CODE_TORSION = 15
CODE_CONE = 16
CODE_FORCE_NORM = 17
CODE_TORQUE_NORM = 18
BLOCK_CODES = 19

ROWS_PER_ARM = 16
"""Rows an arm's own members give at most, besides a pyramid's facets and the row blocks: 12
component bounds, normal_min, normal_max and 2 torsion rows."""

CONES_PER_ARM = 3
"""Cones an arm gives at most: the friction cone and the two norm bounds."""


def _put_row(out_rows: Array, out_rhs: Array, out_arm: IndexArray, out_code: IndexArray,
             m: int, arm: int, code: int, rhs: float) -> None:  # fmt: skip
    """Row m gets its arm, code and right-hand side; its 6 coefficients are zeroed."""
    for j in range(6):
        out_rows[m, j] = 0.0
    out_rhs[m] = rhs
    out_arm[m] = arm
    out_code[m] = code


def build_limit_rows(
    spec: Array,
    rotations: Array,
    blocks: Array,
    block_start: IndexArray,
    out_rows: Array,
    out_rhs: Array,
    out_arm: IndexArray,
    out_code: IndexArray,
    cone_matrices: Array,
    cone_parts: IndexArray,
    cone_sizes: IndexArray,
    cone_directions: Array,
    cone_bounds: Array,
    cone_arm: IndexArray,
    cone_code: IndexArray,
) -> tuple[int, int]:
    """Every arm's limits as packed rows and cones (`LimitConstraints`' fields); (rows, cones).

    The rows of `allocsvc.allocation.limits.constraints` (its module table), per arm in turn:
    the component bounds (per axis its max row, then its min row; force, then torque), the
    contact's normal_min and normal_max rows, its pyramid facets or its pad's rows, its two
    torsion rows, then the arm's task-axes row block (a robot's effort rows). Cones per arm:
    the friction cone, then the force and the torque norm.

    Parameters
    ----------
    spec, rotations
        (n, SPEC_FIELDS) the arms' limits (`SPEC_*`) and (n, ROTATION_FIELDS) their rotations
        (`ROTATION_*`).
    blocks, block_start
        (B, BLOCK_FIELDS) row blocks; arm a owns blocks[block_start[a] : block_start[a + 1]].
        Block row r has the name code BLOCK_CODES + r.
    out_rows, out_rhs, out_arm, out_code
        Out: the rows, their right-hand sides, arms and name codes (`NAMES`); room for
        ROWS_PER_ARM per arm plus the facets and the blocks.
    cone_matrices, cone_parts, cone_sizes, cone_directions, cone_bounds, cone_arm, cone_code
        Out: the cones, room for CONES_PER_ARM per arm.
    """
    m = 0
    k = 0
    for arm in range(spec.shape[0]):
        frame = ROTATION_FRAME
        grapple = ROTATION_GRAPPLE
        if spec[arm, SPEC_HAS] != 0.0:
            for part in range(2):  # force, then torque
                low = SPEC_FORCE_MIN + 6 * part
                high = SPEC_FORCE_MAX + 6 * part
                for c in range(3):
                    if math.isfinite(spec[arm, high + c]):
                        code = CODE_FORCE_MAX + 6 * part + c
                        _put_row(
                            out_rows, out_rhs, out_arm, out_code, m, arm, code, spec[arm, high + c]
                        )
                        for j in range(3):  # the bound frame's axis c: column c of R_F
                            out_rows[m, 3 * part + j] = rotations[arm, frame + 3 * j + c]
                        m += 1
                    if math.isfinite(spec[arm, low + c]):
                        code = CODE_FORCE_MAX + 6 * part + 3 + c
                        _put_row(
                            out_rows, out_rhs, out_arm, out_code, m, arm, code, -spec[arm, low + c]
                        )
                        for j in range(3):
                            out_rows[m, 3 * part + j] = -rotations[arm, frame + 3 * j + c]
                        m += 1
            if spec[arm, SPEC_HAS_FRICTION] != 0.0:
                model = spec[arm, SPEC_MODEL]
                mu = spec[arm, SPEC_MU]
                _put_row(out_rows, out_rhs, out_arm, out_code, m, arm, CODE_NORMAL_MIN,
                         -spec[arm, SPEC_NORMAL_MIN])  # fmt: skip
                for j in range(3):
                    out_rows[m, j] = -rotations[arm, grapple + 3 * j + 2]
                m += 1
                if math.isfinite(spec[arm, SPEC_NORMAL_MAX]):
                    _put_row(out_rows, out_rhs, out_arm, out_code, m, arm, CODE_NORMAL_MAX,
                             spec[arm, SPEC_NORMAL_MAX])  # fmt: skip
                    for j in range(3):
                        out_rows[m, j] = rotations[arm, grapple + 3 * j + 2]
                    m += 1
                if model == MODEL_SURFACE:
                    for r in range(block_start[arm], block_start[arm + 1]):
                        if blocks[r, BLOCK_AXES] != BLOCK_GRAPPLE:
                            continue
                        code = BLOCK_CODES + r
                        _put_row(
                            out_rows, out_rhs, out_arm, out_code, m, arm, code, blocks[r, BLOCK_RHS]
                        )
                        for part in range(2):
                            for i in range(3):
                                v = 0.0
                                for j in range(3):
                                    v += (
                                        rotations[arm, grapple + 3 * i + j]
                                        * blocks[r, 3 * part + j]
                                    )
                                out_rows[m, 3 * part + i] = v
                        m += 1
                elif model == MODEL_CONE:
                    for i in range(3):
                        for j in range(3):
                            cone_matrices[k, i, j] = (
                                rotations[arm, grapple + 3 * j + i] if i < 2 else 0.0
                            )
                        cone_directions[k, i] = mu * rotations[arm, grapple + 3 * i + 2]
                    cone_parts[k] = 0
                    cone_sizes[k] = 2
                    cone_bounds[k] = 0.0
                    cone_arm[k] = arm
                    cone_code[k] = CODE_CONE
                    k += 1
                else:
                    facets = int(spec[arm, SPEC_FACETS])
                    # Inscribed: the facet's apothem is μ f_n cos(π/k), so its vertices lie on
                    # the cone.
                    apothem = math.cos(math.pi / facets) if model == MODEL_PYRAMID else 1.0
                    slope = mu * apothem
                    for f in range(facets):
                        theta = 2.0 * math.pi * f / facets
                        cosine = math.cos(theta)
                        sine = math.sin(theta)
                        _put_row(out_rows, out_rhs, out_arm, out_code, m, arm, CODE_PYRAMID, 0.0)
                        for j in range(3):
                            u = (
                                cosine * rotations[arm, grapple + 3 * j]
                                + sine * rotations[arm, grapple + 3 * j + 1]
                            )
                            out_rows[m, j] = u - slope * rotations[arm, grapple + 3 * j + 2]
                        m += 1
                gamma = spec[arm, SPEC_TORSION_MU]
                if math.isfinite(gamma):
                    for sign in (1.0, -1.0):
                        _put_row(out_rows, out_rhs, out_arm, out_code, m, arm, CODE_TORSION, 0.0)
                        for j in range(3):
                            z = rotations[arm, grapple + 3 * j + 2]
                            out_rows[m, j] = -gamma * z
                            out_rows[m, 3 + j] = z if sign > 0.0 else -z
                        m += 1
            for part in range(2):
                bound = spec[arm, SPEC_FORCE_NORM_MAX + part]
                if math.isfinite(bound):
                    for i in range(3):
                        for j in range(3):
                            cone_matrices[k, i, j] = 1.0 if i == j else 0.0
                        cone_directions[k, i] = 0.0
                    cone_parts[k] = 3 * part
                    cone_sizes[k] = 3
                    cone_bounds[k] = bound
                    cone_arm[k] = arm
                    cone_code[k] = CODE_FORCE_NORM + part
                    k += 1
        for r in range(block_start[arm], block_start[arm + 1]):
            if blocks[r, BLOCK_AXES] != BLOCK_TASK:
                continue
            _put_row(
                out_rows, out_rhs, out_arm, out_code, m, arm, BLOCK_CODES + r, blocks[r, BLOCK_RHS]
            )
            for j in range(6):
                out_rows[m, j] = blocks[r, j]
            m += 1
    return m, k


def row_capacity(spec: Array, block_rows: int) -> int:
    """Room for the rows of the arms of `spec` and `block_rows` block rows: ROWS_PER_ARM per
    arm, a pyramid's facets and every block row (`build_limit_rows` writes at most that)."""
    capacity = ROWS_PER_ARM * spec.shape[0] + block_rows
    for arm in range(spec.shape[0]):
        if spec[arm, SPEC_HAS] != 0.0 and spec[arm, SPEC_HAS_FRICTION] != 0.0:
            # a pyramid, inscribed or circumscribed (the two consecutive model codes)
            if MODEL_PYRAMID <= spec[arm, SPEC_MODEL] <= MODEL_PYRAMID_OUTER:
                capacity += int(spec[arm, SPEC_FACETS])
    return capacity


def buffer_sections(capacity: int, cones: int) -> tuple[int, int, int, int, int, int]:
    """Where `pack_limit_rows` puts each part in its float and int buffers, for room for
    `capacity` rows and `cones` cones: the float buffer holds rhs, the cone bounds, directions
    (× 3) and matrices (× 9), then the slacks (rows + cones); the int buffer the rows' arms and
    codes, the cones' parts, sizes, arms and codes, then the active positions (rows + cones).
    Returns (cone bounds, cone directions, cone matrices, slacks) in the float buffer and
    (cone ints, active) in the int buffer; each cone int part is `cones` long."""
    return (
        capacity,
        capacity + cones,
        capacity + 4 * cones,
        capacity + 13 * cones,
        2 * capacity,
        2 * capacity + 4 * cones,
    )


def buffer_sizes(capacity: int, cones: int) -> tuple[int, int]:
    """The float and int buffer lengths of `pack_limit_rows`."""
    return 2 * capacity + 14 * cones, 3 * capacity + 5 * cones


def pack_limit_rows(
    spec: Array,
    rotations: Array,
    blocks: Array,
    block_start: IndexArray,
    rows: Array,
    floats: Array,
    ints: IndexArray,
) -> tuple[int, int]:
    """`build_limit_rows` into one row array and two flat buffers (`buffer_sections`): one
    call with few arguments."""
    capacity = rows.shape[0]
    cones = CONES_PER_ARM * spec.shape[0]
    bounds, directions, matrices, _, cone_ints, _ = buffer_sections(capacity, cones)
    return build_limit_rows(
        spec, rotations, blocks, block_start, rows, floats[:capacity], ints[:capacity],
        ints[capacity : 2 * capacity],
        floats[matrices : matrices + 9 * cones].reshape((cones, 3, 3)),
        ints[cone_ints : cone_ints + cones], ints[cone_ints + cones : cone_ints + 2 * cones],
        floats[directions : directions + 3 * cones].reshape((cones, 3)),
        floats[bounds : bounds + cones], ints[cone_ints + 2 * cones : cone_ints + 3 * cones],
        ints[cone_ints + 3 * cones : cone_ints + 4 * cones],
    )  # fmt: skip


def request_rotations(spec: Array, arm_out: Array, summary_row: Array) -> Array:
    """The arms' rotations (n, ROTATION_FIELDS) from a request kernel run
    (`allocsvc.kernels.request_rows`): R_G from each arm's ``ARM_OUT_GRAPPLE_ROTATION``, R_F by
    its ``SPEC_FRAME`` (R_G, R_L from ``OUT_LOAD_ROTATION``, or I)."""
    n = spec.shape[0]
    rotations = np.empty((n, ROTATION_FIELDS))
    for arm in range(n):
        frame = spec[arm, SPEC_FRAME]
        for i in range(9):
            rotations[arm, ROTATION_GRAPPLE + i] = arm_out[arm, ARM_OUT_GRAPPLE_ROTATION + i]
            if frame == FRAME_LOAD:
                value = summary_row[OUT_LOAD_ROTATION + i]
            elif frame == FRAME_TASK:
                value = 1.0 if i % 4 == 0 else 0.0
            else:
                value = arm_out[arm, ARM_OUT_GRAPPLE_ROTATION + i]
            rotations[arm, ROTATION_FRAME + i] = value
    return rotations


def request_limit_rows(
    spec: Array,
    blocks: Array,
    block_start: IndexArray,
    arm_out: Array,
    summary_row: Array,
    rows: Array,
    floats: Array,
    ints: IndexArray,
) -> tuple[int, int]:
    """`pack_limit_rows` of one request, its rotations from the request kernel's outputs (its
    arms' rows of ``arm_out`` and its ``summary`` row: `request_rotations`)."""
    rotations = request_rotations(spec, arm_out, summary_row)
    return pack_limit_rows(spec, rotations, blocks, block_start, rows, floats, ints)


def request_limit_standing(
    spec: Array,
    blocks: Array,
    block_start: IndexArray,
    arm_out: Array,
    summary_row: Array,
    fast_tolerance: float,
    active_tolerance: float,
    rows: Array,
    floats: Array,
    ints: IndexArray,
) -> tuple[int, int, float, int]:
    """`pack_limit_standing` of one request's closed form: rotations, φ (``ARM_OUT_WRENCH``) and
    h (``OUT_REQUIRED_WRENCH``) from the request kernel's outputs."""
    rotations = request_rotations(spec, arm_out, summary_row)
    n = arm_out.shape[0]
    phi = np.empty(6 * n)
    for arm in range(n):
        for j in range(6):
            phi[6 * arm + j] = arm_out[arm, ARM_OUT_WRENCH + j]
    h = summary_row[OUT_REQUIRED_WRENCH : OUT_REQUIRED_WRENCH + 6]
    return pack_limit_standing(
        spec, rotations, blocks, block_start, phi, h,
        fast_tolerance, active_tolerance, rows, floats, ints,
    )  # fmt: skip


def pack_limit_standing(
    spec: Array,
    rotations: Array,
    blocks: Array,
    block_start: IndexArray,
    phi: Array,
    h: Array,
    fast_tolerance: float,
    active_tolerance: float,
    rows: Array,
    floats: Array,
    ints: IndexArray,
) -> tuple[int, int, float, int]:
    """`pack_limit_rows`, then `limit_standing` of φ on them (slacks and active positions into
    their buffer sections): (rows, cones, s, active count or −1) in one call."""
    m, k = pack_limit_rows(spec, rotations, blocks, block_start, rows, floats, ints)
    capacity = rows.shape[0]
    cones = CONES_PER_ARM * spec.shape[0]
    bounds, directions, matrices, slacks, cone_ints, active = buffer_sections(capacity, cones)
    unit, count = limit_standing(
        rows[:m], floats[:m], ints[:m],
        floats[matrices : matrices + 9 * k].reshape((k, 3, 3)), ints[cone_ints : cone_ints + k],
        floats[directions : directions + 3 * k].reshape((k, 3)), floats[bounds : bounds + k],
        ints[cone_ints + 2 * cones : cone_ints + 2 * cones + k], phi, h, fast_tolerance,
        active_tolerance, floats[slacks : slacks + m + k], ints[active : active + m + k],
    )  # fmt: skip
    return m, k, unit, count


def scale_of_arrays(h: Array, phi: Array) -> float:
    """s = max(max|h|, max|φ|) [N or N m]; 1 when both are zero, and when h holds a NaN
    (`allocsvc.allocation.limits.verification.scale_of` is this rule on any arrays)."""
    s = 0.0
    for i in range(h.shape[0]):
        v = abs(h[i])
        if v > s or math.isnan(v):  # ndarray.max(): a NaN propagates
            s = v
    big = 0.0
    for i in range(phi.shape[0]):
        v = abs(phi[i])
        if v > big or math.isnan(v):
            big = v
    if phi.shape[0] > 0 and big > s:  # Python's max(s, big): s unless big is larger
        s = big
    return s if s > 0.0 else 1.0


def limit_standing(
    rows: Array,
    rhs: Array,
    row_arm: IndexArray,
    cone_matrices: Array,
    cone_parts: IndexArray,
    cone_directions: Array,
    cone_bounds: Array,
    cone_arm: IndexArray,
    phi: Array,
    h: Array,
    fast_tolerance: float,
    active_tolerance: float,
    slacks: Array,
    active: IndexArray,
) -> tuple[float, int]:
    """φ against the packed limits: (s, number of active limits), or (s, −1) when one breaks.

    Parameters
    ----------
    phi, h
        The closed form φ (6n) and the required wrench h (6) [N, N m], task axes.
    fast_tolerance, active_tolerance
        Relative to s: a limit violated by more than ``fast_tolerance · s`` breaks the fast path
        (so does a NaN slack); one whose slack is at most ``active_tolerance · s`` is active.
    slacks
        Out (rows + cones): every slack, rows then cones [N or N m] (`limit_slacks`).
    active
        Out (rows + cones): the positions of the active limits, in order, its first `count`.
    """
    smallest = limit_slacks(
        rows, rhs, row_arm, cone_matrices, cone_parts, cone_directions, cone_bounds, cone_arm,
        phi, slacks,
    )  # fmt: skip
    unit = scale_of_arrays(h, phi)
    if max(0.0, -smallest) > fast_tolerance * unit or math.isnan(smallest):
        return unit, -1
    bound = active_tolerance * unit
    count = 0
    for r in range(slacks.shape[0]):
        if slacks[r] <= bound:
            active[count] = r
            count += 1
    return unit, count


ENTRIES = (
    "pack_limit_rows",
    "pack_limit_standing",
    "request_limit_rows",
    "request_limit_standing",
    "limit_standing",
)
"""The functions `compiled` compiles, each with `HELPERS` inline."""

HELPERS = (
    "limit_slacks",
    "scale_of_arrays",
    "_put_row",
    "build_limit_rows",
    "buffer_sections",
    "pack_limit_rows",
    "limit_standing",
    "pack_limit_standing",
    "request_rotations",
)
"""The functions the entries call."""


def kernel(name: str, *, compiled: bool | None = None) -> Kernel:
    """The limit kernel `name` (one of `ENTRIES`): compiled once `install` has run (the
    request kernel's warm-up runs it), interpreted before that, without numba, or when
    `compiled` is False."""
    return _kernels.get(name, compiled=compiled)


def install() -> None:
    """Compile (or load from numba's cache) every entry and run each once; once per process.
    A failure is logged and leaves the interpreted kernels serving."""
    _kernels.install()


def _compile() -> dict[str, Kernel]:
    """Every entry compiled, the request kernel's module as base (its layout constants are
    inlined too, so they key numba's cache), and run once."""
    from . import request_rows
    from .programs import compile_entry

    module = sys.modules[__name__]
    compiled = {name: compile_entry(module, name, base=request_rows) for name in ENTRIES}
    for name, function in compiled.items():
        _TRIVIAL_CALLS[name](function)
    return compiled


_kernels = CompiledSet(
    "the limit kernels", {name: quiet(globals()[name]) for name in ENTRIES}, _compile
)


def _trivial_standing(function: Kernel) -> None:
    none = np.zeros(0, dtype=np.int64)
    function(
        np.zeros((1, 6)), np.zeros(1), np.zeros(1, dtype=np.int64), np.zeros((0, 3, 3)), none,
        np.zeros((0, 3)), np.zeros(0), none, np.zeros(6), np.zeros(6), 1e-10, 1e-6,
        np.empty(1), np.empty(1, dtype=np.int64),
    )  # fmt: skip


def _trivial_pack(function: Kernel, standing: bool, request: bool = False) -> None:
    spec = np.zeros((1, SPEC_FIELDS))
    floats, ints = buffer_sizes(ROWS_PER_ARM, CONES_PER_ARM)
    start = np.zeros(2, dtype=np.int64)
    arguments: tuple[Any, ...] = (spec, np.zeros((0, BLOCK_FIELDS)), start)
    if not request:
        arguments = (spec, np.zeros((1, ROTATION_FIELDS)), *arguments[1:])
    if request:
        arguments += (np.zeros((1, ARM_OUT_FIELDS)), np.zeros(OUT_FIELDS))
        if standing:
            arguments += (1e-10, 1e-6)
    elif standing:
        arguments += (np.zeros(6), np.zeros(6), 1e-10, 1e-6)
    function(
        *arguments, np.empty((ROWS_PER_ARM, 6)), np.empty(floats), np.empty(ints, dtype=np.int64)
    )


_TRIVIAL_CALLS: dict[str, Callable[[Kernel], None]] = {
    "pack_limit_rows": lambda function: _trivial_pack(function, False),
    "pack_limit_standing": lambda function: _trivial_pack(function, True),
    "request_limit_rows": lambda function: _trivial_pack(function, False, True),
    "request_limit_standing": lambda function: _trivial_pack(function, True, True),
    "limit_standing": _trivial_standing,
}
