"""A request's ``limits`` objects → packed limit rows (or `ArmLimits`), with JSON Pointers.

The schema checks shapes and signs; `parse_limits` checks what a schema cannot (min ≤ max per
component, normal_max ≥ normal_min, finiteness — the same checks `ArmLimits` and
`FrictionLimits` make, `allocsvc.allocation.limits.arm_limits`) and the frames are attached:
bounds in ``frame`` (grapple by default, or task, or load) and friction always in the grapple
frame, whose rotations the caller passes in. `decode_limit_constraints` takes every arm of a
request in one pass straight into the packed rows and cones of `LimitConstraints` (the solve
path); `decode_arm_limits` gives the library's `ArmLimits` of one arm (a limited problem's
`AllocationProblem`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from ..allocation.limits.arm_limits import (
    BOUND_FIELDS,
    MAX_FRICTION_FACETS,
    ArmLimits,
    Bound,
    FrictionLimits,
    check_friction,
    check_norm_bound,
    checked_bounds,
)
from ..allocation.limits.constraints import (
    LimitConstraints,
    LimitRowBuilder,
    spec_has_cones,
    spec_row,
    surface_block,
)
from ..allocation.limits.surface import SURFACE_ROW_NAMES
from ..errors import AllocError, InvalidRequest
from ..kernels import limit_rows

if TYPE_CHECKING:
    from .robot import RobotArms

Array = NDArray[np.float64]


def _number(value: Any, path: str, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InvalidRequest(f"{what} must be a number", path)
    try:
        number = float(value)
    except OverflowError:  # an integer beyond float64 (a library caller's)
        number = math.inf
    if not math.isfinite(number):
        raise InvalidRequest(f"{what} must be finite", path)
    return number


def _bound(values: Any, path: str, name: str) -> list[float | None]:
    """A 3-component bound; null components are unbounded."""
    if not isinstance(values, list) or len(values) != 3:
        raise InvalidRequest(f"{name} must be an array of 3 numbers (or nulls)", path)
    if all(v is None or (type(v) is float and math.isfinite(v)) for v in values):
        return values  # the usual JSON bound: no per-component messages to prepare
    return [
        None if v is None else _number(v, f"{path}/{k}", f"{name}[{k}]")
        for k, v in enumerate(values)
    ]


FrictionFields = tuple[
    float, float, float | None, str, int, float | None, float | None, float | None
]
"""mu, normal_min, normal_max, model, facets, torsion_mu, half_length, half_width."""


def _friction(obj: dict[str, Any], path: str) -> FrictionFields:
    if not isinstance(obj, dict):
        raise InvalidRequest("friction must be an object", path)
    if "mu" not in obj:
        raise InvalidRequest("missing required field(s): mu", path + "/mu")
    normal_max = obj.get("normal_max")
    torsion_mu = obj.get("torsion_mu")
    facets = obj.get("facets", 4)
    patch = obj.get("patch") or {}
    model = obj.get("model", "cone")
    if model == "surface" and not patch:
        raise InvalidRequest("a surface contact needs a patch", path + "/patch")
    if isinstance(facets, bool) or not isinstance(facets, int):
        if not (isinstance(facets, float) and facets.is_integer()):
            raise InvalidRequest(
                f"facets must be an integer from 3 to {MAX_FRICTION_FACETS}", path + "/facets"
            )
    try:
        half = {
            name: _number(patch[name], f"{path}/patch/{name}", name)
            for name in ("half_length", "half_width")
            if name in patch
        }
        fields: FrictionFields = (
            _number(obj["mu"], path + "/mu", "mu"),
            _number(obj.get("normal_min", 0.0), path + "/normal_min", "normal_min"),
            None if normal_max is None else _number(normal_max, path + "/normal_max", "normal_max"),
            model,
            int(facets),
            None if torsion_mu is None else _number(torsion_mu, path + "/torsion_mu", "torsion_mu"),
            half.get("half_length"),
            half.get("half_width"),
        )
        check_friction(*fields)
    except AllocError as error:
        if error.path is not None and error.path.startswith(path):
            raise
        raise error.at(path) from None
    return fields


class ParsedLimits(NamedTuple):
    """One arm's ``limits`` object, checked: what the row builder and `ArmLimits` take."""

    frame: str
    bounds: tuple[Bound, Bound, Bound, Bound]
    """force_min, force_max, torque_min, torque_max: 3 components (±inf where null) or None."""
    force_norm_max: float | None
    torque_norm_max: float | None
    friction: FrictionFields | None


def parse_limits(limits: Any, path: str) -> ParsedLimits:
    """Check one arm's (schema-valid) ``limits`` object: what a schema cannot check (min ≤ max
    per component, normal_max ≥ normal_min, finiteness, …), with JSON Pointers under `path`.

    Raises
    ------
    InvalidRequest
        With a JSON Pointer to the offending value, e.g. ``/arms/0/limits/force_max/2`` when
        force_max[2] < force_min[2], ``/arms/0/limits/friction/mu`` when μ < 0.
    """
    if not isinstance(limits, dict):
        raise InvalidRequest("limits must be an object", path)
    frame = limits.get("frame", "grapple")
    if frame not in ("grapple", "load", "task"):
        raise InvalidRequest("frame must be grapple, task or load", path + "/frame")
    given = [
        None if limits.get(name) is None else _bound(limits[name], f"{path}/{name}", name)
        for name in BOUND_FIELDS
    ]
    norms = [
        None if limits.get(name) is None else _number(limits[name], f"{path}/{name}", name)
        for name in ("force_norm_max", "torque_norm_max")
    ]
    friction_object = limits.get("friction")
    friction = None if friction_object is None else _friction(friction_object, path + "/friction")
    try:
        bounds = checked_bounds(*given)  # type: ignore[arg-type]
        check_norm_bound("force_norm_max", norms[0])
        check_norm_bound("torque_norm_max", norms[1])
    except AllocError as error:
        raise error.at(path) from None
    return ParsedLimits(frame, bounds, norms[0], norms[1], friction)


def decode_arm_limits(
    limits: dict[str, Any] | None,
    rotation_grapple_to_task: Array,
    rotation_load_to_task: Array,
    path: str,
) -> ArmLimits | None:
    """The limits of one arm as the library's `ArmLimits`, or None when absent.

    Parameters
    ----------
    limits
        The arm's ``limits`` object (already schema-validated), or None.
    rotation_grapple_to_task
        R of the arm's grapple frame in the task frame (the grapple axes).
    rotation_load_to_task
        R_L, the load frame in the task frame (the load axes).
    path
        JSON Pointer of the limits object, e.g. ``/arms/0/limits``.

    Raises
    ------
    InvalidRequest
        As `parse_limits`.
    """
    if limits is None:
        return None
    parsed = parse_limits(limits, path)
    rotation_grapple = np.asarray(rotation_grapple_to_task, dtype=float)
    if parsed.frame == "grapple":
        rotation_frame = rotation_grapple
    elif parsed.frame == "load":
        rotation_frame = np.asarray(rotation_load_to_task, dtype=float)
    else:
        rotation_frame = np.eye(3)
    try:
        return ArmLimits(
            rotation_frame_to_task=rotation_frame,
            rotation_grapple_to_task=rotation_grapple,
            frame=parsed.frame,  # type: ignore[arg-type]
            friction=None if parsed.friction is None else FrictionLimits(*parsed.friction),  # type: ignore[arg-type]
            **{  # type: ignore[arg-type]
                name: None if bound is None else np.array(bound)
                for name, bound in zip(BOUND_FIELDS, parsed.bounds, strict=True)
            },
            force_norm_max=parsed.force_norm_max,
            torque_norm_max=parsed.torque_norm_max,
        )
    except AllocError as error:
        raise error.at(path) from None


def decode_limit_constraints(
    arms: Sequence[dict[str, Any]],
    arm_out: Array,
    summary_row: Array,
    robots: RobotArms | None = None,
) -> LimitConstraints:
    """`decode_limit_rows(...).build()`: the request's limits as `LimitConstraints`."""
    return decode_limit_rows(arms, arm_out, summary_row, robots).build()


def decode_limit_rows(
    arms: Sequence[dict[str, Any]],
    arm_out: Array,
    summary_row: Array,
    robots: RobotArms | None = None,
) -> LimitRowBuilder:
    """Every arm's ``limits`` (and its robot's effort rows) packed for the compiled row builder,
    in one pass: `LimitRowBuilder.build` gives the packed rows and cones, `.standing` the
    closed form's standing against them in the same call.

    The same rows, labels and order as `limit_constraints` of the `decode_arm_limits` of each
    arm (joined with its effort limits), built by the same `LimitRowBuilder` from the checked
    JSON values, with no `ArmLimits` in between: the request's limits path.

    Parameters
    ----------
    arms
        The request's (schema-valid) arm objects.
    arm_out, summary_row
        The request kernel's outputs of this request (`allocsvc.kernels.request_rows`: its
        arms' rows, C-contiguous, and its summary row): the rotations R_G and R_L, and the
        closed form φ and h that `LimitRowBuilder.standing` measures.
    robots
        The request's robots (`allocsvc.codec.robot.RobotArms`): each enforcing robot's effort
        rows join its arm's, after them.

    Raises
    ------
    InvalidRequest
        As `parse_limits`, at ``/arms/i/limits``; an enforced effort limit whose torque map is
        not finite at ``/arms/i/robot``.
    """
    builder = LimitRowBuilder(len(arms), (arm_out, summary_row))
    efforts = None if robots is None else robots.efforts
    for index, arm in enumerate(arms):
        arm_effort = None if efforts is None else efforts[index]
        effort = None if arm_effort is None else arm_effort.rows()
        limits = arm.get("limits")
        if limits is None:
            builder.add_arm(None, None, None, effort=effort)
            continue
        row, friction = arm_spec(limits, index)
        builder.add_spec(row, friction, effort)
    if robots is not None:
        robots.check_effort_maps()  # after every arm's limits, as `RobotArms.with_effort_limits`
    return builder


def arm_spec(limits: Any, index: int) -> tuple[list[float], FrictionFields | None]:
    """One arm's (schema-valid) ``limits`` object checked and packed as its spec row
    (`constraints.spec_row`, FRAME_* codes: R_F from the request kernel's outputs), with its
    friction fields (a surface pad's rows are built from them).

    Raises
    ------
    InvalidRequest
        As `parse_limits`, at ``/arms/<index>/limits``.
    """
    row = _box_spec(limits)
    if row is not None:  # the usual bounds: valid as they are (`_box_spec`)
        return row, None
    parsed = parse_limits(limits, f"/arms/{index}/limits")
    row = spec_row(
        _FRAME_CODES[parsed.frame], parsed.bounds, parsed.force_norm_max,
        parsed.torque_norm_max, parsed.friction,
    )  # fmt: skip
    return row, parsed.friction


class RequestLimitSpec(NamedTuple):
    """A request's limits packed while the request is decoded (`request_limit_spec`), for the
    one compiled call that builds their rows and settles the request
    (`allocsvc.allocation.limits.row_program.solve_request_limits`)."""

    values: list[float]
    """n × SPEC_FIELDS numbers, arm by arm (`limit_rows.SPEC_*`): they join the request's
    load and arm rows in one array."""
    blocks: Array
    """The surface pads' rows (`limit_rows.BLOCK_FIELDS` a row)."""
    block_start: NDArray[np.int64]
    """Arm a owns blocks[block_start[a] : block_start[a + 1]]."""
    block_names: tuple[str, ...]
    """The name of each block row (its code is `limit_rows.BLOCK_CODES` + its index)."""
    has_cones: bool
    """True if a limit needs a second-order cone."""
    error: AllocError | None
    """What the limits break (raised once the request kernel has not refused the request)."""


def request_limit_spec(arm_limits: Sequence[Any]) -> RequestLimitSpec:
    """Every arm's ``limits`` (None for an arm without) checked and packed as spec rows and
    surface-pad blocks; an error is kept, not raised (a refusal of the request kernel comes
    first, as before the limits were decoded in the request's pass)."""
    values: list[float] = []
    pads: dict[int, Array] | None = None
    has_cones = False
    try:
        for index, limits in enumerate(arm_limits):
            if limits is None:
                values += _NO_SPEC
                continue
            row = _box_spec(limits)
            if row is None:  # not the usual bounds (which have no cones and no pad)
                row, friction = arm_spec(limits, index)
                if friction is not None and friction[3] == "surface":
                    pads = pads or {}
                    pads[index] = surface_block(friction)
                if not has_cones and spec_has_cones(row):
                    has_cones = True
            values += row
    except AllocError as error:
        return RequestLimitSpec([], _NO_BLOCKS, _NO_STARTS, (), False, error)
    n = len(arm_limits)
    if pads is None:
        start = _BLOCK_STARTS.get(n)
        if start is None:
            start = _BLOCK_STARTS.setdefault(n, np.zeros(n + 1, dtype=np.int64))
        return RequestLimitSpec(values, _NO_BLOCKS, start, (), has_cones, None)
    starts = np.zeros(n + 1, dtype=np.int64)
    for index in range(n):
        pad = pads.get(index)
        starts[index + 1] = starts[index] + (0 if pad is None else pad.shape[0])
    return RequestLimitSpec(
        values, np.concatenate(list(pads.values())), starts,
        SURFACE_ROW_NAMES * len(pads), has_cones, None,
    )  # fmt: skip


_NO_SPEC = spec_row(None, None)
_NO_BLOCKS = np.zeros((0, limit_rows.BLOCK_FIELDS))
_NO_STARTS = np.zeros(1, dtype=np.int64)
_BLOCK_STARTS: dict[int, NDArray[np.int64]] = {}
"""The block starts of n arms without blocks (zeros; shared, read only by the kernel)."""


_FRAME_CODES = {
    "grapple": limit_rows.FRAME_GRAPPLE,
    "load": limit_rows.FRAME_LOAD,
    "task": limit_rows.FRAME_TASK,
}
_BOX_TEMPLATES = {
    frame: spec_row(code, (None, None, None, None)) for frame, code in _FRAME_CODES.items()
}
"""The spec row of a bounds-only limits object with no bound given, per frame."""
_BOX_SLOTS = {
    "force_min": (limit_rows.SPEC_FORCE_MIN, 1),
    "force_max": (limit_rows.SPEC_FORCE_MAX, 2),
    "torque_min": (limit_rows.SPEC_TORQUE_MIN, 4),
    "torque_max": (limit_rows.SPEC_TORQUE_MAX, 8),
}
"""Per bound its first field in the spec row and its bit (a quantity bounded on both sides
has bits 1 | 2 or 4 | 8)."""


def _box_spec(limits: Any) -> list[float] | None:
    """The spec row of a limits object `parse_limits` certainly accepts as it is: bounds only,
    each 3 finite floats or nulls, no quantity bounded both below and above (whose order needs
    checking); None for any other, which `parse_limits` then checks."""
    if type(limits) is not dict:
        return None
    template = _BOX_TEMPLATES.get(limits.get("frame", "grapple"))
    if template is None:
        return None
    row = template.copy()
    given = 0
    for name, values in limits.items():
        slot = _BOX_SLOTS.get(name)
        if slot is None:
            if name == "frame":
                continue
            return None
        if values is None:
            continue
        if type(values) is not list or len(values) != 3:
            return None
        start, bit = slot
        x, y, z = values
        # a finite float is written, a null leaves the template's unbounded ±inf
        if type(x) is float and x - x == 0.0:
            row[start] = x
        elif x is not None:
            return None
        if type(y) is float and y - y == 0.0:
            row[start + 1] = y
        elif y is not None:
            return None
        if type(z) is float and z - z == 0.0:
            row[start + 2] = z
        elif z is not None:
            return None
        given |= bit
    if given & 3 == 3 or given & 12 == 12:
        return None
    return row
