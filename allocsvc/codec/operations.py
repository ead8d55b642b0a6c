"""The operations a request can ask for, one function each: parsed JSON item → reply object.

The service exposes each under ``<prefix>/<name>``; the CLI as a subcommand. New operations
(motion, plan) register here and nowhere else.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from ..errors import AllocError, OutOfRange, TooLarge
from ..robots.models import MAX_ROBOT_JOINTS, MAX_URDF_BYTES, registry_models
from ..solvers import available_solvers, default_cross_check_solver
from ..version import __version__
from .caps import Caps
from .deadline import check_deadline
from .decompose import handle_decompose
from .envelope import SCHEMA_VERSION, check_envelope, envelope
from .motion import decode_plan, encode_plan, handle_motion, run_plan
from .schemas import validator
from .solve import SOLVE_REQUEST_MAX_DEPTH, locate_out_of_range, solve_items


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
    """

    single: bool = True
    cross_check_single: bool = False
    caps: Caps = field(default_factory=Caps)
    info: dict[str, Any] = field(default_factory=dict)
    received_at: float | None = None

    def received(self, at: float) -> OperationContext:
        """This context with `received_at` set (a dict copy: far cheaper, once per query, than
        `dataclasses.replace` or `copy.copy`)."""
        context = object.__new__(OperationContext)
        context.__dict__.update(self.__dict__)
        context.__dict__["received_at"] = at
        return context


def _check_arm_count(item: Any, caps: Caps) -> None:
    if isinstance(item, dict) and isinstance(item.get("arms"), list):
        if len(item["arms"]) > caps.max_arms:
            raise TooLarge(f"{len(item['arms'])} arms exceed the cap of {caps.max_arms}", "/arms")


def solve_operation(item: Any, context: OperationContext) -> dict[str, Any]:
    """One ``solve`` request → its reply (``infeasible`` raises only with options.strict)."""
    (result,) = solve_batch([item], context, context.received_at)
    if isinstance(result, AllocError):
        raise result
    return result


def solve_batch(
    items: list[Any], context: OperationContext, received_at: float | None = None
) -> list[dict[str, Any] | AllocError]:
    """Every ``solve`` request of `items` in one pass (`allocsvc.codec.solve.solve_items`);
    `received_at`: the payload's `time.monotonic()` at receipt [s] (for a lone payload the one
    `allocsvc.codec.dispatch.handle_payload` read, no context copy); None: the context's."""
    return solve_items(
        items,
        context.single and context.cross_check_single,
        context.caps.max_arms,
        context.received_at if received_at is None else received_at,
    )


def decompose_operation(item: Any, context: OperationContext) -> dict[str, Any]:
    """One ``decompose`` request → its reply."""
    _check_arm_count(item, context.caps)
    return handle_decompose(item)


def motion_operation(item: Any, context: OperationContext) -> dict[str, Any]:
    """One ``motion`` request → its reply (hand motions along a load trajectory, eq. 1–5)."""
    _check_arm_count(item, context.caps)
    return handle_motion(item, context.received_at)


def plan_operation(item: Any, context: OperationContext) -> dict[str, Any]:
    """One ``plan`` request → its reply (hand motions plus nominal wrenches per sample)."""
    _check_arm_count(item, context.caps)
    request = decode_plan(item, default_cross_check=context.single and context.cross_check_single)
    try:
        plan = run_plan(request, context.received_at)
    except OutOfRange as error:
        raise locate_out_of_range(error, given_h=False) from None
    reply = encode_plan(request, plan)
    check_deadline(item, context.received_at, "after the plan")  # never a late answer
    return reply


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
                "max_urdf_bytes": MAX_URDF_BYTES,
                "max_robot_joints": MAX_ROBOT_JOINTS,
                "max_columnar_problems": context.caps.max_columnar_problems,
            },
            "robots": [robot.describe() for robot in registry_models()],
        }
    )
    reply.update(context.info)
    return reply


Operation = Callable[[Any, OperationContext], dict[str, Any]]
BatchOperation = Callable[
    [list[Any], OperationContext, float | None], list[dict[str, Any] | AllocError]
]

OPERATIONS: dict[str, Operation] = {
    "solve": solve_operation,
    "decompose": decompose_operation,
    "info": info_operation,
    "motion": motion_operation,
    "plan": plan_operation,
}

BATCH_OPERATIONS: dict[str, BatchOperation] = {"solve": solve_batch}
"""Operations that answer a whole batch in one pass (one reply or error per item, in order);
the others run item by item."""

BATCH_ITEM_MAX_DEPTH = {"solve": SOLVE_REQUEST_MAX_DEPTH + 1}
"""Levels a batch of schema-valid items nests at most (the batch array, then the item): only
the items a batch operation refuses need the nesting walk."""
