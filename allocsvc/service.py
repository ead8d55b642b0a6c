"""The Zenoh face of allocsvc: one queryable per operation, a liveliness token, clean shutdown.

The only server-side module that imports zenoh. It carries bytes between Zenoh and
`allocsvc.codec.dispatch.handle_payload`, which owns every wire rule (batches, error objects, caps);
nothing here parses or builds a request or a reply.

Key expressions, under a configurable prefix (default ``allocsvc``):

- ``<prefix>/<operation>`` for every name in `allocsvc.codec.operations.OPERATIONS` (``solve``,
  ``decompose``, ``info``, and later ``motion``, ``plan``) — replies are JSON with encoding
  ``application/json`` on the queryable's own key; a payload that cannot be served as a whole
  gets ``reply_err`` with the error JSON, also ``application/json``; a columnar payload
  (encoding ``application/x-npz``, ``schemas/columnar.md``) on ``solve`` is answered with an
  ``.npz`` (`allocsvc.codec.columnar`), through Zenoh shared memory when the client is on this
  machine (`allocsvc.transport`);
- ``<prefix>/instance/<instance-id>/<operation>``: the same operations again, on this instance's
  own key (same handler, same dispatch), so a client can address one instance — e.g.
  `allocsvc.client.Client.spread_batch` splits a batch over the live instances;
- ``<prefix>/alive/<instance-id>``: a liveliness token held while the instance serves.

How queries are handled: every queryable delivers its queries into a FIFO channel, and one
thread per queryable receives from it (`Service._receive`; it waits with the GIL released), so
no Python runs on Zenoh's network threads. That thread serves what is small: a lone ``solve``
request that finds nothing else waiting is answered there and then, with no hand-off to another
thread; the lone requests that arrived while it was busy (up to `GATHER_MAX`) are taken from the
channel together and answered in one pass of the codec and one kernel call
(`allocsvc.codec.lone`): under concurrent clients the per-request overhead is shared out, each
reply still the bytes it would be alone. Another small payload (≤ `INLINE_MAX_BYTES`) of an
`INLINE_OPERATIONS` operation is answered there too. Larger payloads (batches, columnar ones)
and the trajectory operations go to one pool of `workers` threads shared by every queryable, so
they never hold up a lone request; while such long work runs and a worker is left after the
queued long work, lone requests of the other operations go to the pool too, since the GIL is
shared out per thread. The hot path is short: no lock (counts are `itertools.count`), the reply
key a `zenoh.KeyExpr` made once, the encoding a constant, the payload copied once.

Bounded: a query that arrives while the service holds `max_queued` queries (received, not
answered), or a long payload that would take the bytes waiting for the pool beyond
`max_queued_bytes`, is answered at once on the receiving thread with ``overloaded``
(`allocsvc.errors.Overloaded`) instead of queued, so neither queue grows without bound.

Why this design: measured against a callback queryable handing lone requests to a gathering
thread, against a FIFO channel per queryable drained by worker threads, and against serving every
query on its callback thread (docs/performance.md, "The service's handler design" and the later
sections on the receiving threads).
"""

from __future__ import annotations

import gc
import itertools
import json
import logging
import os
import queue
import re
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import replace
from types import FrameType
from typing import Any, Protocol, TextIO

import zenoh

from . import solvers
from .codec import columnar
from .codec.columnar import NPZ_ENCODING, handle_columnar
from .codec.dispatch import handle_payload
from .codec.lone import handle_lone_payloads
from .codec.operations import OPERATIONS, Caps, OperationContext
from .errors import AllocError, InternalError, Overloaded
from .kernels import requests as request_kernel
from .transport import SharedPayloads, keep_large_blocks

LOG = logging.getLogger("allocsvc.service")

PAYLOAD_LOG = logging.getLogger("allocsvc.service.payloads")
"""Request payloads, logged only when asked (``Service(log_payloads=True)``, ``serve
--log-payloads``): no other log record carries payload content, at any level."""

PAYLOAD_LOG_BYTES = 4096
"""Longest prefix of a payload that is logged [bytes]."""

DEFAULT_PREFIX = "allocsvc"
"""Key-expression prefix of every key (docs/design.md §3)."""

DEFAULT_LISTEN: tuple[str, ...] = ("tcp/127.0.0.1:7447",)
"""The embedded default's listen endpoint: loopback only, Zenoh's usual port."""

DEFAULT_WORKERS = 4
"""Threads of the shared pool (large payloads, trajectories). With ≥ 2 a lone request overtakes
a large batch (docs/service.md)."""

INLINE_MAX_BYTES = 4096
"""Largest payload answered on its queryable's receiving thread [bytes]: a lone request (≈ 600
bytes with 2 arms, ≈ 4 KiB with ≈ 15) or a batch of a few items; a larger one goes to the pool."""

INLINE_OPERATIONS = frozenset({"solve", "decompose", "info"})
"""Operations that serve one problem per item, answered inline when small. Every other operation
(``motion``, ``plan``: work that grows with the trajectory, not the payload) goes to the pool."""

GATHERED_OPERATIONS = frozenset({"solve"})
"""Operations whose lone requests are gathered (`Service._receive`): those that arrive while the
receiving thread is busy are answered together, in one pass of the codec and one kernel call."""

GATHER_MAX = 64
"""Most lone requests answered in one pass: bounds the wait of the first of them."""

DEFAULT_MAX_QUEUED = 1024
"""Most queries a service holds at once (received, not answered yet: queued or being served).
One more is refused at once with ``overloaded`` instead of queued: a client that sends faster
than the service answers gets told so, and the service's memory stays bounded."""

CHANNEL_MAX = 1 << 16
"""Most queries a queryable's channel holds before Zenoh waits for its receiving thread: that
thread takes every query at once (refusing those beyond `max_queued`), so it bounds only a
burst that arrives faster than queries are taken."""

DEFAULT_MAX_QUEUED_BYTES = 512 << 20
"""Most payload bytes waiting for a pool worker [bytes] (batches, columnar payloads): a payload
that would take them beyond it is refused with ``overloaded``, unless nothing waits (so one
payload of any size the caps allow is always taken)."""

JSON_ENCODING = zenoh.Encoding.APPLICATION_JSON
COLUMNAR_ENCODING = zenoh.Encoding(NPZ_ENCODING)
"""Columnar payloads (``.npz``) and their replies; always served by the pool."""

_Job = tuple[str, str, zenoh.KeyExpr, zenoh.Query, bool]
"""A query queued for the pool: operation, key, its `zenoh.KeyExpr`, the query, whether its
payload is columnar."""

STOP_SIGNALS: tuple[signal.Signals, ...] = (signal.SIGINT, signal.SIGTERM)

_RUST_LOCATION = re.compile(r"\s+at\s+\S+\.rs:\d+\.?")
_JSON5_MESSAGE = re.compile(r'msg: "(.*?)", location')


class Companion(Protocol):
    """Another face of the service on its session (the ROS 2 node): see `main`."""

    @property
    def summary(self) -> str:
        """One line printed before the readiness line."""
        ...

    @property
    def info(self) -> dict[str, Any]:
        """Fields it adds to the service's ``info`` reply once started."""
        ...

    def start(self) -> None: ...

    def stop(self, timeout: float = 30.0) -> bool: ...


class StartupError(RuntimeError):
    """The service cannot start (port in use, bad endpoint, bad config); the message is one line."""


def zenoh_message(error: BaseException) -> str:
    """A Zenoh error's message on one line, without the Rust source locations it carries."""
    text = str(error)
    inner = _JSON5_MESSAGE.search(text)  # Json5Err(Message { msg: "...", location: ... })
    if inner:
        text = inner.group(1)
    return " ".join(_RUST_LOCATION.sub("", text).split())


def _endpoints(config: zenoh.Config, key: str) -> list[str]:
    """The endpoints configured under `key` (``listen/endpoints`` or ``connect/endpoints``)."""
    try:
        value = json.loads(config.get_json(key))
    except (zenoh.ZError, ValueError, TypeError):
        return []
    if isinstance(value, dict):  # per-mode form: {"peer": [...], "router": [...], ...}
        value = value.get(str(json.loads(config.get_json("mode")) or "peer"), [])
    return [str(endpoint) for endpoint in value or []]


def build_config(
    listen: Sequence[str] | None = None,
    connect: Sequence[str] | None = None,
    config_file: str | None = None,
    mode: str | None = None,
) -> zenoh.Config:
    """The service's Zenoh configuration.

    Without `config_file` it is the embedded default that needs nothing else: peer mode,
    listening on `DEFAULT_LISTEN`, multicast scouting off (no surprise peers on the LAN). With
    `config_file` (Zenoh JSON5) that file is the base and Zenoh's own defaults fill the rest.
    `listen`, `connect` and `mode`, when given, replace what either base says.

    Raises
    ------
    StartupError
        If the file cannot be read or a value is not accepted by Zenoh.
    """
    try:
        if config_file is not None:
            config = zenoh.Config.from_file(config_file)
        else:
            config = zenoh.Config()
            config.insert_json5("mode", json.dumps("peer"))
            config.insert_json5("listen/endpoints", json.dumps(list(DEFAULT_LISTEN)))
            config.insert_json5("scouting/multicast/enabled", "false")
        if mode is not None:
            config.insert_json5("mode", json.dumps(mode))
        if listen:
            config.insert_json5("listen/endpoints", json.dumps(list(listen)))
        if connect:
            config.insert_json5("connect/endpoints", json.dumps(list(connect)))
    except zenoh.ZError as exc:
        where = f"config file {config_file}" if config_file else "configuration"
        raise StartupError(f"invalid Zenoh {where}: {zenoh_message(exc)}") from None
    return config


def open_session(config: zenoh.Config) -> zenoh.Session:
    """Open a Zenoh session, turning Zenoh's failure into a one-line `StartupError`."""
    try:
        return zenoh.open(config)
    except zenoh.ZError as exc:
        message = zenoh_message(exc)
        if "Address already in use" in message or "address in use" in message.lower():
            bound = re.search(r"bound to (\S+?):?\s", message + " ")
            where = bound.group(1) if bound else ", ".join(_endpoints(config, "listen/endpoints"))
            raise StartupError(
                f"cannot listen on {where}: address already in use (another allocsvc or "
                "zenohd?); choose another endpoint with --listen"
            ) from None
        raise StartupError(f"cannot open the Zenoh session: {message}") from None


def route_zenoh_logs_to_stderr() -> bool:
    """Turn on Zenoh's own (Rust) logs when ``RUST_LOG`` is set — on stderr, never stdout.

    Zenoh's logger writes to file descriptor 1; the service prints nothing on stdout, so fd 1 is
    pointed at fd 2 first. Call it only in a process whose stdout is not needed (``serve``).

    Returns
    -------
    bool
        True if Zenoh logging was turned on.
    """
    if not os.environ.get("RUST_LOG"):
        return False
    sys.stdout.flush()
    os.dup2(sys.stderr.fileno(), sys.stdout.fileno())
    zenoh.try_init_log_from_env()
    return True


def check_prefix(prefix: str) -> str:
    """`prefix` without a trailing ``/``, refused if it is not a plain key expression.

    Raises
    ------
    StartupError
        If the prefix is empty, holds wildcards (``*``, ``$``) or is not a valid key expression.
    """
    cleaned = prefix.strip().strip("/")
    if not cleaned or "*" in cleaned or "$" in cleaned:
        raise StartupError(f"invalid prefix {prefix!r}: a plain key expression such as 'allocsvc'")
    try:
        zenoh.KeyExpr(cleaned)
    except zenoh.ZError as exc:
        raise StartupError(f"invalid prefix {prefix!r}: {zenoh_message(exc)}") from None
    return cleaned


def instance_key(prefix: str, instance_id: str, operation: str) -> str:
    """The key of `operation` on one instance: ``<prefix>/instance/<instance_id>/<operation>``."""
    return f"{prefix}/instance/{instance_id}/{operation}"


class Service:
    """allocsvc's queryables and liveliness token on an open Zenoh session.

    Parameters
    ----------
    session
        An open Zenoh session; the service declares on it, and never closes it.
    prefix
        Key-expression prefix (``<prefix>/solve`` …).
    context
        How operations run: ``cross_check_single`` and ``caps``; ``info`` is filled in here
        (instance id, prefix, keys).
    workers
        Threads of the pool that serves large payloads and trajectories (module docstring), ≥ 1.
    instance_id
        Last chunk of the liveliness token, and a chunk of the instance keys
        (`instance_key`); default the session's Zenoh id.
    operations
        Operation names to serve; default every name of `OPERATIONS`.
    log_payloads
        Log each request payload (its first `PAYLOAD_LOG_BYTES`) on `PAYLOAD_LOG` at INFO; off by
        default, since requests describe the robot's task.
    max_queued
        Most queries held at once (`DEFAULT_MAX_QUEUED`), ≥ 1; one more is answered with
        ``overloaded`` on arrival.
    max_queued_bytes
        Most payload bytes waiting for the pool (`DEFAULT_MAX_QUEUED_BYTES`).
    warm_up
        Load the request kernel in the background at `start` (far longer the first time on a
        machine, when numba compiles it; docs/performance.md); until it is ready the same
        kernel runs interpreted. The batched kernel of columnar payloads is loaded beside it (a
        columnar query meanwhile waits for it). Once both are in, the heap is frozen
        (`gc.freeze`: no later collection walks the start-up objects). `stop` waits for all
        three. Off for a service that answers one request and exits (``allocsvc demo``) and
        with ``serve --no-warm-up``: a batch of 64 requests or more
        (`allocsvc.kernels.requests.COMPILE_MIN_REQUESTS`), or a columnar payload, then loads
        the kernel it needs when it arrives; nothing is frozen.
    """

    def __init__(
        self,
        session: zenoh.Session,
        prefix: str = DEFAULT_PREFIX,
        context: OperationContext | None = None,
        *,
        workers: int = DEFAULT_WORKERS,
        instance_id: str | None = None,
        operations: Iterable[str] | None = None,
        log_payloads: bool = False,
        max_queued: int = DEFAULT_MAX_QUEUED,
        max_queued_bytes: int = DEFAULT_MAX_QUEUED_BYTES,
        warm_up: bool = True,
    ) -> None:
        self._warm_up = warm_up
        if max_queued < 1:
            raise ValueError(f"max_queued must be >= 1, not {max_queued}")
        self.max_queued = max_queued
        self.max_queued_bytes = max_queued_bytes
        self._warming: threading.Thread | None = None
        self._warming_columnar: threading.Thread | None = None
        self._settling: threading.Thread | None = None
        if workers < 1:
            raise ValueError(f"workers must be >= 1, not {workers}")
        self.session = session
        self.prefix = check_prefix(prefix)
        self.workers = workers
        self.log_payloads = log_payloads
        self.instance_id = instance_id or str(session.zid())
        names = tuple(OPERATIONS if operations is None else operations)
        self.keys: dict[str, str] = {name: f"{self.prefix}/{name}" for name in names}
        self.instance_keys: dict[str, str] = {
            name: instance_key(self.prefix, self.instance_id, name) for name in names
        }
        self.alive_key = f"{self.prefix}/alive/{self.instance_id}"
        base = context if context is not None else OperationContext(cross_check_single=True)
        self.context = replace(
            base,
            info={
                **base.info,
                "instance_id": self.instance_id,
                "prefix": self.prefix,
                "keys": [*self.keys.values(), *self.instance_keys.values()],
                "cross_check_default": base.cross_check_single,
                "warm_up": warm_up,
            },
        )
        self._queryables: list[zenoh.Queryable[Any]] = []
        self._threads: list[threading.Thread] = []
        self._drained: list[threading.Event] = []
        self._pool: _Pool | None = None  # while started
        self._gatherer: _Gatherer | None = None  # while started
        self._token: zenoh.LivelinessToken | None = None
        # itertools.count: next() is one C call, atomic under the GIL — no lock per query.
        self._received = itertools.count()
        self._answered = itertools.count()
        self._refused = itertools.count()
        self._started = False
        self._shared = SharedPayloads()  # columnar replies, through shared memory when local

    def extend_info(self, fields: dict[str, Any]) -> None:
        """Add `fields` to every later ``info`` reply (a companion face's, such as ``ros``)."""
        self.context = replace(self.context, info={**self.context.info, **fields})

    # -- lifecycle ---------------------------------------------------------------------------

    def start(self) -> None:
        """Declare every queryable (public and instance keys, with workers), then the token."""
        if self._started:
            return
        self._started = True
        keep_large_blocks()  # columnar payloads and replies: reused blocks, no page faults
        if self._warm_up:
            self._warming = request_kernel.start_warm_up()
            self._warming_columnar = threading.Thread(
                target=columnar.warm_up, name="allocsvc-warm-up-columnar", daemon=True
            )
            self._warming_columnar.start()
            warm_ups = [t for t in (self._warming, self._warming_columnar) if t is not None]
            self._settling = threading.Thread(
                target=_freeze_heap_after, args=(warm_ups,), name="allocsvc-settle", daemon=True
            )
            self._settling.start()
        declared = [*self.keys.items(), *self.instance_keys.items()]
        pool = self._pool = _Pool(self.workers, self.max_queued_bytes)
        gatherer = self._gatherer = _Gatherer()
        self._start_thread(self._gather_work, (gatherer,), "allocsvc-gatherer")
        for number in range(self.workers):
            self._start_thread(self._pool_work, (pool,), f"allocsvc-pool-{number}")
        for operation, key in declared:
            self._declare(operation, key, pool, gatherer)
        self._token = self.session.liveliness().declare_token(self.alive_key)
        LOG.info("declared %s and token %s", ", ".join(k for _, k in declared), self.alive_key)

    def stop(self, timeout: float = 30.0) -> bool:
        """Stop accepting, finish the queries already received, undeclare everything.

        Parameters
        ----------
        timeout
            Longest wait for queries in flight [s].

        Returns
        -------
        bool
            True if every query received was answered within `timeout`.
        """
        if not self._started:
            return True
        self._started = False
        for queryable in self._queryables:
            try:
                queryable.undeclare()
            except zenoh.ZError as exc:  # the session may already be closed
                LOG.warning("undeclaring a queryable failed: %s", zenoh_message(exc))
        deadline = time.monotonic() + timeout
        finished = True
        # Receiving threads take what their channels still hold, then set their events: after
        # the last one nothing more reaches the pool, whose workers drain it up to one sentinel
        # each.
        for event in self._drained:
            finished = event.wait(max(0.0, deadline - time.monotonic())) and finished
        if self._pool is not None:
            self._pool.stop()
        if self._gatherer is not None:
            self._gatherer.stop()
        for thread in self._threads:
            thread.join(max(0.0, deadline - time.monotonic()))
            finished = finished and not thread.is_alive()
        if self._warming is not None:  # interpreter shutdown mid-compile is not safe
            self._warming.join(max(0.0, deadline - time.monotonic()))
            self._warming = None
        if self._warming_columnar is not None:
            self._warming_columnar.join(max(0.0, deadline - time.monotonic()))
            self._warming_columnar = None
        if self._settling is not None:
            self._settling.join(max(0.0, deadline - time.monotonic()))
            self._settling = None
        if self._token is not None:
            try:
                self._token.undeclare()
            except zenoh.ZError as exc:
                LOG.warning("undeclaring the liveliness token failed: %s", zenoh_message(exc))
        self._queryables.clear()
        self._threads.clear()
        self._drained.clear()
        self._pool = None
        self._gatherer = None
        self._token = None
        LOG.info("stopped after %d queries (%d unfinished)", self.served, self.in_flight)
        return finished

    def __enter__(self) -> Service:
        self.start()
        return self

    def __exit__(self, *_exc: object) -> None:
        self.stop()

    @property
    def served(self) -> int:
        """Queries answered so far."""
        return _count_value(self._answered)

    @property
    def refused(self) -> int:
        """Queries answered with ``overloaded`` so far (counted in `served` too)."""
        return _count_value(self._refused)

    @property
    def in_flight(self) -> int:
        """Queries received and not answered yet (queued for a worker or being served)."""
        return _count_value(self._received) - _count_value(self._answered)

    # -- handlers ----------------------------------------------------------------------------

    def _start_thread(self, target: Any, args: tuple[Any, ...], name: str) -> None:
        thread = threading.Thread(target=target, args=args, name=name, daemon=True)
        thread.start()
        self._threads.append(thread)

    def _declare(self, operation: str, key: str, pool: _Pool, gatherer: _Gatherer) -> None:
        """A queryable on a FIFO channel, and the thread that receives from it (`_receive`)."""
        drained = threading.Event()
        self._drained.append(drained)
        handler: zenoh.handlers.FifoChannel[zenoh.Query] = zenoh.handlers.FifoChannel(
            min(self.max_queued + 1, CHANNEL_MAX)
        )
        queryable = self.session.declare_queryable(key, handler, complete=True)
        self._queryables.append(queryable)
        self._start_thread(
            self._receive,
            (operation, key, queryable.handler, pool, gatherer, drained),
            f"allocsvc-receive-{key}",
        )

    def _receive(
        self,
        operation: str,
        key: str,
        channel: Any,
        pool: _Pool,
        gatherer: _Gatherer,
        drained: threading.Event,
    ) -> None:
        """Take the queries of one queryable as they arrive, until it is undeclared and its
        channel is empty; then set `drained`.

        This thread waits in the channel (GIL released). A lone ``solve`` request that finds
        nothing else waiting, and the gatherer idle, is answered here, with no hand-off to
        another thread; lone requests that come together (several in the channel at once, or
        while the gatherer works) go to the gatherer (`_Gatherer`), which answers what has
        arrived (up to `GATHER_MAX`) in one pass of the codec and one kernel call
        (`_serve_gathered`) while this thread takes the next ones.
        Small payloads of `INLINE_OPERATIONS` are answered here too; large payloads, columnar
        ones and the trajectory operations go to `pool`, and so do lone requests of the other
        operations while long work runs and a worker is left for them.
        """
        key_expr = zenoh.KeyExpr(key)
        serve = self._serve
        refuse = self._refuse
        unhandled = self._unhandled
        received = self._received
        answered = self._answered
        max_queued = self.max_queued
        limit = INLINE_MAX_BYTES if operation in INLINE_OPERATIONS else -1
        gathered = operation in GATHERED_OPERATIONS
        monotonic = time.monotonic

        def take(query: zenoh.Query) -> _Lone | None:
            """Hand `query` on or answer it; a lone request to gather is returned instead."""
            if _count_value(received) - _count_value(answered) > max_queued:
                refuse(key, query, "queries")
                return None
            payload = query.payload
            if query.encoding == COLUMNAR_ENCODING or (
                payload is not None and len(payload) > limit
            ):  # copied in the worker
                size = 0 if payload is None else len(payload)
                job = (operation, key, key_expr, query, query.encoding == COLUMNAR_ENCODING)
                if not pool.put(job, long=True, size=size):
                    refuse(key, query, "payload bytes")
            elif gathered:
                return _lone(key, key_expr, query, monotonic())
            elif pool.long_busy and pool.lone_welcome():
                pool.put((operation, key, key_expr, query, False), long=False)  # beside long work
            else:
                serve(
                    operation, key, key_expr, query, b"" if payload is None else payload.to_bytes()
                )
            return None

        try:
            while True:
                try:
                    query = channel.recv()
                except zenoh.ZError:  # undeclared, and every query taken
                    return
                lone: list[_Lone] = []
                while query is not None:
                    next(received)
                    try:
                        job = take(query)
                    except Exception:  # noqa: BLE001 - not handed on: answer it, or it leaks
                        unhandled(key, query)
                    else:
                        if job is not None:
                            lone.append(job)
                    if len(lone) >= GATHER_MAX:
                        break
                    try:
                        query = channel.try_recv()
                    except zenoh.ZError:
                        query = None
                if len(lone) == 1 and gatherer.idle:
                    self._serve_gathered(lone)  # alone: answered here, no hand-off
                elif lone:
                    gatherer.put(lone)
        finally:
            drained.set()

    def _refuse(self, key: str, query: zenoh.Query, what: str) -> None:
        """Answer `query` with ``overloaded`` now, on the receiving thread, and finalise it: the
        service holds as many `what` as it may (`max_queued`, `max_queued_bytes`)."""
        refused = next(self._refused)
        if refused % 1000 == 0:  # the first and every 1000th: a flood of them is one line a while
            LOG.warning(
                "overloaded: refused a query on %s (%d so far; too many %s held)",
                key,
                refused + 1,
                what,
            )
        limit = (
            f"{self.max_queued} queries"
            if what == "queries"
            else f"{self.max_queued_bytes} payload bytes waiting"
        )
        error = Overloaded(
            f"the service holds as many {what} as it may ({limit}); send it again later"
        )
        try:
            with query:
                query.reply_err(json.dumps(error.to_wire()).encode(), encoding=JSON_ENCODING)
        except Exception as exc:  # noqa: BLE001 - the query is gone; never raise once counted
            LOG.warning("cannot send the overloaded reply: %s", exc)
        finally:
            next(self._answered)

    def _unhandled(self, key: str, query: zenoh.Query) -> None:
        """Answer `query` with ``internal`` and finalise it: taking it on the receiving thread
        raised before it was handed on, and without an answer its client would wait for its
        timeout and its slot of `max_queued` would stay taken for good."""
        LOG.exception("taking a query on %s failed", key)
        error = InternalError("the service failed to take the query").to_wire()
        try:
            with query:
                query.reply_err(json.dumps(error).encode(), encoding=JSON_ENCODING)
        except Exception as exc:  # noqa: BLE001 - the query is gone
            LOG.warning("cannot send an error reply either: %s", exc)
        finally:
            next(self._answered)

    def _pool_work(self, pool: _Pool) -> None:
        while (item := pool.get()) is not None:
            long, (operation, key, key_expr, query, columnar) = item
            try:
                self._serve(operation, key, key_expr, query, None, columnar)
            finally:
                pool.done(long)

    def _gather_work(self, gatherer: _Gatherer) -> None:
        while (jobs := gatherer.get()) is not None:
            self._serve_gathered(jobs)

    def _serve_gathered(self, jobs: list[_Lone]) -> None:
        """Answer lone ``solve`` requests that arrived together, in one pass
        (`allocsvc.codec.lone.handle_lone_payloads`), and finalise every query, whatever
        happens. Each reply is the one `_serve` would send for its query alone."""
        try:
            for key, _, _, payload, _ in jobs:
                LOG.debug("query on %s: %d bytes", key, len(payload))
                if self.log_payloads:
                    PAYLOAD_LOG.info("payload on %s: %r", key, payload[:PAYLOAD_LOG_BYTES])
            if len(jobs) > 1:
                LOG.debug("answering %d lone requests together", len(jobs))
            received_at = [job[4] for job in jobs]  # each budget counts from its own receipt
            context = self.context.received(received_at[0])
            outcomes = handle_lone_payloads("solve", [job[3] for job in jobs], context, received_at)
            for (key, key_expr, query, _, _), outcome in zip(jobs, outcomes, strict=True):
                with query:
                    try:
                        if outcome.ok:
                            query.reply(key_expr, outcome.body, encoding=JSON_ENCODING)
                        else:
                            query.reply_err(outcome.body, encoding=JSON_ENCODING)
                    except Exception:  # Zenoh failing to send (e.g. closing)
                        LOG.exception("answering a query on %s failed", key)
        except Exception:  # the codec never raises; whatever did, no query waits for a timeout
            LOG.exception("answering %d gathered queries failed", len(jobs))
            error = json.dumps(InternalError("the service failed to answer").to_wire()).encode()
            for _, _, query, _, _ in jobs:
                try:
                    with query:
                        query.reply_err(error, encoding=JSON_ENCODING)
                except (zenoh.ZError, RuntimeError):  # already answered and finalised
                    pass
        finally:
            for _ in jobs:
                next(self._answered)

    def answer(self, operation: str, key: str, query: zenoh.Query) -> None:
        """Serve one query on `key` now, in this thread, and finalise it (counted as received)."""
        next(self._received)
        columnar = query.encoding == COLUMNAR_ENCODING
        self._serve(operation, key, zenoh.KeyExpr(key), query, None, columnar)

    def _serve(
        self,
        operation: str,
        key: str,
        key_expr: zenoh.KeyExpr,
        query: zenoh.Query,
        payload: bytes | None,
        columnar: bool = False,
    ) -> None:
        """Answer one received query and finalise it, whatever happens (no client waits for a
        timeout). `payload` None: read it from the query here; `columnar`: it is an ``.npz``
        (answered with one, or with a JSON error). The hot path: every line here runs once per
        query."""
        try:
            with query:
                try:
                    if payload is None:
                        payload = _payload(query)
                    LOG.debug("query on %s: %d bytes", key, len(payload))
                    if self.log_payloads:
                        PAYLOAD_LOG.info("payload on %s: %r", key, payload[:PAYLOAD_LOG_BYTES])
                    if columnar:
                        self._serve_columnar(operation, key_expr, query, payload)
                        return
                    outcome = handle_payload(operation, payload, self.context)
                    if outcome.ok:
                        query.reply(key_expr, outcome.body, encoding=JSON_ENCODING)
                    else:
                        query.reply_err(outcome.body, encoding=JSON_ENCODING)
                except Exception:
                    # handle_payload never raises; this is Zenoh failing to send (e.g. closing).
                    LOG.exception("answering a query on %s failed", key)
                    error = InternalError("the service failed to send its reply").to_wire()
                    try:
                        query.reply_err(json.dumps(error).encode(), encoding=JSON_ENCODING)
                    except (zenoh.ZError, RuntimeError) as exc:  # the query is gone; drop() still
                        # finalises it
                        LOG.warning("cannot send an error reply either: %s", exc)
        finally:
            next(self._answered)

    def _serve_columnar(
        self, operation: str, key_expr: zenoh.KeyExpr, query: zenoh.Query, payload: bytes
    ) -> None:
        """Answer a columnar payload: its ``.npz`` answer (through shared memory when the
        client is on this machine, `allocsvc.transport`), or the JSON error."""
        caps = self.context.caps
        outcome = handle_columnar(operation, payload, caps.max_columnar_problems, caps.max_arms)
        if outcome.ok:
            query.reply(key_expr, self._shared.payload(outcome.body), encoding=COLUMNAR_ENCODING)
        else:
            query.reply_err(outcome.body, encoding=JSON_ENCODING)


_Lone = tuple[str, zenoh.KeyExpr, zenoh.Query, bytes, float]
"""A lone request to gather: key, its `zenoh.KeyExpr`, the query, its payload, and
`time.monotonic()` at receipt [s]."""


def _lone(key: str, key_expr: zenoh.KeyExpr, query: zenoh.Query, received: float) -> _Lone:
    """A lone request to gather: its payload copied out of Zenoh, stamped with its receipt."""
    payload = query.payload
    return (key, key_expr, query, b"" if payload is None else payload.to_bytes(), received)


class _Gatherer:
    """The queue of lone ``solve`` requests and its one worker, for when they come together:
    the worker takes whatever has arrived (up to `GATHER_MAX`) and answers it in one pass, while
    the receiving threads go on taking the next ones.
    """

    def __init__(self) -> None:
        self._jobs: queue.SimpleQueue[_Lone | None] = queue.SimpleQueue()
        self.busy = False
        """The worker is answering a group (written by it; read without a lock: a hint)."""

    @property
    def idle(self) -> bool:
        """Nothing queued and nothing being answered (a hint, read without a lock)."""
        return not self.busy and self._jobs.empty()

    def put(self, jobs: list[_Lone]) -> None:
        """Queue lone requests, oldest first."""
        for job in jobs:
            self._jobs.put(job)

    def get(self) -> list[_Lone] | None:
        """The requests that have arrived (waiting for the first), oldest first; None: stop."""
        self.busy = False
        first = self._jobs.get()
        if first is None:
            return None
        self.busy = True
        jobs = [first]
        while len(jobs) < GATHER_MAX:
            try:
                job = self._jobs.get_nowait()
            except queue.Empty:
                break
            if job is None:  # stop after these: put the sentinel back for the next call
                self._jobs.put(None)
                break
            jobs.append(job)
        return jobs

    def stop(self) -> None:
        """Let the worker answer what is queued, then return."""
        self._jobs.put(None)


class _Pool:
    """The service's worker threads and their FIFO queue (C-level: a worker wakes with one GIL
    acquisition).

    They serve the long work (large payloads, trajectory operations) and, while some of it runs
    and a worker is left for them, lone requests too: the GIL is shared out per thread, so a lone
    request beside a batch then gets the share of every free worker instead of half of it on its
    queryable's thread.
    """

    def __init__(self, size: int, max_queued_bytes: int) -> None:
        self.size = size
        self.max_queued_bytes = max_queued_bytes
        self.queued_bytes = 0
        """Payload bytes of the long work queued (under the lock)."""
        self.long_busy = 0
        """Workers serving long work (written under the lock, read without it: a hint)."""
        self.long_queued = 0
        """Long work queued, not started yet (idem)."""
        self._jobs: queue.SimpleQueue[tuple[bool, _Job, int] | None] = queue.SimpleQueue()
        self._lock = threading.Lock()

    def lone_welcome(self) -> bool:
        """True while long work runs and, after the queued long work, a worker is left."""
        return 0 < self.long_busy and self.long_busy + self.long_queued < self.size

    def put(self, job: _Job, long: bool, size: int = 0) -> bool:
        """Queue `job`: long work of a `size`-byte payload, or a lone request. False (nothing
        queued): long work that would take the queued bytes beyond `max_queued_bytes` while
        other long work waits."""
        if long:
            with self._lock:
                if self.queued_bytes and self.queued_bytes + size > self.max_queued_bytes:
                    return False
                self.long_queued += 1
                self.queued_bytes += size
        self._jobs.put((long, job, size))
        return True

    def get(self) -> tuple[bool, _Job] | None:
        """The next job for a worker and whether it is long work (see `done`), or None: stop."""
        item = self._jobs.get()
        if item is None:
            return None
        long, job, size = item
        if long:
            with self._lock:
                self.long_queued -= 1
                self.queued_bytes -= size
                self.long_busy += 1
        return long, job

    def done(self, long: bool) -> None:
        """A worker finished the job `get` gave it."""
        if long:
            with self._lock:
                self.long_busy -= 1

    def stop(self) -> None:
        """Let every worker finish what is queued, then return."""
        for _ in range(self.size):
            self._jobs.put(None)


def _freeze_heap_after(warm_ups: Sequence[threading.Thread]) -> None:
    """Once the kernels are loaded, move every object the process holds into the collector's
    permanent generation (`gc.freeze`).

    After start a service holds a great many long-lived objects (modules, numba's kernels,
    scipy), and a full collection walks them all: a stall for every query waiting meanwhile
    (figures: docs/performance.md). Frozen, they are never walked again; what requests
    allocate later is collected as before. No collection runs first: that would be the very
    pause this avoids, at a moment when clients may already be waiting (the warm-up's own
    cyclic garbage, if any, stays). The solver libraries that the package imports on first use
    are imported first (`solvers.import_libraries`), so they are frozen too.
    """
    solvers.import_libraries()
    for thread in warm_ups:
        thread.join()
    gc.freeze()
    LOG.debug("kernels loaded: %d objects frozen", gc.get_freeze_count())


def _payload(query: zenoh.Query) -> bytes:
    """The query's payload as bytes (empty without one)."""
    payload = query.payload
    return payload.to_bytes() if payload is not None else b""


def _count_value(counter: itertools.count[int]) -> int:
    """How many times `next` was called on `counter` (read without advancing it)."""
    return int(repr(counter)[6:-1])  # "count(7)"


def main(
    config: zenoh.Config,
    prefix: str = DEFAULT_PREFIX,
    *,
    cross_check: bool = True,
    caps: Caps | None = None,
    workers: int = DEFAULT_WORKERS,
    instance_id: str | None = None,
    stderr: TextIO | None = None,
    log_payloads: bool = False,
    max_queued: int = DEFAULT_MAX_QUEUED,
    companions: Sequence[Callable[[zenoh.Session, OperationContext], Companion]] = (),
    warm_up: bool = True,
) -> int:
    """Serve until SIGINT or SIGTERM, then shut down cleanly; return the exit code.

    Prints one readiness line on stderr once every key and the token are declared:
    ``allocsvc: serving <prefix>/** on <endpoints> (instance <id>)``. A startup failure (port in
    use, bad endpoint) prints one ``allocsvc: error: ...`` line instead and returns 1.

    Parameters
    ----------
    config
        Zenoh configuration (see `build_config` for the embedded default).
    prefix
        Key-expression prefix.
    cross_check
        Default of ``options.cross_check`` for a lone request (a batch is never cross-checked
        unless its items ask).
    caps
        Size caps; default `Caps()`.
    workers, instance_id
        See `Service`.
    stderr
        Where the readiness and error lines go; default `sys.stderr`.
    log_payloads, max_queued, warm_up
        See `Service`.
    companions
        Factories of more faces on the same session and context (``serve --ros``: the ROS 2
        node), started after the service and before the readiness line, which their
        `Companion.summary` lines precede; stopped before it. A factory that raises
        `StartupError` or `AllocError` is a start-up failure.
    """
    err = stderr if stderr is not None else sys.stderr
    stop = threading.Event()

    def on_signal(signum: int, _frame: FrameType | None) -> None:
        LOG.info("received %s: shutting down", signal.Signals(signum).name)
        stop.set()

    previous = {sig: signal.signal(sig, on_signal) for sig in STOP_SIGNALS}
    try:
        try:
            context = OperationContext(cross_check_single=cross_check, caps=caps or Caps())
            prefix = check_prefix(prefix)
            session = open_session(config)
        except StartupError as exc:
            err.write(f"allocsvc: error: {exc}\n")
            err.flush()
            return 1
        try:
            service = Service(
                session,
                prefix,
                context,
                workers=workers,
                instance_id=instance_id,
                log_payloads=log_payloads,
                max_queued=max_queued,
                warm_up=warm_up,
            )
            service.start()
            started: list[Companion] = []
            try:
                for make in companions:
                    started.append(make(session, service.context))
                    started[-1].start()
                    service.extend_info(started[-1].info)
            except (StartupError, AllocError) as exc:
                for companion in reversed(started):
                    companion.stop()
                service.stop()
                err.write(f"allocsvc: error: {getattr(exc, 'message', exc)}\n")
                err.flush()
                return 1
            for companion in started:
                err.write(f"allocsvc: {companion.summary}\n")
            listen = _endpoints(config, "listen/endpoints")
            where = (
                f"on {', '.join(listen)}"
                if listen
                else f"via {', '.join(_endpoints(config, 'connect/endpoints')) or 'scouting'}"
            )
            err.write(f"allocsvc: serving {prefix}/** {where} (instance {service.instance_id})\n")
            err.flush()
            while not stop.wait(0.2):
                pass
            for companion in reversed(started):
                companion.stop()
            finished = service.stop()
            if not finished:
                LOG.warning("some queries were still running at shutdown")
        finally:
            session.close()
        err.write("allocsvc: stopped\n")
        err.flush()
        return 0
    finally:
        for sig, handler_before in previous.items():
            signal.signal(sig, handler_before)
