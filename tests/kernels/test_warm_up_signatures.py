"""The request kernel's warm-up compiles the signatures that real solve requests call.

numba compiles one machine-code version per argument-type signature, and a read-only array is
another type than a writable one. An entry warmed on arrays of other flags or dtypes than a
request passes is compiled (or loaded from numba's cache) again inside the first request of
every process that runs it: the stall the warm-up exists to take off the request path. These
tests answer real requests — plain, friction, bounds slack and binding, cross-checked or not,
lone and gathered — after the warm-up, and check that no compiled entry of any kernel set
gained a signature. (The robot entries: tests/robots/test_robot_kernel_warm_up.py.)
"""

from __future__ import annotations

import copy
import json
from pathlib import Path
from typing import Any

import pytest

from allocsvc.allocation.limits import row_program
from allocsvc.codec.dispatch import handle_payload
from allocsvc.codec.lone import handle_lone_payloads
from allocsvc.codec.operations import OperationContext
from allocsvc.kernels import batched, limit_rows, programs, requests, robot_kernels
from allocsvc.solvers import available_solvers, daqp_native

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
KERNEL_SETS = {
    "programs": programs,
    "limit_rows": limit_rows,
    "daqp_native": daqp_native,
    "row_program": row_program,
    "robot_kernels": robot_kernels,
}


def _signatures() -> dict[str, tuple[Any, ...]]:
    found = {
        f"{name}.{entry}": tuple(function.signatures)
        for name, module in KERNEL_SETS.items()
        for entry, function in module._kernels.compiled.items()  # type: ignore[attr-defined]
    }
    found["requests.solve_requests"] = tuple(requests._compiled.signatures)  # type: ignore[union-attr]
    return found


def _requests() -> list[dict[str, Any]]:
    box = json.loads((EXAMPLES / "box.json").read_text())
    friction = json.loads((EXAMPLES / "friction_grasp.json").read_text())
    heavy = json.loads((EXAMPLES / "friction_grasp_heavy.json").read_text())
    found = [box, friction, heavy]
    for force_max in (5.0, 500.0):  # a bound the closed form breaks, one it keeps
        bounded = copy.deepcopy(box)
        bounded["arms"][0]["limits"] = {"force_max": [force_max] * 3}
        found.append(bounded)
    return found


@pytest.mark.skipif(not batched.HAVE_NUMBA, reason="numba is off or missing: nothing compiles")
def test_solve_requests_add_no_signature_to_the_warm_up_s() -> None:
    requests.warm_up()
    assert requests._compiled is not None, "the request kernel did not compile"
    warmed = _signatures()
    for request in _requests():
        for cross_check in (False, True):
            item = copy.deepcopy(request)
            item.setdefault("options", {})["cross_check"] = cross_check
            payload = json.dumps(item).encode()
            for context in (OperationContext(), OperationContext(cross_check_single=True)):
                assert handle_payload("solve", payload, context).ok
            for outcome in handle_lone_payloads("solve", [payload] * 3, OperationContext()):
                assert outcome.ok, outcome.body
    for solver in available_solvers():  # each backend's answer certified (read-only or not)
        for request in _requests()[-2:]:
            item = copy.deepcopy(request)
            item["options"] = {"method": "qp", "solver": solver, "cross_check": False}
            assert handle_payload("solve", json.dumps(item).encode(), OperationContext()).ok
    after = _signatures()
    added = {name: len(after[name]) - len(warmed.get(name, ())) for name in after}
    assert after == warmed, {name: count for name, count in added.items() if count}
