"""Many raw Zenoh queries in flight at once, each accounted for: the live tests' load generator.

`pipelined_gets` keeps up to `window` queries outstanding on one session and records, for every
query, every reply it received and when Zenoh finalised it — so a lost reply (none), a duplicate
(more than one) and a hang (no finalisation within the bound) are each visible, not averaged away.
"""

from __future__ import annotations

import json
import os
import threading
import time
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field

import pytest
import zenoh

JSON_ENCODING = zenoh.Encoding.APPLICATION_JSON


@dataclass
class Answer:
    """What came back for one query.

    Attributes
    ----------
    replies
        ``(ok, encoding, body)`` per reply: ok False for an error reply (``reply_err``).
    sent_at, done_at
        `time.monotonic()` when the get was issued and when Zenoh finalised it [s]; `done_at` is
        None if it never was within the wait.
    """

    replies: list[tuple[bool, str, bytes]] = field(default_factory=list)
    sent_at: float = 0.0
    done_at: float | None = None

    @property
    def latency_s(self) -> float | None:
        """From get to finalisation [s], None if never finalised."""
        return None if self.done_at is None else self.done_at - self.sent_at


@contextmanager
def client_session(endpoint: str) -> Iterator[zenoh.Session]:
    """A plain Zenoh client session (no allocsvc code) connected to `endpoint`."""
    config = zenoh.Config()
    config.insert_json5("mode", json.dumps("client"))
    config.insert_json5("connect/endpoints", json.dumps([endpoint]))
    config.insert_json5("scouting/multicast/enabled", "false")
    session = zenoh.open(config)
    try:
        yield session
    finally:
        session.close()


def pipelined_gets(
    session: zenoh.Session,
    queries: Sequence[tuple[str, bytes]],
    window: int = 64,
    timeout: float = 60.0,
) -> list[Answer]:
    """Send every ``(key, payload)`` with at most `window` in flight; wait for all of them.

    Parameters
    ----------
    session
        An open Zenoh session.
    queries
        Key expression and payload of each query, sent in this order.
    window
        Most queries outstanding at once.
    timeout
        Zenoh's timeout of each get [s]; the wait for the last finalisations is bounded by it too.

    Returns
    -------
    list of Answer
        One per query, in order.
    """
    answers = [Answer() for _ in queries]
    slots = threading.Semaphore(window)
    finished = threading.Semaphore(0)

    def handlers(answer: Answer) -> zenoh.handlers.Callback[zenoh.Reply]:
        def on_reply(reply: zenoh.Reply) -> None:
            if reply.ok is not None:
                sample = reply.ok
                answer.replies.append((True, str(sample.encoding), sample.payload.to_bytes()))
            else:
                error = reply.err
                assert error is not None
                answer.replies.append((False, str(error.encoding), error.payload.to_bytes()))

        def on_done() -> None:
            answer.done_at = time.monotonic()
            slots.release()
            finished.release()

        return zenoh.handlers.Callback(on_reply, on_done)

    for (key, payload), answer in zip(queries, answers, strict=True):
        if not slots.acquire(timeout=timeout + 5.0):
            break  # a window full of hung queries: stop sending, the caller sees the gaps
        answer.sent_at = time.monotonic()
        session.get(key, handlers(answer), payload=payload, encoding=JSON_ENCODING, timeout=timeout)
    deadline = time.monotonic() + timeout + 5.0
    for _ in range(sum(1 for answer in answers if answer.sent_at)):
        if not finished.acquire(timeout=max(0.0, deadline - time.monotonic())):
            break
    return answers


def percentile(values: Sequence[float], fraction: float) -> float:
    """The `fraction` (0…1) quantile of `values`, nearest rank."""
    ordered = sorted(values)
    index = min(len(ordered) - 1, max(0, round(fraction * (len(ordered) - 1))))
    return ordered[index]


def rss_kib(pid: int) -> int:
    """Resident set size of process `pid` (``VmRSS`` of ``/proc/PID/status``) [KiB]."""
    with open(f"/proc/{pid}/status", encoding="ascii") as status:
        for line in status:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    raise RuntimeError(f"no VmRSS for process {pid}")


SOAK = os.environ.get("ALLOCSVC_SOAK") == "1"
"""Long variants run only when ``ALLOCSVC_SOAK=1``."""

soak = pytest.mark.skipif(not SOAK, reason="soak variant: set ALLOCSVC_SOAK=1")
"""Decorator of a soak test, together with ``@pytest.mark.soak``."""
