"""``solve`` requests → (`AllocationProblem`, `SolveOptions`) and `Allocation` → replies."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..allocation import Allocation, SolveOptions
from ..core.load import STANDARD_GRAVITY_IN_TASK, required_wrench
from ..core.problem import AllocationProblem
from ..errors import InvalidRequest, OutOfRange
from ..solvers import get_solver
from ..solvers.cross_check import CrossCheck
from .envelope import check_envelope, envelope
from .geometry import decode_geometry, decode_wrench, encode_wrench, vector
from .schemas import validator

_validate_solve = validator("solve.request.schema.json")


@dataclass(frozen=True)
class SolveRequest:
    """A decoded solve request."""

    problem: AllocationProblem
    options: SolveOptions
    raw: dict[str, Any]


def decode_solve(request: Any, default_cross_check: bool) -> SolveRequest:
    """Validate and convert one solve request.

    Parameters
    ----------
    request
        The parsed JSON object.
    default_cross_check
        What ``options.cross_check: null`` (or omitted) means here: on for a single request to
        the service, off for batches and the CLI.

    Raises
    ------
    InvalidRequest, UnsupportedVersion
        With a JSON Pointer to the offending field.
    """
    check_envelope(request)
    _validate_solve(request)
    given_h = "required_wrench" in request
    geometry = decode_geometry(request, need_dynamics=not given_h)
    if given_h:
        h = decode_wrench(request["required_wrench"], "/required_wrench")
    else:
        h = required_wrench(
            geometry.load,
            vector(request.get("gravity", STANDARD_GRAVITY_IN_TASK), "/gravity", 3),
            decode_wrench(request.get("task_wrench"), "/task_wrench"),
        )
    if not np.all(np.isfinite(h)):
        raise InvalidRequest(
            "the required wrench overflows the floating-point range",
            "/required_wrench" if given_h else "/load",
        )
    n = len(geometry.arm_names)
    internal = request.get("internal_wrench")
    internal_wrench = None if internal is None else vector(internal, "/internal_wrench", 6 * n)
    limits = _decode_limits(request, geometry)
    problem = AllocationProblem(
        grasp_blocks=geometry.grasp_blocks,
        cost_blocks=geometry.cost_blocks,
        required_wrench=h,
        arm_names=geometry.arm_names,
        internal_wrench=internal_wrench,
        limits=limits,
    )
    return SolveRequest(
        problem, _decode_options(request.get("options") or {}, default_cross_check), request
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


def _decode_limits(request: dict[str, Any], geometry: Any) -> tuple[Any, ...] | None:
    arms = request["arms"]
    if not any(arm.get("limits") for arm in arms):
        return None
    from .limits import decode_arm_limits

    return tuple(
        decode_arm_limits(arm.get("limits"), geometry, index, f"/arms/{index}/limits")
        for index, arm in enumerate(arms)
    )


def _decode_options(options: dict[str, Any], default_cross_check: bool) -> SolveOptions:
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


def _finite_or_none(value: float | None) -> float | None:
    return None if value is None or not math.isfinite(value) else float(value)


def solve_reply(
    raw: dict[str, Any],
    status: str,
    method: str,
    names: list[str] | tuple[str, ...],
    wrench_rows: list[list[float]] | None,
    required_wrench_row: list[float],
    cost: float | None,
    residual: float | None,
) -> dict[str, Any]:
    """The fields every solve reply starts with, from plain numbers (both solve paths use it).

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


def encode_cross_check(check: CrossCheck) -> dict[str, Any]:
    """The reply's ``cross_check`` object."""
    return {
        "solver": check.solver,
        "max_abs_diff": _finite_or_none(check.max_abs_diff),
        "tolerance": check.tolerance,
        "agrees": check.agrees,
    }


def encode_solve(request: SolveRequest, allocation: Allocation) -> dict[str, Any]:
    """The reply object of one solved request (docs/design.md §4, solve.reply.schema.json)."""
    names = request.problem.arm_names
    reply = solve_reply(
        request.raw,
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
    reply["warnings"] = [
        {
            "code": d.code,
            "message": d.message,
            **(
                {"condition_number": _finite_or_none(d.condition_number)}
                if d.condition_number is not None
                else {}
            ),
        }
        for d in allocation.diagnostics
    ]
    if allocation.distribution is not None:
        reply["distribution"] = np.asarray(allocation.distribution).tolist()
    return reply
