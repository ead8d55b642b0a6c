"""The registry names every installed backend without importing the heavy libraries behind
them (qpsolvers, scipy, proxsuite), and its table finds exactly the solvers qpsolvers finds.

Checked in a fresh interpreter: this test process has imported them all already.
"""

from __future__ import annotations

import json
import subprocess
import sys
from typing import Any

import pytest

HEAVY = ("qpsolvers", "scipy", "proxsuite", "cvxpy", "jinja2", "highspy", "osqp", "scs")

_PROBE = """
import json, sys
import numpy as np
import allocsvc.solvers as solvers
from allocsvc.solvers import qpsolvers_
imported = [name for name in {heavy!r} if name in sys.modules]
table = qpsolvers_.available()
program = solvers.QuadraticProgram(
    P=np.eye(2), q=np.zeros(2), A=np.array([[1.0, 1.0]]), b=np.array([2.0])
)
proxqp = solvers.SOLVERS["proxqp"].solve(program)
import qpsolvers
print(json.dumps({{
    "imported": imported,
    "table": sorted(table),
    "qpsolvers": sorted(qpsolvers.available_solvers),
    "registered": solvers.available_solvers(),
    "proxqp": [proxqp.found, None if proxqp.x is None else proxqp.x.tolist()],
    "proxsuite_after_solve": "proxsuite" in sys.modules,
}}))
"""


@pytest.fixture(scope="module")
def probe() -> dict[str, Any]:
    """What a fresh interpreter imported, found and solved (one process for the module)."""
    done = subprocess.run(
        [sys.executable, "-c", _PROBE.format(heavy=HEAVY)],
        capture_output=True,
        text=True,
        timeout=120,
        check=True,
    )
    found: dict[str, Any] = json.loads(done.stdout)
    return found


def test_the_registry_imports_none_of_the_heavy_libraries_and_finds_what_qpsolvers_finds(
    probe: dict[str, Any],
) -> None:
    assert probe["imported"] == []
    assert probe["table"] == probe["qpsolvers"]  # the table, not the direct backends' names
    assert "osqp" in probe["qpsolvers"]  # the comparison covers the routes installed here
    assert {"proxqp", "cvxpy", "clarabel_socp", "daqp", "osqp"} <= set(probe["registered"])


def test_proxqp_is_imported_on_its_first_solve_and_solves(probe: dict[str, Any]) -> None:
    """min ½‖x‖² s.t. x₀ + x₁ = 2 through the direct ProxQP backend: x = (1, 1)."""
    found, x = probe["proxqp"]
    assert found is True and probe["proxsuite_after_solve"] is True
    assert x == pytest.approx([1.0, 1.0], abs=1e-8)


def test_a_backend_whose_module_does_not_import_reports_it_and_never_raises() -> None:
    """`ImportedOnFirstSolve` on a module that is not there: ``found=False``, the reason as its
    status, and the same again at the next solve (it is tried each time, never cached)."""
    import numpy as np

    from allocsvc.solvers import QuadraticProgram
    from allocsvc.solvers.backend import ImportedOnFirstSolve

    program = QuadraticProgram(P=np.eye(1), q=np.zeros(1))
    backend = ImportedOnFirstSolve("absent", False, "allocsvc.solvers.no_such_backend", "X")
    for _ in range(2):
        solution = backend.solve(program)
        assert (solution.found, solution.x, solution.status) == (
            False,
            None,
            "raised ModuleNotFoundError",
        )
