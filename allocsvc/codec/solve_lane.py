"""The solve fast lane: JSON requests → packed rows → `allocsvc.kernels.packed` → reply objects.

The reference path (`allocsvc.codec.solve.decode_solve` → `allocsvc.allocation.allocate.allocate` →
`encode_solve`) serves every request; this lane serves the common ones in a fraction of the
time, and only those whose answer it can certify is the reference path's (docs/design.md §4 replies,
same fields, same numbers to rounding — tests/test_solve_lane.py compares the two on seeded
random requests and on every vector). A request takes the lane when all of these hold:

- it is valid against ``solve.request.schema.json`` (the same compiled validator);
- no arm has limits, no ``internal_wrench``, every cost is ``weight`` or ``diagonal`` (or
  omitted), arm names are unique, at most `Caps.max_arms` arms;
- the options ask for the closed form (``method`` ``auto`` or ``closed_form``, no
  ``return_distribution``) and name only installed solvers; a cross-check, asked or by
  default, is the reference path's own (`allocsvc.allocation.allocate.cross_check_closed_form`, the
  equivalent QP re-solved by a solver) on the lane's answer;
- its ``deadline_ms``, if any, has not passed before or after the solve.

and the kernel then certifies it (`allocsvc.kernels.packed`: unit quaternions, SPD inertia, finite
numbers, a condition number and a residual that cannot trigger a warning). Anything else —
including every request that must be refused — goes to the reference path, which answers or
refuses it as it always has. The lane never produces an error of its own.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..allocation.allocate import cross_check_closed_form
from ..core.cost import cost_in_task
from ..core.grasp import grasp_blocks
from ..core.load import STANDARD_GRAVITY_IN_TASK
from ..core.problem import AllocationProblem
from ..errors import AllocError
from ..kernels import packed
from ..solvers import SOLVERS
from ..solvers.cross_check import CrossCheck
from .envelope import SCHEMA_VERSION
from .schemas import compiled
from .solve import encode_cross_check, solve_reply

Array = NDArray[np.float64]

SOLVE_REQUEST_MAX_DEPTH = 6
"""Levels a schema-valid solve request nests at most (the request object is level 1).

Deepest paths: /arms/i/cost/matrix/row (request, arms, arm, cost, matrix, row) and
/arms/i/limits/force_min (5). tests/test_solve_lane.py checks the deepest valid request.
"""

WARM_UP_MIN_ITEMS = 1000
"""A batch this large loads the kernel (≈ 0.6 s, ≈ 6 s the first time on a machine) if no one
has: the reference path would take ≈ 0.3 s per 1000 items. Smaller requests take the reference
path until the kernel is ready (`allocsvc.kernels.packed.start_warm_up`, called by the service)."""

_ZERO3 = (0.0, 0.0, 0.0)
_ZERO6 = (0.0,) * 6
_ONES6 = (1.0,) * 6
_IDENTITY_QUATERNION = (0.0, 0.0, 0.0, 1.0)
_IDENTITY3 = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)
_GRAVITY = tuple(float(g) for g in STANDARD_GRAVITY_IN_TASK)
_EMPTY: dict[str, Any] = {}
_FRAME_CODES = {
    "task": packed.COST_FRAME_TASK,
    "load": packed.COST_FRAME_LOAD,
    "grapple": packed.COST_FRAME_GRAPPLE,
}
_LANE_OPTIONS = frozenset(
    {
        "method",
        "solver",
        "cross_check_solver",
        "cross_check",
        "strict",
        "on_infeasible",
        "deadline_ms",
        "return_distribution",
    }
)
_is_valid_solve = compiled("solve.request.schema.json").is_valid


def _lane_cross_check(item: Any, default_cross_check: bool, max_arms: int) -> bool | None:
    """None if `item` is not for the lane (the list in the docstring), else its cross-check."""
    if not isinstance(item, dict):
        return None
    try:
        if not _is_valid_solve(item):
            return None
    except ValueError:  # not plain JSON data (numpy scalars from a library caller)
        return None
    if item.get("schema_version", SCHEMA_VERSION) != SCHEMA_VERSION:
        return None  # newer: unsupported_version from the reference path
    options = item.get("options")
    cross_check = default_cross_check
    if options:
        if not _LANE_OPTIONS.issuperset(options):
            return None
        if options.get("method") == "qp" or options.get("return_distribution"):
            return None
        if options.get("cross_check") is not None:
            cross_check = options["cross_check"]
        for key in ("solver", "cross_check_solver"):
            name = options.get(key)
            if name is not None and name not in SOLVERS:
                return None
    if item.get("internal_wrench") is not None or len(item["arms"]) > max_arms:
        return None
    return bool(cross_check)


def _load_row(item: dict[str, Any]) -> list[Any]:
    """The `allocsvc.kernels.packed` load row of a request (defaults as the schema states them)."""
    load = item["load"]
    pose = load.get("pose") or _EMPTY
    twist = load.get("twist") or _EMPTY
    acceleration = load.get("acceleration") or _EMPTY
    task = item.get("task_wrench") or _EMPTY
    given = item.get("required_wrench")
    inertia = load.get("inertia")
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
        *item.get("gravity", _GRAVITY),
        *task.get("force", _ZERO3),
        *task.get("torque", _ZERO3),
        *(_ZERO6 if given is None else (*given.get("force", _ZERO3), *given.get("torque", _ZERO3))),
        0.0 if given is None else 1.0,
        0.0 if inertia is None else 1.0,
    ]


def _arm_rows(arms: list[dict[str, Any]]) -> tuple[list[Any], list[str]] | None:
    """The arm rows and names of a request; None if an arm has limits, a cost matrix or a
    reused name."""
    rows: list[Any] = []
    names: list[str] = []
    for arm in arms:
        if arm.get("limits"):
            return None
        cost = arm.get("cost")
        if cost is None:
            diagonal: Any = _ONES6
        else:
            diagonal = cost.get("diagonal")
            if diagonal is None:
                weight = cost.get("weight")
                if weight is None:  # a full matrix: the reference path checks it is SPD
                    return None
                diagonal = (weight,) * 6
        grapple = arm["grapple"]
        rows += [
            *grapple.get("position", _ZERO3),
            *grapple.get("orientation", _IDENTITY_QUATERNION),
            *diagonal,
            _FRAME_CODES[arm.get("cost_frame", "task")],
        ]
        names.append(arm["name"])
    return (rows, names) if len(set(names)) == len(names) else None


def _deadline_passed(item: dict[str, Any], received_at: float | None) -> bool:
    options = item.get("options")
    budget = options.get("deadline_ms") if options else None
    if budget is None or received_at is None:
        return False
    return (time.monotonic() - received_at) * 1e3 > budget


def fast_solve_replies(
    items: Sequence[Any],
    default_cross_check: bool,
    max_arms: int,
    received_at: float | None = None,
) -> dict[int, dict[str, Any]]:
    """Replies for the items of `items` the lane serves, by index; the others are left out.

    Parameters
    ----------
    items
        Parsed solve requests (a batch, or one request as a list of one).
    default_cross_check
        What an omitted or null ``options.cross_check`` means for these items.
    max_arms
        Requests with more arms are left to the reference path (which refuses them).
    received_at
        `time.monotonic()` at receipt [s], for ``options.deadline_ms``.
    """
    if not packed.available:
        return {}
    if not packed.ready():
        if len(items) < WARM_UP_MIN_ITEMS or packed.warming():
            # Not worth 0.6 s of loading here, or being loaded (the service's background
            # warm-up, which may be compiling for seconds on a fresh machine): don't wait.
            return {}
        packed.warm_up()
    indices: list[int] = []
    checks: list[bool] = []
    arm_names: list[list[str]] = []
    deadlines = received_at is not None
    load_values: list[Any] = []
    arm_values: list[Any] = []
    arm_start = [0]
    for index, item in enumerate(items):
        check = _lane_cross_check(item, default_cross_check, max_arms)
        if check is None:
            continue
        gathered = _arm_rows(item["arms"])
        if gathered is None or (deadlines and _deadline_passed(item, received_at)):
            continue
        load_values += _load_row(item)
        arm_values += gathered[0]
        arm_names.append(gathered[1])
        arm_start.append(arm_start[-1] + len(item["arms"]))
        indices.append(index)
        checks.append(check)
    if not indices:
        return {}
    try:
        loads = np.array(load_values, dtype=float).reshape(len(indices), packed.LOAD_FIELDS)
        arms = np.array(arm_values, dtype=float).reshape(-1, packed.ARM_FIELDS)
    except (OverflowError, TypeError, ValueError):  # an integer beyond float range, say
        return {}
    outputs, summary = packed.solve_packed(loads, arms, np.array(arm_start, dtype=np.int64))
    wrench_rows = outputs[:, packed.OUT_WRENCH : packed.OUT_WRENCH + 6].tolist()
    replies: dict[int, dict[str, Any]] = {}
    for position, (index, row) in enumerate(zip(indices, summary.tolist(), strict=True)):
        item = items[index]
        if row[packed.SUMMARY_STATUS] != packed.SOLVED or (
            deadlines and _deadline_passed(item, received_at)
        ):
            continue
        first, last = arm_start[position], arm_start[position + 1]
        status, cross_check = "optimal", None
        if checks[position]:
            try:
                cross_check, status = _cross_check(item, outputs[first:last], arms[first:last], row)
            except AllocError:  # no solver installed, say: the reference path says so
                continue
        reply = solve_reply(
            item,
            status,
            "closed_form",
            arm_names[position],
            wrench_rows[first:last],
            row[packed.SUMMARY_REQUIRED_WRENCH : packed.SUMMARY_REQUIRED_WRENCH + 6],
            row[packed.SUMMARY_COST],
            row[packed.SUMMARY_RESIDUAL],
        )
        if cross_check is not None:
            reply["cross_check"] = encode_cross_check(cross_check)
        reply["warnings"] = []
        replies[index] = reply
    return replies


def _cross_check(
    item: dict[str, Any], outputs: Array, arms: Array, summary_row: list[float]
) -> tuple[CrossCheck, str]:
    """The reference cross-check (`allocsvc.allocation.allocate`) of one lane answer.

    B and C in task axes are rebuilt from the kernel's levers and cost-frame rotations, C_i by
    the reference path's own `cost_in_task`.
    """
    rotations = outputs[:, packed.OUT_COST_ROTATION : packed.OUT_COST_ROTATION + 9]
    diagonals = arms[:, packed.ARM_COST : packed.ARM_COST + 6]
    problem = AllocationProblem(
        grasp_blocks=grasp_blocks(outputs[:, packed.OUT_LEVER : packed.OUT_LEVER + 3], np.zeros(3)),
        cost_blocks=np.stack(
            [
                cost_in_task(np.diag(diagonal), rotation.reshape(3, 3))
                for diagonal, rotation in zip(diagonals, rotations, strict=True)
            ]
        ),
        required_wrench=np.array(
            summary_row[packed.SUMMARY_REQUIRED_WRENCH : packed.SUMMARY_REQUIRED_WRENCH + 6]
        ),
        arm_names=tuple(arm["name"] for arm in item["arms"]),
    )
    phi = outputs[:, packed.OUT_WRENCH : packed.OUT_WRENCH + 6].reshape(-1)
    options = item.get("options") or _EMPTY
    return cross_check_closed_form(problem, phi, options.get("cross_check_solver"))
