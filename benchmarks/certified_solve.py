"""What scaling and certifying every solver answer costs: this checkout against a git revision.

Per request, in-process through `handle_payload` (decode, solve, encode), the same requests
for both sides, run in alternating rounds in two subprocesses (one per side, so each imports its
own code); the figure is the median over rounds of each side's median time, and the ratio.

Requests (n = 2):

- ``lift+check``: examples/box.json, a lone request cross-checked by the equality QP (DAQP);
- ``box``: two arms at the CoM with a binding force bound (a QP, DAQP, no cross-check);
- ``cone``: examples/friction_grasp.json (exact cone, Clarabel, no cross-check);
- ``cone+check``: the same, cross-checked (by cvxpy, the only other cone solver).

    python benchmarks/certified_solve.py [--baseline REV] [--repeat 300] [--rounds 5]

The baseline is checked out with ``git worktree`` into a temporary directory and removed after.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[1]

WORKER = r"""
import json, sys, time
sys.path.insert(0, sys.argv[1])
from allocsvc.codec.dispatch import handle_payload
from allocsvc.codec.operations import OperationContext
context = OperationContext(single=True, cross_check_single=True)
requests = json.loads(sys.argv[2])
repeat = int(sys.argv[3])
for line in sys.stdin:
    name = line.strip()
    payload = json.dumps(requests[name]).encode()
    for _ in range(max(5, repeat // 10)):
        handle_payload("solve", payload, context)
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        outcome = handle_payload("solve", payload, context)
        times.append(time.perf_counter() - start)
    assert outcome.ok and b'"optimal"' in outcome.body, outcome.body[:300]
    times.sort()
    print(json.dumps(times[len(times) // 2]), flush=True)
"""


def requests() -> dict[str, Any]:
    """The benchmark's requests, built from the shipped examples."""
    examples = REPO / "examples"
    box = json.loads((examples / "box.json").read_text(encoding="utf-8"))
    cone = json.loads((examples / "friction_grasp.json").read_text(encoding="utf-8"))
    bound = json.loads(json.dumps(box))
    bound["load"]["com"] = [0.0, 0.0, 0.0]
    for arm in bound["arms"]:
        arm["grapple"] = {"position": [0.0, 0.0, 0.0]}
        arm["limits"] = {"force_max": [1e3, 1e3, 70.0], "frame": "task"}
    unchecked = {"cross_check": False}
    return {
        "lift+check": {**box, "options": {"cross_check": True}},
        "box": {**bound, "options": unchecked},
        "cone": {**cone, "options": unchecked},
        "cone+check": {**cone, "options": {"cross_check": True}},
    }


def main(baseline: str, repeat: int, rounds: int) -> None:
    """Print one row per request: this checkout, the baseline, and the ratio."""
    cases = requests()
    with tempfile.TemporaryDirectory() as directory:
        tree = Path(directory) / "baseline"
        subprocess.run(
            ["git", "worktree", "add", "--detach", str(tree), baseline],
            cwd=REPO,
            check=True,
            capture_output=True,
        )
        try:
            workers = {
                side: subprocess.Popen(
                    [sys.executable, "-c", WORKER, str(root), json.dumps(cases), str(repeat)],
                    stdin=subprocess.PIPE,
                    stdout=subprocess.PIPE,
                    text=True,
                )
                for side, root in (("this", REPO), ("baseline", tree))
            }
            medians: dict[tuple[str, str], list[float]] = {}
            for round_index in range(rounds):
                for name in cases:
                    order = ("this", "baseline") if round_index % 2 else ("baseline", "this")
                    for side in order:
                        worker = workers[side]
                        assert worker.stdin is not None and worker.stdout is not None
                        worker.stdin.write(name + "\n")
                        worker.stdin.flush()
                        medians.setdefault((name, side), []).append(float(worker.stdout.readline()))
                print(f"round {round_index + 1}/{rounds} done", file=sys.stderr)
            for worker in workers.values():
                assert worker.stdin is not None
                worker.stdin.close()
                worker.wait()
        finally:
            subprocess.run(
                ["git", "worktree", "remove", "--force", str(tree)], cwd=REPO, check=False
            )
    print(f"{'request':<12} {'this [µs]':>10} {'baseline [µs]':>14} {'ratio':>7}")
    for name in cases:
        this = statistics.median(medians[(name, "this")]) * 1e6
        base = statistics.median(medians[(name, "baseline")]) * 1e6
        print(f"{name:<12} {this:>10.1f} {base:>14.1f} {this / base:>7.2f}")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", default="8c82a6e", help="git revision to compare with")
    parser.add_argument("--repeat", type=int, default=300)
    parser.add_argument("--rounds", type=int, default=5)
    arguments = parser.parse_args()
    main(arguments.baseline, arguments.repeat, arguments.rounds)
