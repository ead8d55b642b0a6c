"""``allocsvc query KEY [FILE|-]`` and ``allocsvc info``: a terminal client of a running service.

KEY is an operation (``solve``, ``decompose``, ``info``, …, sent to ``<prefix>/KEY``) or a full
key expression containing ``/``. The payload is FILE, or stdin for ``-`` (default; with no FILE
and stdin a terminal the payload is empty). The session is a Zenoh *client* that connects to
``--connect`` (default ``$ALLOCSVC_ENDPOINT``, else ``tcp/127.0.0.1:7447``), retrying
``--retries`` times.

Output: the reply JSON on stdout. Exit codes: 0 answered; 1 an error reply (its error JSON on
stderr) or unreadable input; 2 a batch in which some items failed (their errors are in place in
the output); 3 no service reachable, none answering, or no reply within ``--timeout``.
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

import orjson

from .endpoints import DEFAULT_HELP, default_endpoints

EXIT_OK, EXIT_ERROR, EXIT_PARTIAL, EXIT_UNAVAILABLE = 0, 1, 2, 3


def _add_client_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--connect",
        "-e",
        action="append",
        metavar="ENDPOINT",
        help=f"service or router endpoint, repeatable ({DEFAULT_HELP})",
    )
    parser.add_argument("--prefix", default="allocsvc", help="key prefix (default allocsvc)")
    parser.add_argument(
        "--timeout", type=float, default=10.0, help="reply timeout [s] (default 10)"
    )
    parser.add_argument(
        "--retries", type=int, default=3, help="connection retries (default 3, 0.5 s apart)"
    )
    parser.add_argument("--pretty", action="store_true", help="indent the JSON output")


def add_parser(subparsers: Any) -> None:
    """Add ``query`` and ``info``."""
    query = subparsers.add_parser(
        "query", help="send one request (or batch) to a running service", description=__doc__
    )
    query.add_argument("key", metavar="KEY", help="operation (solve, decompose, info, …) or key")
    query.add_argument(
        "input", nargs="?", default=None, metavar="FILE", help="request file, or - for stdin"
    )
    _add_client_arguments(query)
    query.set_defaults(func=run_query)

    info = subparsers.add_parser(
        "info", help="version, solvers and limits of a running service", description=__doc__
    )
    _add_client_arguments(info)
    info.set_defaults(func=run_query, key="info", input=None)


def _read_payload(path: str | None, key: str) -> bytes:
    if path is None:
        if key.rsplit("/", 1)[-1] == "info" or sys.stdin is None or sys.stdin.isatty():
            return b""
        path = "-"
    if path == "-":
        return sys.stdin.buffer.read()
    with open(path, "rb") as handle:
        return handle.read()


def _write_json(body: bytes, pretty: bool, stream: Any) -> None:
    if pretty:
        from .serve import format_json

        body = format_json(orjson.loads(body)).encode()
    stream.write(body + b"\n")
    stream.flush()


def run_query(args: argparse.Namespace) -> int:
    """Send the payload, print the reply; return the exit code."""
    from ..client import Client, InvalidArgument, ServiceUnavailable

    try:
        payload = _read_payload(args.input, args.key)
    except OSError as exc:
        message = {"error": {"code": "invalid_request", "message": f"cannot read input: {exc}"}}
        sys.stderr.write(orjson.dumps(message).decode() + "\n")
        return EXIT_ERROR
    try:
        with Client(
            connect=args.connect or default_endpoints(),
            prefix=args.prefix,
            timeout=args.timeout,
            connect_retries=max(0, args.retries),
        ) as client:
            ok, body = client.query_raw(args.key, payload)
    except InvalidArgument as exc:
        sys.stderr.write(orjson.dumps(exc.to_wire()).decode() + "\n")
        return EXIT_ERROR
    except ServiceUnavailable as exc:
        sys.stderr.write(f"allocsvc: {exc}\n")
        return EXIT_UNAVAILABLE
    if not ok:
        _write_json(body, False, sys.stderr.buffer)
        return EXIT_ERROR
    _write_json(body, args.pretty, sys.stdout.buffer)
    try:
        data = orjson.loads(body)
    except orjson.JSONDecodeError:
        return EXIT_OK
    if isinstance(data, list) and any(isinstance(i, dict) and "error" in i for i in data):
        return EXIT_PARTIAL
    return EXIT_OK
