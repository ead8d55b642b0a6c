"""``allocsvc solve|decompose FILE|-``: one JSON request, a JSON array, or JSON Lines.

Output: one object, one array, or one line per input line, on stdout. Exit codes:
0 every problem served (an ``infeasible`` status is served); 1 the input as a whole cannot be
read or served (a JSON error on stderr); 2 some items of a batch failed (their errors are in
the output, in place).
"""

from __future__ import annotations

import argparse
import sys
from typing import TYPE_CHECKING, Any, BinaryIO

import orjson
from tqdm import tqdm

from ..codec.npz import is_npz
from .columnar import run_npz

if TYPE_CHECKING:
    from ..codec.operations import OperationContext

# The JSON path's modules (codec, solvers) are imported when a JSON input arrives, so that a
# columnar .npz run does not pay for them at process start.

EXIT_OK, EXIT_FAILED, EXIT_PARTIAL = 0, 1, 2

LINES_PER_CHUNK = 4096
"""JSON Lines are parsed and solved this many at a time (one kernel call per chunk; 256 measured
no faster per line, docs/performance.md)."""

_BLANK = object()
"""Stands for a blank line (no output line)."""

PROGRESS_MIN_LINES = 10_000
"""JSON Lines inputs at least this long show a progress bar on stderr (when it is a terminal)."""

BATCH_OPERATIONS: tuple[tuple[str, str], ...] = (
    ("solve", "optimal force distribution (docs/design.md §4 solve)"),
    ("decompose", "co-/counter-active split of measured wrenches"),
)


def add_parser(subparsers: Any, operations: tuple[tuple[str, str], ...] = BATCH_OPERATIONS) -> None:
    """Add one batch subcommand per operation."""
    for name, help_text in operations:
        parser = subparsers.add_parser(name, help=help_text, description=__doc__)
        parser.add_argument("input", nargs="?", default="-", help="FILE or - for stdin")
        parser.add_argument(
            "--cross-check",
            action="store_true",
            help="cross-check every problem with a QP solver (default: residual only)",
        )
        parser.add_argument(
            "--out",
            default=None,
            metavar="FILE",
            help="output file; required for a columnar .npz input (solve only), - for stdout",
        )
        parser.add_argument(
            "--engine",
            choices=("auto", "numba", "numpy"),
            default="auto",
            help="columnar .npz only: auto (numpy below 5e6 problems, where numba's start-up "
            "costs more than it saves; numba above), numba, or numpy",
        )
        parser.set_defaults(func=run_batch, operation=name)


def _open(path: str) -> BinaryIO:
    return sys.stdin.buffer if path == "-" else open(path, "rb")


def run_batch(args: argparse.Namespace) -> int:
    """Read, serve and write a whole input; return the exit code."""
    out_path = getattr(args, "out", None)
    if args.operation == "solve" and args.input != "-" and is_npz(args.input):
        return run_npz(args.input, out_path, sys.stdout.buffer, getattr(args, "engine", "auto"))
    try:
        with _open(args.input) as handle:
            payload = handle.read()
    except OSError as exc:
        sys.stderr.write(
            orjson.dumps(
                {
                    "error": {
                        "code": "invalid_request",
                        "message": f"cannot read {args.input}: {exc}",
                    }
                }
            ).decode()
            + "\n"
        )
        return EXIT_FAILED
    if args.operation == "solve" and is_npz(args.input, payload[:4]):
        return run_npz(payload, out_path, sys.stdout.buffer, getattr(args, "engine", "auto"))
    from ..codec.dispatch import handle_parsed
    from ..codec.operations import OperationContext
    from ..errors import InvalidJson

    context = OperationContext(single=True, cross_check_single=bool(args.cross_check))
    out = sys.stdout.buffer
    try:
        data = orjson.loads(payload)
    except orjson.JSONDecodeError:
        lines = payload.splitlines()
        if len([line for line in lines if line.strip()]) < 2:
            error = InvalidJson("input is neither JSON nor JSON Lines").to_wire()
            sys.stderr.write(orjson.dumps(error).decode() + "\n")
            return EXIT_FAILED
        return run_lines(args.operation, lines, context, out)
    outcome = handle_parsed(args.operation, data, context)
    if not outcome.ok:
        sys.stderr.write(outcome.body.decode() + "\n")
        return EXIT_FAILED
    out.write(outcome.body + b"\n")
    out.flush()
    return EXIT_PARTIAL if outcome.failed_items else EXIT_OK


def run_lines(operation: str, lines: list[bytes], context: OperationContext, out: BinaryIO) -> int:
    """JSON Lines: one output line per input line; a bad line is an error line in place.

    Lines go in chunks of `LINES_PER_CHUNK`, each chunk's requests answered together
    (`allocsvc.codec.dispatch.handle_lone`: one kernel call for a chunk of solve requests).
    """
    from ..codec.dispatch import GC_PAUSE_MIN_ITEMS, handle_lone, paused_gc
    from ..codec.json_io import dump_json
    from ..errors import InvalidJson

    failed = False
    with (
        tqdm(
            total=len(lines),
            unit="line",
            file=sys.stderr,
            disable=None if len(lines) >= PROGRESS_MIN_LINES else True,
        ) as progress,
        paused_gc(len(lines) >= GC_PAUSE_MIN_ITEMS),
    ):
        for start in range(0, len(lines), LINES_PER_CHUNK):
            chunk = lines[start : start + LINES_PER_CHUNK]
            parsed: list[Any] = []
            for offset, line in enumerate(chunk):
                if not line.strip():
                    parsed.append(_BLANK)
                    continue
                try:
                    parsed.append(orjson.loads(line))
                except orjson.JSONDecodeError as exc:
                    parsed.append(InvalidJson(f"line {start + offset + 1} is not JSON: {exc}"))
            requests = [
                (offset, data)
                for offset, data in enumerate(parsed)
                if data is not _BLANK and not isinstance(data, InvalidJson)
            ]
            outcomes = dict(
                zip(
                    (offset for offset, _ in requests),
                    handle_lone(operation, [data for _, data in requests], context),
                    strict=True,
                )
            )
            written: list[bytes] = []
            for offset, data in enumerate(parsed):
                index = start + offset
                if data is _BLANK:
                    continue
                if isinstance(data, InvalidJson):
                    failed = True
                    written.append(dump_json(data.to_wire(index=index)))
                    continue
                outcome = outcomes[offset]
                if not outcome.ok:
                    failed = True
                    body = orjson.loads(outcome.body)
                    body["error"]["index"] = index
                    written.append(dump_json(body))
                else:
                    failed = failed or outcome.failed_items > 0
                    written.append(outcome.body)
            if written:
                out.write(b"\n".join(written) + b"\n")
            progress.update(len(chunk))
    out.flush()
    return EXIT_PARTIAL if failed else EXIT_OK
