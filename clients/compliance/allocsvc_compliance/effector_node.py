"""An ideal effector as its own Zenoh node, and the proxy that drives it (`RemoteRobot`).

The node (``allocsvc-compliance-effector --name arm0 --listen tcp/127.0.0.1:7450``) declares,
under ``<namespace>/<name>`` (namespace default ``compliance/robot``):

- ``.../step`` — queryable: payload a robot.step message (sensor reading, dt, optional
  command), reply the robot.state message after the step (lock-step with the simulation);
- ``.../state`` — queryable: the current robot.state message;
- ``.../command`` — subscriber: a robot.command message, applied at the next step (for
  controllers that stream commands instead of sending them with the step).

A malformed message gets ``reply_err`` with ``{"error": {"code": "invalid_message", ...}}``.
Readiness is one line on stderr: ``allocsvc-compliance-effector: serving <ns>/<name> on ...``.
"""

from __future__ import annotations

import argparse
import json
import signal
import sys
import threading
from collections.abc import Sequence
from typing import Any

import zenoh

from .effector import (
    EffectorCommand,
    EffectorState,
    IdealEffector,
    MessageError,
    wrench_from_message,
    wrench_to_message,
)
from .service_client import ServiceUnreachable, open_session
from .spatial import FloatArray

DEFAULT_NAMESPACE = "compliance/robot"
JSON = zenoh.Encoding.APPLICATION_JSON


class EffectorNode:
    """An `IdealEffector` served on a Zenoh session (see the module docstring)."""

    def __init__(
        self, session: zenoh.Session, name: str, namespace: str = DEFAULT_NAMESPACE
    ) -> None:
        self.effector = IdealEffector(name)
        self.key = f"{namespace.strip('/')}/{name}"
        self._lock = threading.Lock()
        self._pending: EffectorCommand | None = None
        self._declared: list[Any] = [
            session.declare_queryable(f"{self.key}/step", self._on_step),
            session.declare_queryable(f"{self.key}/state", self._on_state),
            session.declare_subscriber(f"{self.key}/command", self._on_command),
        ]

    def handle_step(self, message: Any) -> dict[str, Any]:
        """Apply one robot.step message; return the robot.state message (raises MessageError)."""
        if not isinstance(message, dict):
            raise MessageError("step: expected an object")
        dt = message.get("dt")
        if not isinstance(dt, int | float) or dt < 0:
            raise MessageError("step/dt: expected a number >= 0")
        sensor = wrench_from_message(message.get("sensor"), "step/sensor")
        raw = message.get("command")
        with self._lock:
            command = EffectorCommand.from_message(raw) if raw is not None else self._pending
            self._pending = None
            return self.effector.step(float(dt), sensor, command).to_message()

    def _on_step(self, query: zenoh.Query) -> None:
        try:
            payload = query.payload.to_bytes() if query.payload is not None else b""
            reply = self.handle_step(json.loads(payload))
            query.reply(query.key_expr, json.dumps(reply).encode(), encoding=JSON)
        except (MessageError, ValueError) as exc:
            error = {"error": {"code": "invalid_message", "message": str(exc)}}
            query.reply_err(json.dumps(error).encode(), encoding=JSON)

    def _on_state(self, query: zenoh.Query) -> None:
        with self._lock:
            state = self.effector.state().to_message()
        query.reply(query.key_expr, json.dumps(state).encode(), encoding=JSON)

    def _on_command(self, sample: zenoh.Sample) -> None:
        try:
            command = EffectorCommand.from_message(json.loads(sample.payload.to_bytes()))
        except (MessageError, ValueError):
            return  # a stream has no one to answer; a malformed command is dropped
        with self._lock:
            self._pending = command

    def close(self) -> None:
        """Undeclare the queryables and the subscriber."""
        for entity in self._declared:
            entity.undeclare()


class RemoteRobot:
    """A `VirtualRobot` whose effector runs in an `EffectorNode` elsewhere.

    Parameters
    ----------
    name
        The robot's name (the node's ``--name``).
    connect
        Endpoints of the node.
    namespace
        Its key namespace.
    timeout_s
        Longest wait for one step [s].

    Raises
    ------
    ServiceUnreachable
        If no session can be opened (at construction) or the node does not answer (at a step).
    """

    def __init__(
        self,
        name: str,
        connect: Sequence[str],
        namespace: str = DEFAULT_NAMESPACE,
        timeout_s: float = 5.0,
    ) -> None:
        self.name = name
        self.connect = list(connect)
        self.key = f"{namespace.strip('/')}/{name}/step"
        self.timeout_s = timeout_s
        self._session = open_session(self.connect, what=f"effector node {name!r}")

    def step(
        self, dt_s: float, sensor_in_hand: FloatArray, command: EffectorCommand | None
    ) -> EffectorState:
        """One lock-step over Zenoh (see `VirtualRobot.step`)."""
        message = {
            "dt": float(dt_s),
            "sensor": wrench_to_message(sensor_in_hand),
            "command": command.to_message() if command is not None else None,
        }
        replies = self._session.get(
            self.key, payload=json.dumps(message).encode(), encoding=JSON, timeout=self.timeout_s
        )
        for reply in replies:
            if reply.ok is not None:
                return EffectorState.from_message(json.loads(reply.ok.payload.to_bytes()))
            assert reply.err is not None
            raise ServiceUnreachable(
                f"effector node {self.name!r} refused a step: {reply.err.payload.to_string()}"
            )
        raise ServiceUnreachable(
            f"effector node {self.name!r} does not answer {self.key} via {', '.join(self.connect)}"
        )

    def close(self) -> None:
        """Close the session."""
        if not self._session.is_closed():
            self._session.close()


def serve(name: str, listen: Sequence[str], namespace: str = DEFAULT_NAMESPACE) -> int:
    """Run an effector node until SIGINT/SIGTERM; return the exit code."""
    config = zenoh.Config()
    config.insert_json5("mode", json.dumps("peer"))
    config.insert_json5("listen/endpoints", json.dumps(list(listen)))
    config.insert_json5("scouting/multicast/enabled", "false")
    try:
        session = zenoh.open(config)
    except zenoh.ZError as exc:
        sys.stderr.write(
            f"allocsvc-compliance-effector: error: cannot listen on {', '.join(listen)}: {exc}\n"
        )
        return 1
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    node = EffectorNode(session, name, namespace)
    sys.stderr.write(f"allocsvc-compliance-effector: serving {node.key} on {', '.join(listen)}\n")
    sys.stderr.flush()
    while not stop.wait(0.2):
        pass
    node.close()
    session.close()
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``allocsvc-compliance-effector``."""
    parser = argparse.ArgumentParser(
        prog="allocsvc-compliance-effector",
        description="One ideal effector as its own Zenoh node (virtual robot interface).",
    )
    parser.add_argument("--name", required=True, help="robot name, e.g. arm0")
    parser.add_argument(
        "--listen",
        action="append",
        default=None,
        help="Zenoh endpoint (default tcp/127.0.0.1:7450)",
    )
    parser.add_argument("--namespace", default=DEFAULT_NAMESPACE, help="key namespace")
    args = parser.parse_args(argv)
    return serve(args.name, args.listen or ["tcp/127.0.0.1:7450"], args.namespace)


if __name__ == "__main__":
    sys.exit(main())
