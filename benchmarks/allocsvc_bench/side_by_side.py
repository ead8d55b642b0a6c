"""This checkout against a git revision, in two worker processes fed the same cases in turns.

The baseline revision's files are exported (``git archive``) once into
``$HOME/.cache/allocsvc/baselines/<commit>`` and kept there, so numba's cache beside them keeps
the baseline's compiled kernels from one comparison to the next (a fresh export compiles them
all, minutes of CPU); each side runs in its own subprocess, so each imports its own code. Cases
go to the two workers in alternating order, round after round, so load hits both alike; each
case's figure is the median over rounds of a side's per-round figure.
"""

from __future__ import annotations

import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]

WORKER_PRELUDE = r"""
import json, sys, time
sys.path.insert(0, sys.argv[1])
try:  # the layout since the one solve path
    from allocsvc.codec.dispatch import handle_payload
    from allocsvc.codec.operations import OperationContext
    from allocsvc.kernels.requests import warm_up
except ImportError:  # earlier revisions
    from allocsvc.dispatch import handle_payload
    from allocsvc.operations import OperationContext
    from allocsvc.core.packed import warm_up
warm_up()  # as a service does at start: no case meets a kernel still loading
with open(sys.argv[2], encoding="utf-8") as handle:
    cases = json.load(handle)
repeat = int(sys.argv[3])


def median_solve_us(request, context):  # median time of one solve request [µs], warmed up
    payload = json.dumps(request).encode()
    for _ in range(max(5, repeat // 10)):
        handle_payload("solve", payload, context)
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        outcome = handle_payload("solve", payload, context)
        times.append(time.perf_counter() - start)
    assert outcome.ok and b'"optimal"' in outcome.body, outcome.body[:300]
    times.sort()
    return times[len(times) // 2] * 1e6
"""
"""What every worker starts with: `handle_payload`, `OperationContext`, `cases`, `repeat` and
`median_solve_us(request, context)`."""


BASELINES = Path.home() / ".cache" / "allocsvc" / "baselines"
"""Where baseline revisions are exported, one folder per commit, kept with their numba cache."""


def baseline_tree(revision: str) -> Path:
    """The files of `revision` (any name git resolves) in ``BASELINES/<commit>``, exported on
    first use: into a temporary folder renamed into place, so two comparisons started together
    never see half an export."""
    commit = subprocess.run(
        ["git", "rev-parse", "--verify", f"{revision}^{{commit}}"],
        cwd=REPO,
        check=True,
        capture_output=True,
        text=True,
    ).stdout.strip()
    tree = BASELINES / commit
    if tree.is_dir():
        return tree
    BASELINES.mkdir(parents=True, exist_ok=True)
    partial = Path(tempfile.mkdtemp(prefix=f"{commit}.", dir=BASELINES))
    try:
        archive = subprocess.run(
            ["git", "archive", "--format=tar", commit], cwd=REPO, check=True, capture_output=True
        )
        subprocess.run(["tar", "-x", "-C", str(partial)], input=archive.stdout, check=True)
        os.rename(partial, tree)
    except OSError:
        if not tree.is_dir():  # not another comparison's export landing first
            raise
    finally:
        shutil.rmtree(partial, ignore_errors=True)
    return tree


def compare(
    worker: str, cases: dict[str, object], baseline: str, repeat: int, rounds: int
) -> dict[str, tuple[float, float]]:
    """Run `worker` (a script after `WORKER_PRELUDE` that answers each case name read from stdin
    with one JSON number) on both sides; {case: (this checkout, baseline)}."""
    tree = baseline_tree(baseline)
    with tempfile.TemporaryDirectory() as directory:
        cases_file = Path(directory) / "cases.json"
        cases_file.write_text(json.dumps(cases), encoding="utf-8")
        workers = {
            side: subprocess.Popen(
                [
                    sys.executable,
                    "-c",
                    WORKER_PRELUDE + worker,
                    str(root),
                    str(cases_file),
                    str(repeat),
                ],
                stdin=subprocess.PIPE,
                stdout=subprocess.PIPE,
                text=True,
            )
            for side, root in (("this", REPO), ("baseline", tree))
        }
        figures: dict[tuple[str, str], list[float]] = {}
        for round_index in range(rounds):
            for name in cases:
                order = ("this", "baseline") if round_index % 2 else ("baseline", "this")
                for side in order:
                    process = workers[side]
                    assert process.stdin is not None and process.stdout is not None
                    process.stdin.write(name + "\n")
                    process.stdin.flush()
                    figures.setdefault((name, side), []).append(float(process.stdout.readline()))
            print(f"round {round_index + 1}/{rounds} done", file=sys.stderr)
        for process in workers.values():
            assert process.stdin is not None
            process.stdin.close()
            process.wait()
    return {
        name: (
            statistics.median(figures[(name, "this")]),
            statistics.median(figures[(name, "baseline")]),
        )
        for name in cases
    }


def print_table(rows: dict[str, tuple[float, float]], unit: str, names: Sequence[str]) -> None:
    """One line per case: this checkout, the baseline and their ratio."""
    width = max(len(name) for name in names)
    this_unit, base_unit = f"this [{unit}]", f"baseline [{unit}]"
    print(f"{'case':<{width}} {this_unit:>14} {base_unit:>18} {'ratio':>7}")
    for name in names:
        this, base = rows[name]
        print(f"{name:<{width}} {this:>14.1f} {base:>18.1f} {this / base:>7.2f}")
