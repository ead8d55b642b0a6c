"""allocsvc as a ROS 2 node on rmw_zenoh: the ``Solve`` and ``Decompose`` services and the
``LoadTask`` → ``WrenchCommands`` topic pair, declared on an open Zenoh session.

Every request or state message is translated to the JSON contract's request
(`allocsvc.ros.translate`) and answered by `allocsvc.codec.dispatch.run_item`, the operation a
JSON query's request goes to once its text is parsed, with the service's own
`OperationContext`: a ROS reply is the JSON reply in ROS types. (The JSON nesting cap
``--max-depth`` guards a parser against text; a ROS message's nesting is fixed by its type, at
most 6 levels once translated, and the byte cap holds for its CDR payload.) Anything that goes
wrong — a payload that is not CDR of the type, a request the contract refuses, a failed solve —
fills ``error_code`` and ``error_message``; no request goes unanswered.

Queries and samples are served on the callback thread zenoh-python gives each queryable and
subscriber: a lone request is short, and an answer per state message keeps the order of a
control loop. The stream's geometry cache is the solve path's own (the same geometry, costs
and limits tick after tick hit it). A state message is not cross-checked unless it asks
(a 1 kHz loop has no time for a second solver per tick; every answer carries its residual), a
service request is, as a lone JSON request is.
"""

from __future__ import annotations

import gc
import logging
import os
import signal
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import replace
from types import FrameType
from typing import Any

import zenoh

from ..codec.dispatch import run_item
from ..codec.json_io import dump_json, parse_json
from ..codec.operations import OperationContext
from ..errors import AllocError, InternalError, InvalidRequest, TooLarge
from . import graph
from .interfaces import Interfaces, load_interfaces
from .translate import ReplyBuilder, decompose_request, solve_request

LOG = logging.getLogger("allocsvc.ros")

CDR_ENCODING = zenoh.Encoding.APPLICATION_CDR

DEFAULT_DOMAIN = 0
DEFAULT_NAMESPACE = "/"
DEFAULT_NODE_NAME = "allocsvc"
STATE_TOPIC = "load_task"
COMMAND_TOPIC = "wrench_commands"


def default_domain() -> int:
    """``$ROS_DOMAIN_ID`` if set (as every ROS 2 node reads it), else 0."""
    value = os.environ.get("ROS_DOMAIN_ID", "").strip()
    return int(value) if value.isdigit() else DEFAULT_DOMAIN


class RosNode:
    """The ROS 2 face of allocsvc on `session`.

    Parameters
    ----------
    session
        An open Zenoh session (the service's own); never closed here.
    context
        How operations run (the service's: cross-check default, caps).
    domain
        ROS domain id (the first chunk of every key).
    namespace, node_name
        The node; its services and topics are private names: with the defaults
        ``/allocsvc/solve``, ``/allocsvc/decompose``, ``/allocsvc/load_task`` (subscribed) and
        ``/allocsvc/wrench_commands`` (published).
    warm_up
        Declare nothing until the node answers at its steady pace (`warm_stream`): the
        kernels loaded, every answer path run once, the heap collected and frozen. For a
        process that is the service (``serve --ros``): its readiness line then means a
        controller's first message meets no compile, no kernel load and no full collection.
        `start` blocks meanwhile; `stop` (or SIGINT/SIGTERM, when started on the main thread)
        ends the wait at once, and then nothing is declared.
    """

    def __init__(
        self,
        session: zenoh.Session,
        context: OperationContext,
        *,
        domain: int = DEFAULT_DOMAIN,
        namespace: str = DEFAULT_NAMESPACE,
        node_name: str = DEFAULT_NODE_NAME,
        interfaces: Interfaces | None = None,
        warm_up: bool = False,
    ) -> None:
        if domain < 0:
            raise InvalidRequest(f"ROS domain id must be >= 0, not {domain}")
        if not node_name.isidentifier():
            raise InvalidRequest(f"invalid ROS node name {node_name!r}")
        self.session = session
        self.context = context
        self.stream_context = replace(context, cross_check_single=False)
        """The stream's: no cross-check unless a message asks (``CROSS_CHECK_ON``), as for
        batches; every answer still carries its residual."""
        self.interfaces = interfaces or load_interfaces()
        self.identity = graph.NodeIdentity(
            domain, str(session.zid()), 0, graph.check_namespace(namespace), node_name
        )
        self.replies = ReplyBuilder(self.interfaces.message_class)
        self._warm_up = warm_up
        self._stopped = threading.Event()
        self._entity_ids = iter(range(1, 1 << 30))
        self._declared: list[Any] = []  # queryables, subscriber, publisher, tokens
        self._publisher: zenoh.Publisher | None = None
        self._published = 0
        self.names: dict[str, str] = {}
        """Fully qualified name of each service and topic (``solve`` → ``/allocsvc/solve``)."""
        self.keys: dict[str, str] = {}
        """Data key expression of each (``solve`` → ``0/allocsvc/solve/<type>/<hash>``)."""
        self._entities: dict[str, list[dict[str, str]]] = {
            "services": [],
            "subscriptions": [],
            "publishers": [],
        }

    # -- lifecycle ---------------------------------------------------------------------------

    def start(self) -> None:
        """Declare the node, both services, the subscription and the publisher, with tokens
        (with `warm_up`: once warm; nothing if stopped meanwhile)."""
        if self._warm_up and not self._warmed():
            LOG.info("ROS 2 node stopped while warming up: nothing declared")
            return
        liveliness = self.session.liveliness()
        self._declared.append(liveliness.declare_token(self.identity.node_token()))
        solve, decompose = self.interfaces.services["Solve"], self.interfaces.services["Decompose"]
        self._serve("solve", solve, self.answer_solve)
        self._serve("decompose", decompose, self.answer_decompose)
        commands = self.interfaces.messages["WrenchCommands"]
        key, gid = self._entity(COMMAND_TOPIC, "MP", commands)
        self._publisher_gid = gid
        self._publisher = self.session.declare_publisher(key, encoding=CDR_ENCODING)
        self._declared.append(self._publisher)
        key, _ = self._entity(STATE_TOPIC, "MS", self.interfaces.messages["LoadTask"])
        self._declared.append(
            self.session.declare_subscriber(key, zenoh.handlers.Callback(self._on_state))
        )
        LOG.info("ROS 2 node declared: %s", ", ".join(self.keys.values()))

    def _warmed(self) -> bool:
        """`warm_stream` on a thread of its own, waited for until done or stopped; whether it
        finished. On the main thread, SIGINT and SIGTERM stop the wait too (their handlers
        still run): a compile can take minutes, a shutdown must not."""
        done = threading.Event()

        def warm() -> None:
            try:
                warm_stream(self, self._stopped)
            except Exception:  # a warm-up failure leaves the answers to report what fails
                LOG.warning("warming the ROS 2 node failed; serving anyway", exc_info=True)
            finally:
                done.set()

        with _stopping_on_signals(self._stopped):
            threading.Thread(target=warm, name="allocsvc-ros-warm-up", daemon=True).start()
            notice_at = time.monotonic() + WARM_UP_NOTICE_SECONDS
            while not done.wait(0.05):
                if self._stopped.is_set():
                    return False
                if time.monotonic() > notice_at:
                    notice_at = float("inf")
                    LOG.warning(
                        "the ROS 2 node is declared once the kernels are in: numba is compiling "
                        "them (minutes the first time after an install or upgrade, then cached)"
                    )
        return not self._stopped.is_set()

    def stop(self, timeout: float = 30.0) -> bool:
        """Undeclare everything, last declared first (answers are inline, so nothing is waited
        for: a warm-up still running is told to stop and left; `timeout` is unused)."""
        self._stopped.set()
        for entity in reversed(self._declared):
            try:
                entity.undeclare()
            except zenoh.ZError as exc:  # the session may be closing
                LOG.warning("undeclaring a ROS entity failed: %s", exc)
        self._declared.clear()
        for entities in self._entities.values():
            entities.clear()
        self._publisher = None
        return True

    @property
    def summary(self) -> str:
        """One line for the service's start-up message."""
        node = graph.private_name(self.identity.namespace, self.identity.name, "").rstrip("/")
        return (
            f"ROS 2 node {node} (domain {self.identity.domain}): services "
            f"{self.names['solve']}, {self.names['decompose']}; subscribes "
            f"{self.names[STATE_TOPIC]}, publishes {self.names[COMMAND_TOPIC]}"
        )

    @property
    def info(self) -> dict[str, Any]:
        """The ``ros`` field of the service's ``info`` reply: the node, and each service and
        topic with its ROS type, RIHS01 type hash and Zenoh key expression."""
        node = graph.private_name(self.identity.namespace, self.identity.name, "").rstrip("/")
        return {
            "ros": {
                "domain": self.identity.domain,
                "node": node,
                **{kind: list(entities) for kind, entities in self._entities.items()},
            }
        }

    def _entity(self, name: str, kind: str, ros_type: Any) -> tuple[str, bytes]:
        """Name, key and liveliness token of one service or topic; returns (key, GID)."""
        identity = self.identity
        qualified = graph.private_name(identity.namespace, identity.name, name)
        key = graph.data_key(identity.domain, qualified, ros_type.dds_name, ros_type.type_hash)
        token = identity.entity_token(
            next(self._entity_ids), kind, qualified, ros_type.dds_name, ros_type.type_hash
        )
        self.names[name], self.keys[name] = qualified, key
        self._entities[_INFO_KINDS[kind]].append(
            {"name": qualified, "type": ros_type.name, "type_hash": ros_type.type_hash, "key": key}
        )
        self._declared.append(self.session.liveliness().declare_token(token))
        return key, graph.gid_of(token)

    # -- services ------------------------------------------------------------------------------

    def _serve(self, name: str, ros_type: Any, answer: Callable[[bytes], bytes]) -> None:
        key, _ = self._entity(name, "SS", ros_type)
        key_expr = zenoh.KeyExpr(key)

        def on_query(query: zenoh.Query) -> None:
            with query:
                try:
                    payload = query.payload
                    response = answer(b"" if payload is None else payload.to_bytes())
                    query.reply(
                        key_expr,
                        response,
                        encoding=CDR_ENCODING,
                        attachment=_reply_attachment(query.attachment),
                    )
                except Exception:  # a reply that cannot be sent: the query is finalised anyway
                    LOG.exception("answering a ROS request on %s failed", key)

        self._declared.append(
            self.session.declare_queryable(key, zenoh.handlers.Callback(on_query), complete=True)
        )

    def _answer(
        self,
        operation: str,
        payload: bytes,
        store_name: str,
        build: Callable[..., Any],
        context: OperationContext | None = None,
    ) -> tuple[Any, dict[str, Any] | None, dict[str, Any] | None]:
        """Decode, translate and answer one request: (message, JSON reply, wire error).

        The JSON payload's byte cap holds for the CDR payload too, before it is decoded. The
        translated request goes to the operation a JSON payload's request goes to
        (`allocsvc.codec.dispatch.run_item`) as a JSON client would send it — written and read
        back, so an infinity (the translation's "unbounded") is JSON's null — without the rest
        of the payload path: the reply stays an object, never written and parsed again.
        """
        cap = self.context.caps.max_payload_bytes
        if len(payload) > cap:
            too_large = TooLarge(f"payload of {len(payload)} bytes exceeds the cap of {cap}")
            return None, None, too_large.to_wire()["error"]
        try:
            message = self.interfaces.decode(payload, store_name)
        except Exception as exc:  # noqa: BLE001 - rosbags raises several kinds on a foreign payload
            error = InvalidRequest(f"not a CDR-encoded {store_name.rsplit('/', 1)[1]}: {exc}")
            return None, None, error.to_wire()["error"]
        try:
            request = build(message)
        except AllocError as exc:
            return message, None, exc.to_wire()["error"]
        except Exception:  # a message the translation trips on is still answered
            LOG.exception("translating a ROS %s failed", store_name)
            return message, None, _internal()
        try:
            as_sent = parse_json(dump_json(request))  # JSON has no infinity: it is null there
            reply = run_item(
                operation, as_sent, (context or self.context).received(time.monotonic())
            )
        except AllocError as exc:
            return message, None, exc.to_wire()["error"]
        return message, reply, None

    def answer_solve(self, payload: bytes) -> bytes:
        """The CDR ``Solve`` response to a CDR ``Solve`` request (never raises)."""
        request_type = Interfaces.store_name("Solve", "Request")
        response_type = Interfaces.store_name("Solve", "Response")
        message, reply, error = self._answer(
            "solve", payload, request_type, lambda m: solve_request(m, m.id)
        )
        request_id = message.id if message is not None else ""
        try:
            if reply is not None:
                fields = {**self.replies.solve_fields(reply), **self.replies.solve_extras(reply)}
            else:
                fields = {
                    **self.replies.empty_solve_fields(error or {}),
                    **self.replies.empty_solve_extras(),
                }
            response = self.interfaces.message_class(response_type)(id=request_id, **fields)
            return self.interfaces.encode(response, response_type)
        except Exception:
            LOG.exception("building a Solve response failed")
            fields = {
                **self.replies.empty_solve_fields(_internal()),
                **self.replies.empty_solve_extras(),
            }
            response = self.interfaces.message_class(response_type)(id=request_id, **fields)
            return self.interfaces.encode(response, response_type)

    def answer_decompose(self, payload: bytes) -> bytes:
        """The CDR ``Decompose`` response to a CDR ``Decompose`` request (never raises)."""
        request_type = Interfaces.store_name("Decompose", "Request")
        response_type = Interfaces.store_name("Decompose", "Response")
        message, reply, error = self._answer("decompose", payload, request_type, decompose_request)
        request_id = message.id if message is not None else ""
        try:
            fields = self.replies.decompose_fields(reply, error)
            response = self.interfaces.message_class(response_type)(id=request_id, **fields)
            return self.interfaces.encode(response, response_type)
        except Exception:
            LOG.exception("building a Decompose response failed")
            fields = self.replies.decompose_fields(None, _internal())
            response = self.interfaces.message_class(response_type)(id=request_id, **fields)
            return self.interfaces.encode(response, response_type)

    # -- the topic pair ------------------------------------------------------------------------

    def _on_state(self, sample: zenoh.Sample) -> None:
        publisher = self._publisher
        if publisher is None:
            return
        try:
            commands = self.answer_state(sample.payload.to_bytes())
            self._published += 1
            publisher.put(
                commands, attachment=graph.attachment(self._published, self._publisher_gid)
            )
        except Exception:
            LOG.exception("answering a LoadTask message failed")

    def answer_state(self, payload: bytes) -> bytes:
        """The CDR ``WrenchCommands`` answer to a CDR ``LoadTask`` message (never raises)."""
        task_type = "allocsvc_interfaces/msg/LoadTask"
        commands_type = "allocsvc_interfaces/msg/WrenchCommands"
        message, reply, error = self._answer(
            "solve", payload, task_type, lambda m: solve_request(m, None), self.stream_context
        )
        header = message.header if message is not None else self._empty_header()
        try:
            fields = (
                self.replies.solve_fields(reply)
                if reply is not None
                else self.replies.empty_solve_fields(error or {})
            )
            commands = self.interfaces.message_class(commands_type)(header=header, **fields)
            return self.interfaces.encode(commands, commands_type)
        except Exception:
            LOG.exception("building a WrenchCommands message failed")
            fields = self.replies.empty_solve_fields(_internal())
            commands = self.interfaces.message_class(commands_type)(
                header=self._empty_header(), **fields
            )
            return self.interfaces.encode(commands, commands_type)

    def _empty_header(self) -> Any:
        time_class = self.interfaces.message_class("builtin_interfaces/msg/Time")
        header_class = self.interfaces.message_class("std_msgs/msg/Header")
        return header_class(stamp=time_class(sec=0, nanosec=0), frame_id="")


WARM_UP_NOTICE_SECONDS = 10.0
"""A warm-up still running after this long is compiling, not loading, the kernels (loading them
from numba's cache takes seconds): `RosNode.start` logs a warning saying why nothing is
declared yet."""

WARM_UP_ANSWERS = 20
"""Answers of each kind `warm_stream` gives before the node is declared (the first few of a
path import and cache what later ones reuse)."""


def warm_stream(node: RosNode, stopped: threading.Event) -> None:
    """Bring `node`'s process to the pace it keeps for hours: then freeze its heap.

    In order, each step skipped once `stopped` is set: the request kernel and the columnar
    kernels the service loads at start (`allocsvc.kernels.requests.warm_up` and
    `allocsvc.codec.columnar.warm_up` wait for a load already under way; while one runs it
    holds the GIL most of the time, and a 1 kHz stream beside it falls behind); then
    `WARM_UP_ANSWERS` answers each of a ``LoadTask`` (cross-check off and on) and of a
    ``Solve`` request, the paths a first message would otherwise run cold; then one full
    collection and `gc.freeze`. Every object held by then (modules, compiled kernels,
    interfaces) is long-lived, yet the cyclic collector would walk them again and again — a
    full collection over them stalls a stream for many messages; frozen, a collection
    walks only what came after. The collection runs here, before anything is declared, where
    its stall meets no message (figures: docs/performance.md).
    """
    from ..codec import columnar
    from ..kernels import requests

    steps: list[Callable[[], object]] = [requests.warm_up, columnar.warm_up]
    task, solve = _warm_up_payloads(node.interfaces)
    for _ in range(WARM_UP_ANSWERS):
        steps += [
            lambda: node.answer_state(task[0]),
            lambda: node.answer_state(task[1]),
            lambda: node.answer_solve(solve),
        ]
    for step in steps:
        if stopped.is_set():
            return
        step()
    gc.collect()
    gc.freeze()
    LOG.debug("ROS 2 node warm: %d objects frozen", gc.get_freeze_count())


def _warm_up_payloads(interfaces: Interfaces) -> tuple[tuple[bytes, bytes], bytes]:
    """CDR ``LoadTask`` messages (the stream's default, cross-check asked) and a ``Solve``
    request: a 12 kg box held by two arms, the second twice as costly."""
    from .messages import message_from

    values: dict[str, Any] = {
        "load": {
            "inertia": {"m": 12.0, "ixx": 0.2, "iyy": 0.3, "izz": 0.4, "com": {"z": 0.05}},
            "pose": {"position": {"x": 0.5, "z": 0.8}},
            "acceleration": {"linear": {"z": 0.5}},
        },
        "gravity": {"z": -9.81},
        "arms": [
            {"name": "left", "grapple": {"position": {"y": 0.3}}, "cost": [1.0]},
            {"name": "right", "grapple": {"position": {"y": -0.3}}, "cost": [2.0]},
        ],
    }
    task_type = "allocsvc_interfaces/msg/LoadTask"
    request_type = Interfaces.store_name("Solve", "Request")
    asked = interfaces.message_class("allocsvc_interfaces/msg/SolveOptions").CROSS_CHECK_ON
    tasks = tuple(
        interfaces.encode(
            message_from(interfaces.store, task_type, {**values, "options": options}), task_type
        )
        for options in ({}, {"cross_check": asked})
    )
    request = message_from(interfaces.store, request_type, {**values, "id": "warm-up"})
    return (tasks[0], tasks[1]), interfaces.encode(request, request_type)


@contextmanager
def _stopping_on_signals(stopped: threading.Event) -> Iterator[None]:
    """While inside, SIGINT and SIGTERM also set `stopped`, then do what they did before (call
    the handler, or the default action; an ignored signal stays ignored); the handlers are
    back on exit. A no-op off the main thread, where handlers cannot be set."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    before = {number: signal.getsignal(number) for number in _STOP_SIGNALS}
    before = {number: handler for number, handler in before.items() if handler is not None}

    def on_signal(number: int, frame: FrameType | None) -> None:
        handler = before[signal.Signals(number)]
        if handler == signal.SIG_IGN:
            return
        stopped.set()
        if callable(handler):
            handler(number, frame)
        else:  # the default action (termination), as if never caught
            signal.signal(number, signal.SIG_DFL)
            os.kill(os.getpid(), number)

    for number in before:  # (None: a handler not set from Python, left alone)
        signal.signal(number, on_signal)
    try:
        yield
    finally:
        for number, handler in before.items():
            signal.signal(number, handler)


_STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


_INFO_KINDS = {"SS": "services", "MS": "subscriptions", "MP": "publishers"}
"""The ``info`` list of each liveliness entity kind."""


def _internal() -> dict[str, Any]:
    return InternalError("the service failed to build its ROS answer; see its log").to_wire()[
        "error"
    ]


def _reply_attachment(request: zenoh.ZBytes | None) -> bytes | None:
    """The request's sequence number and client GID, with the reply's own source timestamp
    (as rmw_zenoh's service servers send it); None when the request carried none."""
    if request is None:
        return None
    try:
        sequence, _, gid = graph.parse_attachment(request.to_bytes())
    except ValueError as exc:
        LOG.warning("a ROS request's attachment is malformed: %s", exc)
        return None
    return graph.attachment(sequence, gid)
