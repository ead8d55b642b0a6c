"""``allocsvc serve``: run the Zenoh service; ``allocsvc demo``: serve, query once, exit.

``serve`` prints nothing on stdout. On stderr it prints one readiness line once every key is
declared — ``allocsvc: serving <prefix>/** on <endpoints> (instance <id>)`` — and logs. A start-up
failure (port in use, bad endpoint or config file) is one ``allocsvc: error: ...`` line and exit
code 1. SIGINT / SIGTERM: stop accepting, answer the queries already received, exit 0.

Zenoh itself is imported only when one of these commands runs (`allocsvc.service`).
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import sys
from collections.abc import Callable
from typing import Any

from ..codec.caps import Caps
from .endpoints import DEFAULT_HELP, ENDPOINT_VARIABLE, default_endpoints

EXIT_OK, EXIT_STARTUP = 0, 1

DEMO_REQUEST: dict[str, Any] = {
    "id": "demo-1",
    "load": {
        "mass": 12.0,
        "inertia": [[0.2, 0.0, 0.0], [0.0, 0.3, 0.0], [0.0, 0.0, 0.4]],
        "com": [0.0, 0.0, 0.05],
        "pose": {"position": [0.5, 0.0, 0.8], "orientation": [0.0, 0.0, 0.0, 1.0]},
        "acceleration": {"linear": [0.0, 0.0, 0.5], "angular": [0.0, 0.0, 0.0]},
    },
    "arms": [
        {"name": "left", "grapple": {"position": [0.0, 0.3, 0.0]}, "cost": {"weight": 1.0}},
        {"name": "right", "grapple": {"position": [0.0, -0.3, 0.0]}, "cost": {"weight": 2.0}},
    ],
}
"""The worked 2-arm example: a 12 kg box lifted at 0.5 m/s², the right arm twice as costly."""


def format_json(value: Any, indent: int = 0) -> str:
    """JSON for humans: objects one key per line, arrays of numbers (vectors, matrix rows) inline.

    Parameters
    ----------
    value
        Any JSON value.
    indent
        Current indentation [spaces].
    """
    pad, inner = " " * indent, " " * (indent + 2)
    if isinstance(value, dict) and value:
        items = [f"{inner}{json.dumps(k)}: {format_json(v, indent + 2)}" for k, v in value.items()]
        return "{\n" + ",\n".join(items) + f"\n{pad}}}"
    if isinstance(value, list) and value:
        flat = all(not isinstance(v, dict | list) for v in value)
        rows = all(
            isinstance(v, list) and not any(isinstance(x, dict | list) for x in v) for v in value
        )
        if flat or rows:
            return json.dumps(value)
        items = [f"{inner}{format_json(v, indent + 2)}" for v in value]
        return "[\n" + ",\n".join(items) + f"\n{pad}]"
    return json.dumps(value)


def _positive_int(text: str) -> int:
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, not {value}")
    return value


def _add_zenoh_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--listen",
        "-l",
        action="append",
        metavar="ENDPOINT",
        help=f"endpoint to listen on, repeatable ({DEFAULT_HELP}; with --config, the file's)",
    )
    parser.add_argument(
        "--connect",
        "-e",
        action="append",
        metavar="ENDPOINT",
        help="endpoint to connect to (e.g. a zenohd router), repeatable",
    )
    parser.add_argument(
        "--config",
        "-c",
        metavar="FILE",
        help="Zenoh JSON5 config file; replaces the embedded default (--listen/--connect still "
        "override it)",
    )
    parser.add_argument(
        "--mode", choices=("peer", "router", "client"), help="Zenoh mode (default peer)"
    )
    parser.add_argument("--prefix", default="allocsvc", help="key prefix (default allocsvc)")


ROS_ROUTER = "tcp/127.0.0.1:7447"
"""Where a ROS 2 router (``ros2 run rmw_zenoh_cpp rmw_zenohd``) listens by default."""

ROS_LISTEN = "tcp/127.0.0.1:0"
"""``serve --ros`` listens here unless told: a port of the system's choosing, as rmw_zenoh's
sessions do (the router tells peers where), so the router keeps 7447."""


def _add_ros_arguments(parser: argparse.ArgumentParser) -> None:
    ros = parser.add_argument_group(
        "ROS 2", "serve allocsvc_interfaces through rmw_zenoh's conventions (docs/ros.md)"
    )
    ros.add_argument(
        "--ros",
        action="store_true",
        help="also be a ROS 2 node: services solve and decompose, topics load_task -> "
        "wrench_commands; connects to the ROS router and, without --listen, listens on "
        f"{ROS_LISTEN} (or $ALLOCSVC_ENDPOINT)",
    )
    ros.add_argument(
        "--ros-domain",
        type=int,
        default=None,
        metavar="ID",
        help="ROS domain id (default $ROS_DOMAIN_ID, else 0)",
    )
    ros.add_argument("--ros-namespace", default="/", help="the node's namespace (default /)")
    ros.add_argument("--ros-node", default="allocsvc", help="the node's name (default allocsvc)")
    ros.add_argument(
        "--ros-router",
        default=ROS_ROUTER,
        metavar="ENDPOINT",
        help=f"the ROS router to connect to (default {ROS_ROUTER}); 'none': connect nowhere",
    )


def add_parser(subparsers: Any) -> None:
    """Add ``serve`` and ``demo``."""
    caps = Caps()
    serve = subparsers.add_parser(
        "serve", help="run the Zenoh queryable service", description=__doc__
    )
    _add_zenoh_arguments(serve)
    serve.add_argument(
        "--no-cross-check",
        action="store_true",
        help="do not cross-check lone requests by default (a request can still ask)",
    )
    serve.add_argument(
        "--workers",
        type=_positive_int,
        default=None,
        help="threads of the pool that serves batches and trajectories (lone requests are "
        "answered on their queryable's own thread); default 4",
    )
    serve.add_argument("--instance-id", help="liveliness token id (default the Zenoh id)")
    serve.add_argument(
        "--max-payload-bytes",
        type=_positive_int,
        default=caps.max_payload_bytes,
        help=f"largest payload [bytes] (default {caps.max_payload_bytes})",
    )
    serve.add_argument(
        "--max-arms",
        type=_positive_int,
        default=caps.max_arms,
        help=f"most arms per request (default {caps.max_arms})",
    )
    serve.add_argument(
        "--max-batch",
        type=_positive_int,
        default=caps.max_batch,
        help=f"most items per batch (default {caps.max_batch})",
    )
    serve.add_argument(
        "--max-depth",
        type=_positive_int,
        default=caps.max_depth,
        help=f"deepest JSON nesting (default {caps.max_depth})",
    )
    serve.add_argument(
        "--max-columnar-problems",
        type=_positive_int,
        default=caps.max_columnar_problems,
        help=f"most problems per columnar (.npz) payload (default {caps.max_columnar_problems})",
    )
    serve.add_argument(
        "--max-queued",
        type=_positive_int,
        default=None,
        metavar="N",
        help="most queries held at once (queued or being served); one more is refused with "
        "the error overloaded (default 1024)",
    )
    serve.add_argument(
        "--no-warm-up",
        action="store_true",
        help="do not load the compiled kernels at start: lone requests and small batches run "
        "the same arithmetic interpreted (slower per request); a batch of 64 or more, or a "
        "columnar payload, loads the kernel it needs when it comes (compiling it if numba's "
        "cache lacks it). For short-lived instances that answer few requests; not with --ros",
    )
    serve.add_argument(
        "--log-payloads",
        action="store_true",
        help="log each request payload (first 4 KiB) at INFO on logger allocsvc.service.payloads; "
        "off by default: no log line carries payload content otherwise",
    )
    _add_ros_arguments(serve)
    serve.set_defaults(func=run_serve)

    demo = subparsers.add_parser(
        "demo",
        help="start the service, answer one worked 2-arm request from a client, exit",
        description="Start the service (embedded default: peer on $ALLOCSVC_ENDPOINT, else "
        "tcp/127.0.0.1:7447), query it from a separate client session with a worked 2-arm "
        "request, print request and reply.",
    )
    _add_zenoh_arguments(demo)
    demo.set_defaults(func=run_demo)


def run_serve(args: argparse.Namespace) -> int:
    """``allocsvc serve``: serve until SIGINT/SIGTERM."""
    from .. import service

    service.route_zenoh_logs_to_stderr()
    # Without --listen: $ALLOCSVC_ENDPOINT or the built-in endpoint, unless a --config file says.
    listen = args.listen or (None if args.config else default_endpoints())
    connect = args.connect
    companions = []
    if args.ros and args.no_warm_up:
        sys.stderr.write(
            "allocsvc: error: --no-warm-up does not go with --ros: the ROS node's 1 kHz stream "
            "needs the compiled kernels, and it declares itself only once they are loaded\n"
        )
        return EXIT_STARTUP
    if args.ros:
        if (
            not args.listen
            and not args.config
            and not os.environ.get(ENDPOINT_VARIABLE, "").strip()
        ):
            listen = [ROS_LISTEN]
        if args.ros_router != "none":
            connect = [*(connect or []), args.ros_router]
        companions.append(_ros_node_factory(args))
    try:
        config = service.build_config(listen, connect, args.config, args.mode)
    except service.StartupError as exc:
        sys.stderr.write(f"allocsvc: error: {exc}\n")
        return EXIT_STARTUP
    if args.log_payloads:  # shown whatever --log-level says: the flag is the explicit ask
        logging.getLogger("allocsvc.service.payloads").setLevel(logging.INFO)
    caps = Caps(
        max_payload_bytes=args.max_payload_bytes,
        max_arms=args.max_arms,
        max_batch=args.max_batch,
        max_depth=args.max_depth,
        max_columnar_problems=args.max_columnar_problems,
    )
    return service.main(
        config,
        args.prefix,
        cross_check=not args.no_cross_check,
        caps=caps,
        workers=args.workers or service.DEFAULT_WORKERS,
        instance_id=args.instance_id,
        log_payloads=args.log_payloads,
        max_queued=args.max_queued or service.DEFAULT_MAX_QUEUED,
        companions=companions,
        warm_up=not args.no_warm_up,
    )


def _ros_node_factory(args: argparse.Namespace) -> Callable[..., Any]:
    """Makes the ROS 2 node on the service's session (rosbags is imported only then)."""

    def make(session: Any, context: Any) -> Any:
        from .. import service

        try:
            from ..ros.node import RosNode, default_domain

            domain = default_domain() if args.ros_domain is None else args.ros_domain
            return RosNode(
                session,
                context,
                domain=domain,
                namespace=args.ros_namespace,
                node_name=args.ros_node,
                warm_up=True,
            )
        except ImportError as exc:
            raise service.StartupError(
                f"serve --ros needs rosbags ({exc}): pip install 'allocsvc[ros]'"
            ) from None

    return make


def run_demo(args: argparse.Namespace) -> int:
    """``allocsvc demo``: one round trip through a real service, printed on stdout."""
    from .. import service
    from ..client import Client, ServiceUnavailable

    listen = args.listen or default_endpoints()
    try:
        config = service.build_config(listen, args.connect, args.config, args.mode)
        prefix = service.check_prefix(args.prefix)
        session = service.open_session(config)
    except service.StartupError as exc:
        sys.stderr.write(f"allocsvc: error: {exc}\n")
        return EXIT_STARTUP
    try:
        with service.Service(session, prefix, warm_up=False) as running:
            sys.stderr.write(
                f"allocsvc: serving {prefix}/** on {', '.join(listen)} "
                f"(instance {running.instance_id})\n"
            )
            try:
                with Client(connect=listen, prefix=prefix) as client:
                    reply = client.solve(DEMO_REQUEST)
            except ServiceUnavailable as exc:
                sys.stderr.write(f"allocsvc: error: {exc}\n")
                return EXIT_STARTUP
    finally:
        session.close()
    out = sys.stdout
    out.write(f"# request to {prefix}/solve\n{format_json(DEMO_REQUEST)}\n")
    out.write(f"# reply\n{format_json(reply)}\n")
    out.flush()
    return EXIT_OK
