"""The ``allocsvc`` command line. The only package that imports CLI/progress libraries.

Each subcommand lives in its own module with ``add_parser(subparsers)``; the module sets the
parser's ``func`` default to a function taking the parsed arguments and returning an exit code.
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Sequence
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import argparse

# argparse and logging are imported where used: `solve IN.npz --out OUT` is served before
# either is needed (their import would be a noticeable part of that path's process start).

SUBCOMMAND_MODULES: tuple[str, ...] = ("batch", "motion", "serve", "query", "bench")
"""Modules under `allocsvc.cli` that add subcommands, in the order ``--help`` lists them."""


def build_parser() -> argparse.ArgumentParser:
    """The top-level parser with every subcommand."""
    import argparse

    from ..version import __version__

    parser = argparse.ArgumentParser(
        prog="allocsvc",
        description="Optimal force distribution for multiple cooperating arms (Bruhm 1985).",
    )
    parser.add_argument("--version", action="version", version=f"allocsvc {__version__}")
    parser.add_argument(
        "--log-level", default="WARNING", help="log level on stderr (default WARNING)"
    )
    subparsers = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in SUBCOMMAND_MODULES:
        importlib.import_module(f"{__name__}.{name}").add_parser(subparsers)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``allocsvc``; returns the process exit code."""
    from .columnar import run_npz_argv

    argv = sys.argv[1:] if argv is None else list(argv)
    served = run_npz_argv(argv)  # solve IN.npz --out OUT: no parser, no other subcommand imported
    if served is not None:
        return served
    import logging

    args = build_parser().parse_args(argv)
    logging.basicConfig(
        level=getattr(logging, str(args.log_level).upper(), logging.WARNING),
        stream=sys.stderr,
        format="%(asctime)s %(levelname)s %(name)s: %(message)s",
    )
    code: int = args.func(args)
    return code


if __name__ == "__main__":
    sys.exit(main())
