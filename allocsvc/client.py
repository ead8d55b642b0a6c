"""`Client`: query a running allocsvc service over Zenoh from Python.

    from allocsvc import Client

    with Client(connect=["tcp/127.0.0.1:7447"]) as client:
        reply = client.solve(request)          # a dict in → the reply dict
        replies = client.solve([r1, r2])       # a list in → a list out (a batch)
        print(client.info()["version"])

Errors:

- a whole-query error reply (Zenoh ``reply_err``) is raised as the `allocsvc.errors.AllocError`
  subclass of its wire code (`InvalidRequest`, `TooLarge`, …), carrying ``code``, ``message``,
  ``path`` and ``index`` — see `allocsvc.errors.error_from_wire`;
- a failed item of a batch is *not* raised: it stays in place in the returned list as
  ``{"error": {..., "index": i}}`` (one bad item never fails the others, docs/design.md §4); pass it
  to `error_from_wire` to get the exception;
- no connection, no service answering, or no reply within the timeout raises
  `ServiceUnavailable`. Its code ``unavailable`` is client-side only, never on the wire.

Faults: when the service (or the router in between) stops or restarts, a query fails at once
with `ServiceUnavailable` ("not connected to …") instead of waiting out its timeout, and the
Zenoh session reconnects on its own in the background (client mode retries the ``connect``
endpoints with back-off), so the same `Client` serves again once the service is back — no new
`Client` is needed. `Client.wait_connected` blocks until then. Requests are pure functions of
their payload, so resending one after a failure is safe.
"""

from __future__ import annotations

import json
import time
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import orjson
import zenoh
from numpy.typing import ArrayLike

from .codec.columnar import NPZ_ENCODING, OUTPUT_ARRAYS, encode_arrays
from .codec.columnar_decompose import DECOMPOSE_OUTPUTS
from .codec.npz import ColumnarError, read_npz
from .errors import AllocError, error_from_wire
from .transport import CLIENT_POOL_BYTES, SharedPayloads, keep_large_blocks

DEFAULT_CONNECT: tuple[str, ...] = ("tcp/127.0.0.1:7447",)
"""Where the embedded-default service listens."""

DEFAULT_PREFIX = "allocsvc"

DEFAULT_TIMEOUT = 10.0
"""Longest wait for one reply [s]; a large batch may need more."""

JSON_ENCODING = zenoh.Encoding.APPLICATION_JSON
COLUMNAR_ENCODING = zenoh.Encoding(NPZ_ENCODING)


class ServiceUnavailable(AllocError):
    """No service could be reached, none answered, or none answered in time (client-side only).

    Its ``code`` (``unavailable``) is never sent on the wire and is not one of `ERROR_CODES`.
    """

    code = "unavailable"


class InvalidArgument(AllocError):
    """An argument of a client call is invalid, found before anything is sent (client-side only).

    Raised for a key (prefix or operation) that is not a Zenoh key expression, such as ``a//b``.
    It is never retried: no service could answer it. Its ``code`` (``invalid_argument``) is
    never sent on the wire and is not one of `ERROR_CODES`.
    """

    code = "invalid_argument"


def _one_line(error: BaseException) -> str:
    return " ".join(str(error).split(" at /")[0].split())


def client_config(
    connect: Sequence[str], mode: str = "client", config: zenoh.Config | None = None
) -> zenoh.Config:
    """A Zenoh configuration for a client: `mode`, `connect` endpoints, no multicast scouting.

    Parameters
    ----------
    connect
        Endpoints to connect to (routers or the service's listen endpoints).
    mode
        Zenoh session mode: ``client`` (default: talk only to the endpoints) or ``peer``.
    config
        A base configuration to start from (e.g. `zenoh.Config.from_file`); its ``mode`` and
        ``connect/endpoints`` are replaced only when `connect` is non-empty.
    """
    conf = config if config is not None else zenoh.Config()
    if config is None or connect:
        conf.insert_json5("mode", json.dumps(mode))
        conf.insert_json5("connect/endpoints", json.dumps(list(connect)))
        conf.insert_json5("scouting/multicast/enabled", "false")
    return conf


def encode_payload(payload: Any) -> bytes:
    """Request bytes: bytes as they are, a str as UTF-8, None as empty, anything else as JSON."""
    if payload is None:
        return b""
    if isinstance(payload, bytes | bytearray | memoryview):
        return bytes(payload)
    if isinstance(payload, str):
        return payload.encode()
    return orjson.dumps(payload, option=orjson.OPT_SERIALIZE_NUMPY)


class Client:
    """A Zenoh session to one or more allocsvc services, with one method per operation.

    Parameters
    ----------
    connect
        Endpoints to connect to; default the embedded default ``tcp/127.0.0.1:7447``.
    prefix
        The service's key-expression prefix.
    timeout
        Longest wait for a reply [s].
    connect_retries
        Further attempts to open the session when it fails (nothing listening yet).
    retry_delay
        Pause between attempts [s].
    mode
        Zenoh session mode (``client`` or ``peer``).
    config
        Base Zenoh configuration (see `client_config`).

    Raises
    ------
    ServiceUnavailable
        If the session cannot be opened after ``1 + connect_retries`` attempts.
    """

    def __init__(
        self,
        connect: Sequence[str] | str = DEFAULT_CONNECT,
        prefix: str = DEFAULT_PREFIX,
        timeout: float = DEFAULT_TIMEOUT,
        connect_retries: int = 3,
        retry_delay: float = 0.5,
        mode: str = "client",
        config: zenoh.Config | None = None,
    ) -> None:
        self.connect = [connect] if isinstance(connect, str) else list(connect)
        self.prefix = prefix.strip("/")
        self.timeout = timeout
        self._config = client_config(self.connect, mode, config)
        self._session = self._open(connect_retries, retry_delay)
        # columnar requests, through shared memory when local
        self._shared = SharedPayloads(CLIENT_POOL_BYTES)

    def _open(self, retries: int, delay: float) -> zenoh.Session:
        last: BaseException | None = None
        for attempt in range(retries + 1):
            if attempt:
                time.sleep(delay)
            try:
                return zenoh.open(self._config)
            except zenoh.ZError as exc:
                last = exc
        where = ", ".join(self.connect) or "the configured endpoints"
        raise ServiceUnavailable(
            f"cannot connect to {where} after {retries + 1} attempt(s): "
            f"{_one_line(last) if last else 'unknown error'}"
        )

    # -- lifecycle ---------------------------------------------------------------------------

    def connected(self) -> bool:
        """True if the session has a live transport to at least one router or peer."""
        if self._session.is_closed():
            return False
        info = self._session.info
        return any(True for _ in info.routers_zid()) or any(True for _ in info.peers_zid())

    def wait_connected(self, timeout: float = 10.0, poll: float = 0.05) -> bool:
        """Wait until the session is connected again (after a service restart).

        Parameters
        ----------
        timeout
            Longest wait [s].
        poll
            Pause between checks [s].

        Returns
        -------
        bool
            True if connected within `timeout`.
        """
        deadline = time.monotonic() + timeout
        while not self.connected():
            if time.monotonic() >= deadline:
                return False
            time.sleep(poll)
        return True

    def close(self) -> None:
        """Close the Zenoh session (idempotent)."""
        if not self._session.is_closed():
            self._session.close()

    def __enter__(self) -> Client:
        return self

    def __exit__(self, *_exc: object) -> None:
        self.close()

    # -- queries -----------------------------------------------------------------------------

    def key(self, operation: str) -> str:
        """The key expression of `operation` (a full key containing ``/`` is kept as is).

        Raises
        ------
        InvalidArgument
            If the key is not a Zenoh key expression (empty chunks, ``#``, ``?``, ...).
        """
        key = operation if "/" in operation else f"{self.prefix}/{operation}"
        try:
            zenoh.KeyExpr(key)
        except zenoh.ZError as exc:
            reason = _one_line(exc).split("`: ", 1)[-1]
            raise InvalidArgument(f"invalid key expression {key!r}: {reason}") from None
        return key

    def query_raw(
        self, operation: str, payload: bytes, timeout: float | None = None
    ) -> tuple[bool, bytes]:
        """Send raw bytes; return ``(ok, body)`` of the first reply (ok False: ``reply_err``).

        Raises
        ------
        ServiceUnavailable
            If nothing answers, or nothing answers within the timeout.
        """
        key = self.key(operation)
        wait = self.timeout if timeout is None else timeout
        return self._receive(key, self._send(key, payload, wait), wait)

    def _send(
        self, key: str, payload: Any, wait: float, encoding: zenoh.Encoding = JSON_ENCODING
    ) -> Any:
        """Start a get on `key` and return its reply handler at once (the reply is awaited later).

        Raises
        ------
        ServiceUnavailable
            If the session is not connected, or Zenoh refuses the get.
        """
        if not self.connected():  # fail fast: nothing remote can answer while reconnecting
            raise ServiceUnavailable(
                f"not connected to {', '.join(self.connect) or 'the configured endpoints'}: "
                f"the service (or router) is down or restarting; this client reconnects on its "
                f"own, retry {key} later"
            )
        try:
            return self._session.get(key, payload=payload, encoding=encoding, timeout=wait)
        except zenoh.ZError as exc:
            raise ServiceUnavailable(f"query on {key} failed: {_one_line(exc)}") from None

    def _receive(self, key: str, replies: Any, wait: float) -> tuple[bool, bytes]:
        """``(ok, body)`` of the first reply that `replies` (from `_send`) delivers.

        Raises
        ------
        ServiceUnavailable
            If nothing answers, or nothing answers within the timeout.
        """
        try:
            for reply in replies:
                if reply.ok is not None:
                    return True, reply.ok.payload.to_bytes()
                error = reply.err
                assert error is not None
                if str(error.encoding).startswith("application/json"):
                    return False, error.payload.to_bytes()
                # Zenoh's own error replies (e.g. "Timeout") are zenoh/string, not ours.
                raise ServiceUnavailable(
                    f"no reply from {key} within {wait:g} s ({error.payload.to_string()})"
                )
        except zenoh.ZError as exc:
            raise ServiceUnavailable(f"query on {key} failed: {_one_line(exc)}") from None
        raise ServiceUnavailable(
            f"no allocsvc service answers {key} (is one running and reachable via "
            f"{', '.join(self.connect) or 'the configured endpoints'}?)"
        )

    def _decode(self, key: str, ok: bool, body: bytes) -> Any:
        """The parsed reply; an error reply is raised as its `AllocError` subclass."""
        try:
            data = orjson.loads(body)
        except orjson.JSONDecodeError:
            raise ServiceUnavailable(f"{key} answered with non-JSON") from None
        if not ok:
            raise error_from_wire(data)
        return data

    def query(self, operation: str, payload: Any = None, timeout: float | None = None) -> Any:
        """Send one request (an object) or a batch (a list) and return the parsed reply.

        Parameters
        ----------
        operation
            ``solve``, ``decompose``, ``info``, ``motion``, ``plan`` or a full key.
        payload
            A dict or list (sent as JSON), or bytes/str sent verbatim, or None (empty).
        timeout
            Override of the client's timeout for this query [s].

        Returns
        -------
        dict or list
            The reply object, or for a batch the list of item replies (failed items in place as
            ``{"error": {...}}``).

        Raises
        ------
        AllocError
            The subclass of the error reply's code, when the payload as a whole failed.
        ServiceUnavailable
            If no service answered in time.
        """
        ok, body = self.query_raw(operation, encode_payload(payload), timeout)
        return self._decode(self.key(operation), ok, body)

    def solve(self, request: Any, timeout: float | None = None) -> Any:
        """Optimal force distribution (``<prefix>/solve``); a list is a batch."""
        return self.query("solve", request, timeout)

    def decompose(self, request: Any, timeout: float | None = None) -> Any:
        """Co-/counter-active split of measured wrenches (``<prefix>/decompose``)."""
        return self.query("decompose", request, timeout)

    def motion(self, request: Any, timeout: float | None = None) -> Any:
        """Hand motions along a load trajectory (``<prefix>/motion``, eq. 1–5)."""
        return self.query("motion", request, timeout)

    def plan(self, request: Any, timeout: float | None = None) -> Any:
        """Hand motions plus nominal wrenches along a trajectory (``<prefix>/plan``)."""
        return self.query("plan", request, timeout)

    def info(self, request: Any = None, timeout: float | None = None) -> dict[str, Any]:
        """Version, schema version, solvers, limits, instance id (``<prefix>/info``)."""
        reply: dict[str, Any] = self.query("info", request, timeout)
        return reply

    def batch(
        self,
        operation: str,
        requests: Sequence[Any],
        timeout: float | None = None,
        spread: bool = False,
    ) -> Any:
        """A batch of `requests` to `operation`: a list of the same length, in order.

        With `spread` True it is `spread_batch` (split over the live instances).
        """
        if spread:
            return self.spread_batch(operation, requests, timeout)
        return self.query(operation, list(requests), timeout)

    def instance_key(self, instance_id: str, operation: str) -> str:
        """The key of `operation` on one instance: ``<prefix>/instance/<instance_id>/<op>``."""
        return f"{self.prefix}/instance/{instance_id}/{operation}"

    def spread_batch(
        self, operation: str, requests: Sequence[Any], timeout: float | None = None
    ) -> list[Any]:
        """A batch split over the live instances; the replies in order, as from `batch`.

        The instances are those whose liveliness tokens ``<prefix>/alive/*`` are visible. The
        batch is cut into contiguous chunks, one per instance (sizes differing by at most one),
        and every chunk is sent at once to its instance's own key
        ``<prefix>/instance/<id>/<operation>``; the replies are put back together in the
        original order. A chunk whose instance fails or does not answer within the timeout is
        resent once to the public key ``<prefix>/<operation>`` (any instance), so every item
        gets exactly one answer (requests are pure functions of their payload). A failed item
        keeps its ``{"error": {..., "index": i}}`` with `i` its position in the *whole* batch.
        With fewer than two instances (or items) this is an ordinary `batch`.

        Caps (``max_batch``, ``max_payload_bytes``) apply per chunk, and a chunk that falls
        back waits for up to two timeouts.

        Parameters
        ----------
        operation
            ``solve``, ``decompose``, ``motion``, ``plan`` or ``info`` (a plain name).
        requests
            The batch items.
        timeout
            Longest wait for one chunk's reply [s]; default the client's timeout.

        Returns
        -------
        list
            One reply (or per-item error object) per request, in order.

        Raises
        ------
        AllocError
            The subclass of a chunk's whole-query error reply (e.g. an item too deep to parse).
        ServiceUnavailable
            If a chunk is answered neither by its instance nor by the public key.
        """
        items = list(requests)
        wait = self.timeout if timeout is None else timeout
        instances = sorted(set(self.alive(timeout=min(2.0, wait))))
        count = min(len(instances), len(items))
        if count < 2:
            data = self.query(operation, items, timeout)
            return list(data)
        bounds = [len(items) * number // count for number in range(count + 1)]
        chunks = [items[bounds[n] : bounds[n + 1]] for n in range(count)]
        keys = [self.instance_key(instance, operation) for instance in instances[:count]]
        results = self._scatter(keys, chunks, wait)
        failed = [n for n, result in enumerate(results) if isinstance(result, ServiceUnavailable)]
        if failed:
            public = self.key(operation)
            retried = self._scatter([public] * len(failed), [chunks[n] for n in failed], wait)
            for number, result in zip(failed, retried, strict=True):
                if isinstance(result, ServiceUnavailable):
                    raise ServiceUnavailable(
                        f"chunk {number + 1} of {count} (items {bounds[number]}.."
                        f"{bounds[number + 1] - 1}) unanswered by {keys[number]} and {public}: "
                        f"{result}"
                    )
                results[number] = result
        replies: list[Any] = []
        for offset, result in zip(bounds, results, strict=False):
            assert isinstance(result, list)
            for item in result:
                error = item.get("error") if isinstance(item, dict) else None
                if isinstance(error, dict) and isinstance(error.get("index"), int):
                    error["index"] += offset
                replies.append(item)
        return replies

    def _scatter(
        self, keys: Sequence[str], chunks: Sequence[list[Any]], wait: float
    ) -> list[list[Any] | ServiceUnavailable]:
        """Send every chunk to its key at once, then collect each reply (a list as long as its
        chunk) or the `ServiceUnavailable` that stands for its failure.

        Raises
        ------
        AllocError
            A chunk's whole-query error reply (final: resending the same chunk would not help).
        """
        pending: list[Any] = []
        for key, chunk in zip(keys, chunks, strict=True):
            try:
                pending.append(self._send(key, encode_payload(chunk), wait))
            except ServiceUnavailable as exc:
                pending.append(exc)
        results: list[list[Any] | ServiceUnavailable] = []
        for key, chunk, replies in zip(keys, chunks, pending, strict=True):
            if isinstance(replies, ServiceUnavailable):
                results.append(replies)
                continue
            try:
                data = self._decode(key, *self._receive(key, replies, wait))
                if not isinstance(data, list) or len(data) != len(chunk):
                    raise ServiceUnavailable(f"{key} answered a batch of {len(chunk)} wrongly")
                results.append(data)
            except ServiceUnavailable as exc:
                results.append(exc)
        return results

    # -- columnar batches --------------------------------------------------------------------

    def solve_columnar(
        self,
        arrays: Mapping[str, ArrayLike],
        timeout: float | None = None,
        spread: bool = False,
    ) -> dict[str, np.ndarray]:
        """A columnar batch of K problems, sent as one ``.npz`` (encoding ``application/x-npz``).

        Parameters
        ----------
        arrays
            ``grapple_positions`` (K, n, 3), ``com`` (K, 3) [m], ``required_wrench`` (K, 6)
            [N, N m], optionally ``cost_diagonal`` (K, n, 6): task frame, as the CLI's columnar
            files (``schemas/columnar.md``).
        timeout
            Longest wait for the reply (or one chunk's) [s]; default the client's timeout.
        spread
            Split the batch over the live instances, as `spread_batch` does for JSON batches.

        Returns
        -------
        dict
            ``wrenches`` (K, n, 6) arm on load at the grapple origin, task axes [N, N m];
            ``residual`` (K,) max|B·φ − h|; ``status`` (K,) int8, 0 optimal, 1 inaccurate.
            Read-only views of the received reply (copy one to write to it).

        Raises
        ------
        AllocError
            The error reply's subclass (``invalid_request`` or ``too_large``, its ``path``
            naming the array), when the batch as a whole cannot be served.
        ServiceUnavailable
            If no service answered in time.
        """
        return self._columnar("solve", arrays, timeout, spread, OUTPUT_ARRAYS)

    def decompose_columnar(
        self,
        arrays: Mapping[str, ArrayLike],
        timeout: float | None = None,
        spread: bool = False,
    ) -> dict[str, np.ndarray]:
        """A columnar ``decompose`` batch: the physical split of K problems' measured wrenches.

        Parameters
        ----------
        arrays
            ``grapple_positions`` (K, n, 3), ``com`` (K, 3) [m], optionally ``cost_diagonal``
            (K, n, 6), ``measured`` and optionally ``nominal`` (K, n, 6) in solve's convention
            [N, N m] (``schemas/columnar.md``).
        timeout, spread
            As for `solve_columnar`.

        Returns
        -------
        dict
            ``coactive``, ``counteractive`` (K, n, 6) and ``net_wrench`` (K, 6) = B·φ at the
            CoM, task axes [N, N m]; read-only views of the reply.

        Raises
        ------
        AllocError, ServiceUnavailable
            As for `solve_columnar`.
        """
        return self._columnar("decompose", arrays, timeout, spread, DECOMPOSE_OUTPUTS)

    def _columnar(
        self,
        operation: str,
        arrays: Mapping[str, ArrayLike],
        timeout: float | None,
        spread: bool,
        outputs: Sequence[str],
    ) -> dict[str, np.ndarray]:
        """A columnar batch to `operation`, whole or spread over the instances (`spread_batch`'s
        rules); the answer arrays `outputs` concatenated in order."""
        columns = {name: np.asarray(value) for name, value in arrays.items()}
        wait = self.timeout if timeout is None else timeout
        k = _problem_count(columns)
        instances = sorted(set(self.alive(timeout=min(2.0, wait)))) if spread else []
        count = min(len(instances), k)
        if count < 2:
            key = self.key(operation)
            replies = self._send_columnar(key, columns, wait)
            return self._columnar_reply(key, *self._receive(key, replies, wait), outputs)
        bounds = [k * number // count for number in range(count + 1)]
        chunks = [
            {name: value[bounds[n] : bounds[n + 1]] for name, value in columns.items()}
            for n in range(count)
        ]
        keys = [self.instance_key(instance, operation) for instance in instances[:count]]
        answers = self._scatter_columnar(keys, chunks, wait, outputs)
        failed = [n for n, answer in enumerate(answers) if isinstance(answer, ServiceUnavailable)]
        if failed:
            public = self.key(operation)
            again = [chunks[n] for n in failed]
            retried = self._scatter_columnar([public] * len(failed), again, wait, outputs)
            for number, answer in zip(failed, retried, strict=True):
                if isinstance(answer, ServiceUnavailable):
                    raise ServiceUnavailable(
                        f"chunk {number + 1} of {count} (problems {bounds[number]}.."
                        f"{bounds[number + 1] - 1}) unanswered by {keys[number]} and {public}: "
                        f"{answer}"
                    )
                answers[number] = answer
        parts = [answer for answer in answers if isinstance(answer, dict)]
        return {name: np.concatenate([part[name] for part in parts]) for name in outputs}

    def _send_columnar(self, key: str, columns: Mapping[str, np.ndarray], wait: float) -> Any:
        keep_large_blocks()  # the payload and the reply: reused blocks, no page faults
        payload = self._shared.payload(encode_arrays(dict(columns)))
        return self._send(key, payload, wait, COLUMNAR_ENCODING)

    def _scatter_columnar(
        self,
        keys: Sequence[str],
        chunks: Sequence[Mapping[str, np.ndarray]],
        wait: float,
        outputs: Sequence[str],
    ) -> list[dict[str, np.ndarray] | ServiceUnavailable]:
        """Every chunk sent to its key at once, then each answer collected (or the
        `ServiceUnavailable` that stands for its failure); an error reply is raised."""
        pending: list[Any] = []
        for key, chunk in zip(keys, chunks, strict=True):
            try:
                pending.append(self._send_columnar(key, chunk, wait))
            except ServiceUnavailable as exc:
                pending.append(exc)
        answers: list[dict[str, np.ndarray] | ServiceUnavailable] = []
        for key, chunk, replies in zip(keys, chunks, pending, strict=True):
            if isinstance(replies, ServiceUnavailable):
                answers.append(replies)
                continue
            try:
                answer = self._columnar_reply(key, *self._receive(key, replies, wait), outputs)
                if len(answer[outputs[0]]) != _problem_count(chunk):
                    raise ServiceUnavailable(f"{key} answered a columnar chunk wrongly")
                answers.append(answer)
            except ServiceUnavailable as exc:
                answers.append(exc)
        return answers

    def _columnar_reply(
        self, key: str, ok: bool, body: bytes, outputs: Sequence[str]
    ) -> dict[str, np.ndarray]:
        """The answer arrays of a columnar reply; an error reply is raised."""
        if not ok:
            self._decode(key, ok, body)  # raises the error reply's AllocError
        try:
            answer = read_npz(body)
        except ColumnarError:
            raise ServiceUnavailable(f"{key} answered with neither .npz nor an error") from None
        missing = [name for name in outputs if name not in answer]
        if missing:
            raise ServiceUnavailable(f"{key} answered without {', '.join(missing)}")
        return answer

    def alive(self, timeout: float = 2.0) -> list[str]:
        """Instance ids of the services whose liveliness tokens are visible under the prefix."""
        prefix = f"{self.prefix}/alive/"
        found = []
        for reply in self._session.liveliness().get(f"{prefix}**", timeout=timeout):
            if reply.ok is not None:
                found.append(str(reply.ok.key_expr)[len(prefix) :])
        return found


def _problem_count(columns: Mapping[str, np.ndarray]) -> int:
    """K of a columnar batch (the first axis of ``grapple_positions``), 0 when there is none:
    such a batch goes to the service whole, which names what is wrong."""
    positions = columns.get("grapple_positions")
    return int(positions.shape[0]) if positions is not None and positions.ndim else 0
