"""Payload in, payload out: parsing, batches, caps and error mapping for every operation.

Shared by the Zenoh service and the CLI, so both follow docs/design.md §4 to the letter:

- a JSON object gets a reply object, or — when it cannot be served — an error object that the
  service sends with ``reply_err``;
- a JSON array gets an array of the same length, in order, each item a reply or
  ``{"error": {..., "index": i}}`` for that item alone (its ``path`` relative to the item);
- no traceback ever leaves: unexpected exceptions are logged and reported as ``internal``.
"""

from __future__ import annotations

import gc
import logging
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import replace
from typing import Any, NamedTuple

from ..errors import AllocError, InternalError, InvalidRequest, TooLarge
from .json_io import dump_json, parse_json
from .operations import BATCH_ITEM_MAX_DEPTH, BATCH_OPERATIONS, OPERATIONS, OperationContext

LOG = logging.getLogger("allocsvc")

GC_PAUSE_MIN_ITEMS = 64
GC_PAUSE_MIN_BYTES = 64 * 1024
"""Payloads of at least this size (batches of `GC_PAUSE_MIN_ITEMS`) are parsed and handled
with the cyclic garbage collector paused.

Parsing and answering a 10⁴-item batch creates ≈ 10⁶ containers; every few hundred of them the
collector runs and its older generations walk the whole parsed payload again: measured, the
batch took 2.2× as long with it. Nothing here creates reference cycles, so reference counting
frees everything; the collector resumes when the last paused batch ends (`paused_gc`).
"""


class _GcPause:
    """Pause the cyclic GC while any thread is inside (a count, so threads may overlap)."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._inside = 0
        self._was_enabled = True

    @contextmanager
    def __call__(self, pause: bool = True) -> Iterator[None]:
        if not pause:
            yield
            return
        with self._lock:
            if self._inside == 0:
                self._was_enabled = gc.isenabled()
                gc.disable()
            self._inside += 1
        try:
            yield
        finally:
            with self._lock:
                self._inside -= 1
                if self._inside == 0 and self._was_enabled:
                    gc.enable()


paused_gc = _GcPause()


class Outcome(NamedTuple):
    """Result of one payload: ``ok`` False means the payload as a whole failed (reply_err).

    A named tuple, not a dataclass: built once per query, it costs a fraction of a frozen
    dataclass's ``__init__`` (which matters on a service thread that wakes up cold).
    """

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


def _too_deep(context: OperationContext) -> Outcome:
    error = TooLarge(f"payload nests deeper than {context.caps.max_depth} levels")
    return Outcome(False, dump_json(error.to_wire()))


def handle_parsed(
    operation: str,
    data: Any,
    context: OperationContext,
    check_depth: bool = True,
    received_at: float | None = None,
) -> Outcome:
    """Handle an already-parsed payload (object or batch array).

    `check_depth` False skips the nesting walk when the caller knows the text cannot nest
    deeper than the cap (fewer opening brackets than `Caps.max_depth`). Items a batch
    operation answers are schema-valid, hence at most `BATCH_ITEM_MAX_DEPTH` deep: when the cap
    is above that, only the items it refuses are walked. `received_at` is the payload's
    receipt when `context` does not hold one: a lone request of a batch operation (every lone
    solve) takes it as it is, the other routes a context that holds it.
    """
    if received_at is None:
        received_at = context.received_at
    walk_refused = check_depth and _walks_refused_only(operation, context)
    if check_depth and not walk_refused and _depth_exceeds(data, context.caps.max_depth):
        return _too_deep(context)
    if operation in BATCH_OPERATIONS and not isinstance(data, list):
        return _lone_request(operation, data, context, walk_refused, received_at)
    if context.received_at is None and received_at is not None:
        context = context.received(received_at)
    if isinstance(data, list):
        if len(data) > context.caps.max_batch:
            error = TooLarge(f"batch of {len(data)} exceeds the cap of {context.caps.max_batch}")
            return Outcome(False, dump_json(error.to_wire()))
        with paused_gc(len(data) >= GC_PAUSE_MIN_ITEMS):
            return _handle_batch(operation, data, replace(context, single=False), walk_refused)
    try:
        return Outcome(True, dump_json(run_item(operation, data, context)))
    except AllocError as error:
        return Outcome(False, dump_json(error.to_wire()))


def _lone_request(
    operation: str,
    item: Any,
    context: OperationContext,
    walk_refused: bool,
    received_at: float | None,
) -> Outcome:
    """One lone request of a batch operation (`_lone_requests` for a single item, without its
    lists or `_run_batch`'s: the path of every lone request to the service); `received_at` is
    the payload's receipt, passed on beside `context` (no context copy per query)."""
    try:
        (result,) = BATCH_OPERATIONS[operation]([item], context, received_at)
    except Exception as exc:  # noqa: BLE001 - the one item gets an answer
        result = _failure(operation, exc)
    if not isinstance(result, AllocError):
        return Outcome(True, dump_json(result))
    if walk_refused and _depth_exceeds(item, context.caps.max_depth):
        return _too_deep(context)
    return Outcome(False, dump_json(result.to_wire()))


def handle_lone(operation: str, items: list[Any], context: OperationContext) -> list[Outcome]:
    """Each of `items` as a lone payload of its own (JSON Lines: one per line), a batch
    operation's items in one pass; an item that is a list is a batch of its own."""
    if not _walks_refused_only(operation, context):
        return [handle_parsed(operation, item, context) for item in items]
    if len(items) == 1 and not isinstance(items[0], list):
        return [_lone_request(operation, items[0], context, True, context.received_at)]
    outcomes: list[Outcome | None] = [None] * len(items)
    lone = [index for index, item in enumerate(items) if not isinstance(item, list)]
    answered = _lone_requests(operation, [items[index] for index in lone], context, True)
    for index, outcome in zip(lone, answered, strict=True):
        outcomes[index] = outcome
    return [
        outcome if outcome is not None else handle_parsed(operation, items[index], context)
        for index, outcome in enumerate(outcomes)
    ]


def _walks_refused_only(operation: str, context: OperationContext) -> bool:
    """True if only the items `operation` refuses need the nesting walk (see `handle_parsed`)."""
    bounded = BATCH_ITEM_MAX_DEPTH.get(operation)
    return bounded is not None and context.caps.max_depth > bounded


def _lone_requests(
    operation: str, items: list[Any], context: OperationContext, walk_refused: bool
) -> list[Outcome]:
    """Lone requests of a batch operation, answered in one pass; a refused one that nests too
    deeply is ``too_large`` (when `walk_refused`)."""
    outcomes = []
    for item, result in zip(items, _run_batch(operation, items, context), strict=True):
        if not isinstance(result, AllocError):
            outcomes.append(Outcome(True, dump_json(result)))
        elif walk_refused and _depth_exceeds(item, context.caps.max_depth):
            outcomes.append(_too_deep(context))
        else:
            outcomes.append(Outcome(False, dump_json(result.to_wire())))
    return outcomes


def _run_batch(
    operation: str, items: list[Any], context: OperationContext
) -> list[dict[str, Any] | AllocError]:
    """`BATCH_OPERATIONS[operation]` on `items`; an unexpected failure fails every item."""
    if not items:
        return []
    try:
        return BATCH_OPERATIONS[operation](items, context, context.received_at)
    except Exception as exc:  # noqa: BLE001 - every item gets an answer
        return [_failure(operation, exc)] * len(items)


def _failure(operation: str, exc: Exception) -> AllocError:
    """The error every item of a failed batch operation gets: its own `AllocError` (no frame,
    and payload, kept alive through it), else ``internal`` (logged with its traceback)."""
    if isinstance(exc, AllocError):
        exc.__traceback__ = None
        return exc
    LOG.error("internal error in %s", operation, exc_info=exc)
    return InternalError(f"internal error ({type(exc).__name__}); see the service log")


def _handle_batch(
    operation: str, data: list[Any], context: OperationContext, walk_refused: bool
) -> Outcome:
    replies: list[dict[str, Any]] = []
    failed = 0
    if operation in BATCH_OPERATIONS:
        results = _run_batch(operation, data, context)
        if walk_refused:
            refused = [
                item for item, r in zip(data, results, strict=True) if isinstance(r, AllocError)
            ]
            if refused and _depth_exceeds(refused, context.caps.max_depth):  # stands for the batch
                return _too_deep(context)
        for index, result in enumerate(results):
            if isinstance(result, AllocError):
                failed += 1
                replies.append(error_item(result, index))
            else:
                replies.append(result)
        return Outcome(True, dump_json(replies), failed)
    for index, item in enumerate(data):
        try:
            replies.append(run_item(operation, item, context))
        except AllocError as error:
            failed += 1
            replies.append(error_item(error, index))
    return Outcome(True, dump_json(replies), failed)


def handle_payload(operation: str, payload: bytes, context: OperationContext) -> Outcome:
    """Handle one raw payload for `operation` (``solve``, ``decompose``, ``info``, …)."""
    received_at = context.received_at
    if received_at is None:
        received_at = time.monotonic()
    if len(payload) >= GC_PAUSE_MIN_BYTES:
        with paused_gc():
            return _handle_payload(operation, payload, context, received_at)
    return _handle_payload(operation, payload, context, received_at)


def _handle_payload(
    operation: str, payload: bytes, context: OperationContext, received_at: float
) -> Outcome:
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
    # Nesting depth ≤ number of opening brackets: bytes.count is C-fast, the walk is not.
    brackets = payload.count(b"[") + payload.count(b"{")
    check_depth = brackets > context.caps.max_depth
    return handle_parsed(operation, data, context, check_depth, received_at)
