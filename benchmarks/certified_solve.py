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

The baseline is exported once and kept (`allocsvc_bench.side_by_side`).
"""

from __future__ import annotations

import argparse
import json
from typing import Any

from allocsvc_bench.side_by_side import REPO, compare, print_table

WORKER = r"""
context = OperationContext(single=True, cross_check_single=True)
for line in sys.stdin:
    print(json.dumps(median_solve_us(cases[line.strip()], context)), flush=True)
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
    print_table(compare(WORKER, cases, baseline, repeat, rounds), "µs", list(cases))


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", default="8c82a6e", help="git revision to compare with")
    parser.add_argument("--repeat", type=int, default=300)
    parser.add_argument("--rounds", type=int, default=5)
    arguments = parser.parse_args()
    main(arguments.baseline, arguments.repeat, arguments.rounds)
