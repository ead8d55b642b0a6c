"""Several lone payloads that arrived together, answered as if each came alone, in one pass.

The service queues the lone ``solve`` requests that reach it while it is busy and answers them
together (`allocsvc.service`): one decode loop, one kernel call, one reply loop
(`allocsvc.codec.dispatch.handle_lone`) instead of one of each per request. Each payload still
gets exactly the reply it would get alone — the same bytes: a lone request keeps its defaults
(cross-checked unless it says otherwise), and a payload that is not a plain JSON object (a
batch, invalid JSON, too large) goes through `allocsvc.codec.dispatch.handle_payload` by itself.
"""

from __future__ import annotations

from collections.abc import Sequence

from ..errors import AllocError
from .deadline import deadline_budget_ms
from .dispatch import Outcome, handle_lone, handle_payload
from .json_io import parse_json
from .operations import OperationContext


def handle_lone_payloads(
    operation: str,
    payloads: Sequence[bytes],
    context: OperationContext,
    received_at: Sequence[float] | None = None,
) -> list[Outcome]:
    """The outcome of each of `payloads` on `operation`, in order, as `handle_payload` gives it.

    `received_at`: each payload's `time.monotonic()` at receipt [s]. A request with an
    ``options.deadline_ms`` budget is answered in a pass of its own, its budget counted from
    its own receipt; the others are answered together (their receipt is not read). Without
    `received_at` every budget counts from ``context.received_at``.
    """
    outcomes: list[Outcome | None] = [None] * len(payloads)
    together: list[int] = []
    items = []
    for index, payload in enumerate(payloads):
        item = None
        if len(payload) <= context.caps.max_payload_bytes:
            try:
                item = parse_json(payload)
            except AllocError:
                item = None
        if isinstance(item, dict) and (received_at is None or deadline_budget_ms(item) is None):
            together.append(index)
            items.append(item)
            continue
        own = context if received_at is None else context.received(received_at[index])
        if isinstance(item, dict):  # a budget of its own
            outcomes[index] = handle_lone(operation, [item], own)[0]
        else:  # its own error (or a batch): the one-payload path says which
            outcomes[index] = handle_payload(operation, payload, own)
    for index, outcome in zip(together, handle_lone(operation, items, context), strict=True):
        outcomes[index] = outcome
    return outcomes  # type: ignore[return-value]
