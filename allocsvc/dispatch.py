"""Payload in, payload out: parsing, batches, caps and error mapping for every operation.

Shared by the Zenoh service and the CLI, so both follow DESIGN.md §4 to the letter:

- a JSON object gets a reply object, or — when it cannot be served — an error object that the
  service sends with ``reply_err``;
- a JSON array gets an array of the same length, in order, each item a reply or
  ``{"error": {..., "index": i}}`` for that item alone (its ``path`` relative to the item);
- no traceback ever leaves: unexpected exceptions are logged and reported as ``internal``.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, replace
from typing import Any

from .codec.json_io import dump_json, parse_json
from .errors import AllocError, InternalError, InvalidRequest, TooLarge
from .operations import OPERATIONS, OperationContext

LOG = logging.getLogger("allocsvc")


@dataclass(frozen=True)
class Outcome:
    """Result of one payload: ``ok`` False means the payload as a whole failed (reply_err)."""

    ok: bool
    body: bytes
    failed_items: int = 0


def _depth_exceeds(value: Any, limit: int) -> bool:
    """True if `value` nests deeper than `limit` arrays/objects (iterative: no recursion).

    Level by level: each level holds only containers, so scalars cost one type test and no
    tuple or generator per child (this runs on every request of the hot path).
    """
    level = [value] if isinstance(value, (dict, list)) else []
    depth = 1
    while level:
        if depth > limit:
            return True
        deeper = []
        for node in level:
            for child in node.values() if isinstance(node, dict) else node:
                if isinstance(child, (dict, list)):
                    deeper.append(child)
        level = deeper
        depth += 1
    return False


def run_item(operation: str, item: Any, context: OperationContext) -> dict[str, Any]:
    """Run one request; raise `AllocError` for anything that cannot be served."""
    try:
        return OPERATIONS[operation](item, context)
    except AllocError:
        raise
    except RecursionError:
        raise TooLarge("request nests too deeply") from None
    except Exception as exc:
        LOG.exception("internal error in %s", operation)
        raise InternalError(f"internal error ({type(exc).__name__}); see the service log") from exc


def error_item(error: AllocError, index: int) -> dict[str, Any]:
    """The per-item error object of a batch."""
    return error.to_wire(index=index)


def handle_parsed(
    operation: str, data: Any, context: OperationContext, check_depth: bool = True
) -> Outcome:
    """Handle an already-parsed payload (object or batch array).

    `check_depth` False skips the nesting walk when the caller knows the text cannot nest
    deeper than the cap (fewer opening brackets than `Caps.max_depth`).
    """
    if check_depth and _depth_exceeds(data, context.caps.max_depth):
        return Outcome(
            False,
            dump_json(
                TooLarge(f"payload nests deeper than {context.caps.max_depth} levels").to_wire()
            ),
        )
    if isinstance(data, list):
        if len(data) > context.caps.max_batch:
            error = TooLarge(f"batch of {len(data)} exceeds the cap of {context.caps.max_batch}")
            return Outcome(False, dump_json(error.to_wire()))
        item_context = replace(context, single=False)
        replies: list[dict[str, Any]] = []
        failed = 0
        for index, item in enumerate(data):
            try:
                replies.append(run_item(operation, item, item_context))
            except AllocError as error:
                failed += 1
                replies.append(error_item(error, index))
        return Outcome(True, dump_json(replies), failed)
    try:
        return Outcome(True, dump_json(run_item(operation, data, context)))
    except AllocError as error:
        return Outcome(False, dump_json(error.to_wire()))


def handle_payload(operation: str, payload: bytes, context: OperationContext) -> Outcome:
    """Handle one raw payload for `operation` (``solve``, ``decompose``, ``info``, …)."""
    received_at = time.monotonic()
    try:
        if operation not in OPERATIONS:
            raise InvalidRequest(f"unknown operation {operation!r}")
        if len(payload) > context.caps.max_payload_bytes:
            raise TooLarge(
                f"payload of {len(payload)} bytes exceeds the cap of "
                f"{context.caps.max_payload_bytes}"
            )
        if operation == "info" and not payload.strip():
            data: Any = None
        else:
            data = parse_json(payload)
    except AllocError as error:
        return Outcome(False, dump_json(error.to_wire()))
    if context.received_at is None:
        context = replace(context, received_at=received_at)
    # Nesting depth ≤ number of opening brackets: bytes.count is C-fast, the walk is not.
    brackets = payload.count(b"[") + payload.count(b"{")
    return handle_parsed(operation, data, context, check_depth=brackets > context.caps.max_depth)
