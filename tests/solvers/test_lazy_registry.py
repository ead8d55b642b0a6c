"""The registry names every installed backend without importing the heavy libraries behind
them (qpsolvers, scipy, proxsuite), and names exactly the solvers qpsolvers itself finds.

Checked in a fresh interpreter: this test process has imported them all already.
"""

from __future__ import annotations

import json
import subprocess
import sys

from allocsvc.solvers import qpsolvers_

HEAVY = ("qpsolvers", "scipy", "proxsuite", "cvxpy", "jinja2", "highspy", "osqp", "scs")

_PROBE = """
import json, sys
import allocsvc.solvers as solvers
imported = [name for name in {heavy!r} if name in sys.modules]
import qpsolvers
print(json.dumps({{"imported": imported, "registered": solvers.available_solvers(),
                   "qpsolvers": sorted(qpsolvers.available_solvers)}}))
"""


def _probe() -> dict[str, list[str]]:
    done = subprocess.run(
        [sys.executable, "-c", _PROBE.format(heavy=HEAVY)],
        capture_output=True,
        text=True,
        timeout=120,
        check=True,
    )
    probe: dict[str, list[str]] = json.loads(done.stdout)
    return probe


def test_the_registry_imports_none_of_the_heavy_libraries_and_finds_what_qpsolvers_finds() -> None:
    probe = _probe()
    assert probe["imported"] == []
    found_through_qpsolvers = sorted(set(probe["registered"]) & set(qpsolvers_.SOLVER_MODULES))
    assert found_through_qpsolvers == probe["qpsolvers"]
    assert "osqp" in probe["qpsolvers"]  # the comparison covers at least one qpsolvers route
    assert {"proxqp", "cvxpy", "clarabel_socp", "daqp"} <= set(probe["registered"])
