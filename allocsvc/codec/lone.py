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
from .dispatch import Outcome, handle_lone, handle_payload
from .json_io import parse_json
from .operations import OperationContext


def handle_lone_payloads(
    operation: str, payloads: Sequence[bytes], context: OperationContext
) -> list[Outcome]:
    """The outcome of each of `payloads` on `operation`, in order, as `handle_payload` gives it.

    ``context.received_at`` should be the earliest receipt among them: ``options.deadline_ms``
    then counts from no later than each request's own arrival.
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
        if isinstance(item, dict):
            together.append(index)
            items.append(item)
        else:  # its own error (or a batch): the one-payload path says which
            outcomes[index] = handle_payload(operation, payload, context)
    for index, outcome in zip(together, handle_lone(operation, items, context), strict=True):
        outcomes[index] = outcome
    return outcomes  # type: ignore[return-value]
