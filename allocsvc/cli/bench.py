"""``allocsvc bench [--quick] [--json FILE] [--plot FILE.png]``: the performance table.

Runs every figure side by side with its baseline and prints one table on stdout (progress on
stderr). ``--quick`` uses small sizes and few repeats: it proves the benchmark works (CI), its
figures are not the ones to quote. Exit code 0 whether or not targets are met — a benchmark
reports, it does not judge; 1 if the benchmarks are not installed.

The benchmarks are the package `allocsvc_bench` (``benchmarks/allocsvc_bench/`` of the
repository, shipped in the same wheel), imported only when this command runs.
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import sys
from typing import Any

BENCH_PACKAGE = "allocsvc_bench"
"""The benchmark package: outside the runtime package `allocsvc`, which never imports it."""

EXIT_OK, EXIT_MISSING = 0, 1


def add_parser(subparsers: Any) -> None:
    """Add ``bench``."""
    parser = subparsers.add_parser(
        "bench", help="run the performance benchmarks", description=__doc__
    )
    parser.add_argument("--quick", action="store_true", help="small sizes, few repeats")
    parser.add_argument("--json", metavar="FILE", help="also write the rows as JSON")
    parser.add_argument("--plot", metavar="FILE.png", help="draw solver times vs n")
    parser.add_argument(
        "--no-service", action="store_true", help="skip the rows that start the Zenoh service"
    )
    parser.add_argument(
        "--service-only", action="store_true", help="only the rows that start the Zenoh service"
    )
    parser.set_defaults(func=run_bench)


def run_bench(args: argparse.Namespace) -> int:
    """Run, print, optionally save; returns 0 (1: the benchmark package is not installed)."""
    if importlib.util.find_spec(BENCH_PACKAGE) is None:
        sys.stderr.write(
            f"allocsvc: error: `allocsvc bench` needs the package {BENCH_PACKAGE}, which is not "
            "installed here; it ships in the allocsvc wheel and in a source checkout "
            f"(benchmarks/{BENCH_PACKAGE}, installed with `pip install -e .`)\n"
        )
        return EXIT_MISSING
    from allocsvc_bench import report, table

    def say(message: str) -> None:
        sys.stderr.write(f"bench: {message}\n")
        sys.stderr.flush()

    info = report.machine()
    say(f"{info['nproc']} cores, {info['cpu']}; quick={bool(args.quick)}")
    rows = report.run_all(
        quick=bool(args.quick),
        service=not args.no_service,
        log=say,
        in_process=not args.service_only,
    )
    load = ", ".join(f"{v:.1f}" for v in os.getloadavg())
    sys.stdout.write(
        f"allocsvc bench{' --quick' if args.quick else ''} — {info['nproc']} cores, "
        f"{info['cpu']}, Python {info['python']}, numpy {info['numpy']}, numba {info['numba']}; "
        f"load average at start {info['load_average_at_start'][0]:.1f}, at end {load}\n\n"
    )
    sys.stdout.write(table.format_table(rows) + "\n")
    sys.stdout.flush()
    if args.json:
        report.write_json(args.json, rows, bool(args.quick))
    if args.plot:
        from allocsvc_bench.plot import plot_solver_times

        say("plot: solver times vs n")
        plot_solver_times(args.plot, quick=bool(args.quick))
    return EXIT_OK
