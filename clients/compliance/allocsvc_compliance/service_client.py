"""Talking to a running allocsvc service over Zenoh — the client's only way to reach it.

This package never imports allocsvc: it speaks the wire contract (``schemas/`` of the service,
docs/design.md §4) as any other language would. Every query is counted and timed; failures raise,
there is no fallback: no session → `ServiceUnreachable`, no answer in time → `ServiceUnreachable`,
a ``reply_err`` → `ServiceError` with the wire error's code and message.
"""

from __future__ import annotations

import json
import time
from collections import Counter, defaultdict
from collections.abc import Sequence
from typing import Any

import zenoh

DEFAULT_PREFIX = "allocsvc"
DEFAULT_TIMEOUT_S = 5.0


class ServiceError(RuntimeError):
    """The service answered with an error reply (or with something that is not the contract).

    Attributes
    ----------
    code
        The wire error code (``invalid_request`` …) or ``bad_reply``.
    path
        JSON Pointer to the offending field when the service gave one.
    """

    def __init__(self, operation: str, code: str, message: str, path: str | None = None) -> None:
        where = f" at {path}" if path else ""
        super().__init__(f"allocsvc/{operation} failed: {code}: {message}{where}")
        self.code = code
        self.path = path


class ServiceUnreachable(RuntimeError):
    """No allocsvc service could be reached or none answered in time."""


def _one_line(error: BaseException) -> str:
    return " ".join(str(error).split(" at /")[0].split())


def client_config(connect: Sequence[str], mode: str = "client") -> zenoh.Config:
    """A Zenoh configuration: `mode`, `connect` endpoints, multicast scouting off."""
    config = zenoh.Config()
    config.insert_json5("mode", json.dumps(mode))
    config.insert_json5("connect/endpoints", json.dumps(list(connect)))
    config.insert_json5("scouting/multicast/enabled", "false")
    return config


def open_session(connect: Sequence[str], what: str = "the allocsvc service") -> zenoh.Session:
    """Open a client-mode session to `connect`, or raise `ServiceUnreachable` in one line."""
    try:
        return zenoh.open(client_config(connect))
    except zenoh.ZError as exc:
        raise ServiceUnreachable(
            f"cannot reach {what} at {', '.join(connect)}: {_one_line(exc)}"
        ) from None


class ServiceClient:
    """Counted, timed JSON queries to one allocsvc service.

    Parameters
    ----------
    connect
        Zenoh endpoints of the service (e.g. ``tcp/127.0.0.1:7447``).
    prefix
        The service's key-expression prefix.
    timeout_s
        Longest wait for one reply [s].

    Raises
    ------
    ServiceUnreachable
        If no Zenoh session can be opened to `connect`.
    """

    def __init__(
        self,
        connect: Sequence[str],
        prefix: str = DEFAULT_PREFIX,
        timeout_s: float = DEFAULT_TIMEOUT_S,
    ) -> None:
        self.connect = list(connect)
        self.prefix = prefix.strip("/")
        self.timeout_s = timeout_s
        self.queries: Counter[str] = Counter()
        self.items: Counter[str] = Counter()
        self.latencies_s: dict[str, list[float]] = defaultdict(list)
        self.waits_s: dict[str, list[float]] = defaultdict(list)
        self._session = open_session(self.connect)

    def close(self) -> None:
        """Close the session (idempotent)."""
        if not self._session.is_closed():
            self._session.close()

    def __enter__(self) -> ServiceClient:
        return self

    def __exit__(self, *_exc: object) -> None:
        self.close()

    def total_wait_s(self) -> float:
        """Time spent blocked waiting for replies, over all operations [s]."""
        return sum(sum(waits) for waits in self.waits_s.values())

    @property
    def query_count(self) -> int:
        """Zenoh queries made so far (a batch is one query)."""
        return sum(self.queries.values())

    def query(self, operation: str, payload: Any, timeout_s: float | None = None) -> Any:
        """Send one request object or a batch (a list); wait for and return the parsed reply
        (within `timeout_s` [s], default the client's).

        Raises
        ------
        ServiceUnreachable
            Nothing answered within the timeout.
        ServiceError
            An error reply, or a batch item that failed or is infeasible.
        """
        return self.query_async(operation, payload, timeout_s).result()

    def query_async(
        self, operation: str, payload: Any, timeout_s: float | None = None
    ) -> PendingQuery:
        """Send a query now, collect its reply later with `PendingQuery.result`.

        Zenoh delivers the reply into a channel in the background, so the caller can compute
        meanwhile; only the time spent blocked in `result` counts as waiting.
        """
        key = f"{self.prefix}/{operation}"
        body = json.dumps(payload, separators=(",", ":")).encode()
        self.queries[operation] += 1
        self.items[operation] += len(payload) if isinstance(payload, list) else 1
        try:
            replies = self._session.get(
                key,
                payload=body,
                encoding=zenoh.Encoding.APPLICATION_JSON,
                timeout=self.timeout_s if timeout_s is None else timeout_s,
            )
        except zenoh.ZError as exc:
            raise ServiceUnreachable(f"query on {key} failed: {_one_line(exc)}") from None
        return PendingQuery(
            self, operation, key, replies, time.perf_counter(), timeout_s or self.timeout_s
        )

    @staticmethod
    def check_reply(operation: str, data: Any) -> Any:
        items = data if isinstance(data, list) else [data]
        for index, item in enumerate(items):
            if not isinstance(item, dict):
                raise ServiceError(operation, "bad_reply", f"item {index} is not an object")
            if "error" in item:
                wire = item["error"]
                raise ServiceError(
                    operation,
                    str(wire.get("code", "?")),
                    f"batch item {index}: {wire.get('message', '')}",
                    wire.get("path"),
                )
            if item.get("status") == "infeasible":
                raise ServiceError(operation, "infeasible", f"batch item {index} is infeasible")
        return data

    def info(self) -> dict[str, Any]:
        """The service's ``info`` reply (version, solvers …)."""
        reply: dict[str, Any] = self.query("info", {})
        return reply


class PendingQuery:
    """A query in flight (see `ServiceClient.query_async`)."""

    def __init__(
        self,
        client: ServiceClient,
        operation: str,
        key: str,
        replies: Any,
        sent_s: float,
        timeout_s: float,
    ) -> None:
        self._client = client
        self._operation = operation
        self._key = key
        self._replies = replies
        self._sent_s = sent_s
        self._timeout_s = timeout_s

    def result(self) -> Any:
        """The parsed reply (blocks until it arrives; raises like `ServiceClient.query`)."""
        client, key = self._client, self._key
        started = time.perf_counter()
        try:
            for reply in self._replies:
                if reply.ok is not None:
                    data = json.loads(reply.ok.payload.to_bytes())
                    now = time.perf_counter()
                    client.latencies_s[self._operation].append(now - self._sent_s)
                    client.waits_s[self._operation].append(now - started)
                    return client.check_reply(self._operation, data)
                error = reply.err
                assert error is not None
                text = error.payload.to_bytes()
                try:
                    wire = json.loads(text)["error"]
                except (ValueError, KeyError, TypeError):
                    raise ServiceUnreachable(
                        f"no reply from {key} within {self._timeout_s:g} s "
                        f"({text.decode(errors='replace')})"
                    ) from None
                raise ServiceError(
                    self._operation,
                    wire.get("code", "?"),
                    wire.get("message", ""),
                    wire.get("path"),
                )
        except zenoh.ZError as exc:
            raise ServiceUnreachable(f"query on {key} failed: {_one_line(exc)}") from None
        raise ServiceUnreachable(
            f"no allocsvc service answers {key} via {', '.join(client.connect)} "
            f"(is `allocsvc serve` running there, with prefix {client.prefix!r}?)"
        )
