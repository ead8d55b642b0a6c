"""The operations a request can ask for, one function each: parsed JSON item → reply object.

The service exposes each under ``<prefix>/<name>``; the CLI as a subcommand. New operations
(motion, plan) register here and nowhere else.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from .. import __version__
from ..allocation import allocate
from ..errors import Infeasible, OutOfRange, SolverFailed, TooLarge
from ..solvers import available_solvers, default_cross_check_solver
from .caps import Caps
from .decompose import handle_decompose
from .envelope import SCHEMA_VERSION, check_envelope, envelope
from .motion import decode_plan, encode_plan, handle_motion, run_plan
from .schemas import validator
from .solve import decode_solve, encode_solve, locate_out_of_range
from .solve_lane import SOLVE_REQUEST_MAX_DEPTH, fast_solve_replies


@dataclass(frozen=True)
class OperationContext:
    """What an operation needs to know about where it runs.

    Attributes
    ----------
    single
        True for a lone request, False for an item of a batch.
    cross_check_single
        The default of ``options.cross_check`` for a lone request (the service: True unless
        started with ``--no-cross-check``; the CLI: False).
    caps
        Size caps.
    info
        Extra fields of the ``info`` reply (instance id, prefix, keys) from the service.
    received_at
        `time.monotonic()` when the payload arrived [s]: ``options.deadline_ms`` counts from it.
    fast_lane
        Let the operation's fast lane (`FAST_LANES`) serve what it can certify; False sends
        every item down the reference path (tests compare the two).
    """

    single: bool = True
    cross_check_single: bool = False
    caps: Caps = field(default_factory=Caps)
    info: dict[str, Any] = field(default_factory=dict)
    received_at: float | None = None
    fast_lane: bool = True

    def received(self, at: float) -> OperationContext:
        """This context with `received_at` set (a dict copy: far cheaper, once per query, than
        `dataclasses.replace` or `copy.copy`)."""
        context = object.__new__(OperationContext)
        context.__dict__.update(self.__dict__)
        context.__dict__["received_at"] = at
        return context


def _check_deadline(item: Any, context: OperationContext, stage: str) -> None:
    """Refuse (before) or cut (after) work past the request's ``options.deadline_ms``."""
    if context.received_at is None or not isinstance(item, dict):
        return
    options = item.get("options")
    budget = options.get("deadline_ms") if isinstance(options, dict) else None
    if not isinstance(budget, (int, float)) or isinstance(budget, bool) or budget <= 0:
        return
    elapsed_ms = (time.monotonic() - context.received_at) * 1e3
    if elapsed_ms > budget:
        raise SolverFailed(
            f"deadline of {budget:g} ms exceeded {stage} ({elapsed_ms:.3g} ms since receipt)",
            "/options/deadline_ms",
        )


def _check_arm_count(item: Any, caps: Caps) -> None:
    if isinstance(item, dict) and isinstance(item.get("arms"), list):
        if len(item["arms"]) > caps.max_arms:
            raise TooLarge(f"{len(item['arms'])} arms exceed the cap of {caps.max_arms}", "/arms")


def solve_operation(item: Any, context: OperationContext) -> dict[str, Any]:
    """One ``solve`` request → its reply (``infeasible`` raises only with options.strict)."""
    _check_arm_count(item, context.caps)
    request = decode_solve(item, default_cross_check=context.single and context.cross_check_single)
    _check_deadline(item, context, "before solving")
    try:
        allocation = allocate(request.problem, request.options)
    except OutOfRange as error:
        raise locate_out_of_range(error, "required_wrench" in request.raw) from None
    _check_deadline(item, context, "while solving")
    if allocation.status == "infeasible" and request.options.strict:
        raise Infeasible("no wrench distribution satisfies B·φ = h and the limits")
    return encode_solve(request, allocation)


def decompose_operation(item: Any, context: OperationContext) -> dict[str, Any]:
    """One ``decompose`` request → its reply."""
    _check_arm_count(item, context.caps)
    return handle_decompose(item)


def motion_operation(item: Any, context: OperationContext) -> dict[str, Any]:
    """One ``motion`` request → its reply (hand motions along a load trajectory, eq. 1–5)."""
    _check_arm_count(item, context.caps)
    return handle_motion(item)


def plan_operation(item: Any, context: OperationContext) -> dict[str, Any]:
    """One ``plan`` request → its reply (hand motions plus nominal wrenches per sample)."""
    _check_arm_count(item, context.caps)
    request = decode_plan(item, default_cross_check=context.single and context.cross_check_single)
    try:
        plan = run_plan(request)
    except OutOfRange as error:
        raise locate_out_of_range(error, given_h=False) from None
    return encode_plan(request, plan)


_validate_info = validator("info.request.schema.json")


def info_operation(item: Any, context: OperationContext) -> dict[str, Any]:
    """Version, schema version, solvers available and caps."""
    item = {} if item is None else item
    check_envelope(item)
    _validate_info(item)
    reply = envelope(item)
    reply.update(
        {
            "name": "allocsvc",
            "version": __version__,
            "schema_version": SCHEMA_VERSION,
            "solvers": available_solvers(),
            "default_solver": default_cross_check_solver(),
            "cross_check_solver": default_cross_check_solver(),
            "limits": {
                "max_payload_bytes": context.caps.max_payload_bytes,
                "max_arms": context.caps.max_arms,
                "max_batch": context.caps.max_batch,
                "max_depth": context.caps.max_depth,
            },
        }
    )
    reply.update(context.info)
    return reply


def solve_fast_lane(items: list[Any], context: OperationContext) -> dict[int, dict[str, Any]]:
    """Replies, by index, for the solve items the packed kernel certifies (codec.solve_lane)."""
    return fast_solve_replies(
        items,
        default_cross_check=context.single and context.cross_check_single,
        max_arms=context.caps.max_arms,
        received_at=context.received_at,
    )


Operation = Callable[[Any, OperationContext], dict[str, Any]]
FastLane = Callable[[list[Any], OperationContext], dict[int, dict[str, Any]]]

OPERATIONS: dict[str, Operation] = {
    "solve": solve_operation,
    "decompose": decompose_operation,
    "info": info_operation,
    "motion": motion_operation,
    "plan": plan_operation,
}

FAST_LANES: dict[str, FastLane] = {"solve": solve_fast_lane}
"""Operations with a fast lane: it answers the items it can (all of a batch at once), the
operation itself the rest, one by one. A lane never refuses: errors come from the operation.
A lane serves only schema-valid items, which nest at most `LANE_MAX_DEPTH` levels."""

LANE_MAX_DEPTH = SOLVE_REQUEST_MAX_DEPTH + 1
"""Levels a batch of fast-lane items nests at most (the batch array, then the item)."""
