"""``allocsvc motion FILE|-`` and ``allocsvc plan FILE|- [--plot FILE.png]``.

The same input and output rules as ``solve`` (one JSON request, a JSON array, or JSON Lines;
exit codes 0 / 1 / 2), served by `batch.run_batch`. ``--plot`` additionally draws the first
plan of the output — hand paths in the task frame and per-arm force and torque profiles — to a
PNG with matplotlib's headless Agg renderer (imported only when ``--plot`` is given). Without
matplotlib (the ``plot`` extra), ``--plot`` is one ``allocsvc plan: error: ...`` line naming
``pip install 'allocsvc[plot]'`` and exit code 1, before any plan is computed.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import sys
from collections.abc import Iterator
from typing import Any, BinaryIO

import orjson

from .batch import EXIT_FAILED, run_batch
from .batch import add_parser as add_batch_parser

MOTION_OPERATIONS: tuple[tuple[str, str], ...] = (
    ("motion", "coordinated hand motions along a load trajectory (eq. 1-5)"),
    ("plan", "hand motions plus nominal per-arm wrenches along a load trajectory (fig. 1)"),
)


def add_parser(subparsers: Any) -> None:
    """Add ``motion`` and ``plan`` (with ``--plot``)."""
    add_batch_parser(subparsers, operations=MOTION_OPERATIONS)
    plan_parser = subparsers.choices["plan"]
    plan_parser.add_argument(
        "--plot",
        default=None,
        metavar="FILE.png",
        help="also draw the first plan's hand paths and force profiles to this PNG",
    )
    plan_parser.set_defaults(func=run_plan)


class _TeeBuffer:
    """A binary stream that writes to `target` and keeps a copy."""

    def __init__(self, target: BinaryIO, copy: io.BytesIO) -> None:
        self._target = target
        self._copy = copy

    def write(self, data: bytes) -> int:
        self._copy.write(data)
        return self._target.write(data)

    def flush(self) -> None:
        self._target.flush()


class _TeeStdout:
    """Stands in for `sys.stdout` so that what `run_batch` writes is also captured."""

    def __init__(self, stdout: Any, copy: io.BytesIO) -> None:
        self._stdout = stdout
        self.buffer = _TeeBuffer(stdout.buffer, copy)

    def write(self, text: str) -> int:
        return int(self._stdout.write(text))

    def flush(self) -> None:
        self._stdout.flush()


@contextlib.contextmanager
def _captured_stdout(copy: io.BytesIO) -> Iterator[None]:
    original = sys.stdout
    sys.stdout = _TeeStdout(original, copy)  # type: ignore[assignment]
    try:
        yield
    finally:
        sys.stdout = original


def plan_replies(output: bytes) -> list[dict[str, Any]]:
    """The successful plan replies in a plan run's output (object, array, or JSON Lines)."""
    try:
        documents = [orjson.loads(output)]
    except orjson.JSONDecodeError:
        documents = [orjson.loads(line) for line in output.splitlines() if line.strip()]
    replies: list[dict[str, Any]] = []
    for document in documents:
        items = document if isinstance(document, list) else [document]
        replies.extend(
            item for item in items if isinstance(item, dict) and "arms" in item and "load" in item
        )
    return replies


def run_plan(args: argparse.Namespace) -> int:
    """``allocsvc plan``: `run_batch`, then the plot if asked for."""
    if args.plot is None:
        return run_batch(args)
    from .plot import matplotlib_missing, plot_plan

    missing = matplotlib_missing()
    if missing is not None:
        sys.stderr.write(f"allocsvc plan: error: {missing}\n")
        return EXIT_FAILED
    copy = io.BytesIO()
    with _captured_stdout(copy):
        code = run_batch(args)
    if code == EXIT_FAILED:
        return code
    replies = plan_replies(copy.getvalue())
    if not replies:
        sys.stderr.write("allocsvc plan --plot: no successful plan to draw\n")
        return EXIT_FAILED
    plot_plan(replies[0], args.plot)
    if len(replies) > 1:
        sys.stderr.write(f"allocsvc plan --plot: drew the first of {len(replies)} plans\n")
    return code
