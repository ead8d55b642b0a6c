"""Which limits a solve reply names as active, on the closed form's fast path and on the rows
route, through the codec as a client's request goes.

The scene: two arms hold a 10 kg load from opposite sides and squeeze it with a commanded
internal wrench of 100 N along each grapple's z axis (the contact normal), so each arm's closed
form pushes 100 N along its normal and lifts half the weight, 49.05 N, tangentially. The
oracle is that geometry: the friction ratio ‖f_t‖/f_n of the closed form, and bounds chosen to
hold one arm's lift at exactly 40 N.
"""

from __future__ import annotations

import copy
import json
import threading
from typing import Any

import numpy as np
import pytest

from allocsvc.allocation.limits import allocate_with_limits
from allocsvc.codec.dispatch import handle_payload
from allocsvc.codec.geometry import decode_geometry
from allocsvc.codec.operations import OperationContext
from allocsvc.codec.solve import problem_of

from .test_limits_codec import REQUEST

SQUEEZE_N = 100.0
WEIGHT_N = 10.0 * 9.81


def solve(request: dict[str, Any]) -> dict[str, Any]:
    outcome = handle_payload("solve", json.dumps(request).encode(), OperationContext())
    assert outcome.ok, outcome.body
    reply: dict[str, Any] = json.loads(outcome.body)
    return reply


def squeezed() -> tuple[dict[str, Any], list[np.ndarray]]:
    """The squeezing request without limits, and each grapple's rotation to task axes."""
    request = copy.deepcopy(REQUEST)
    for arm in request["arms"]:
        arm.pop("limits")
    rotations = [
        t.rotation for t in decode_geometry(request, need_dynamics=True).transforms_grapple_to_task
    ]
    request["internal_wrench"] = [
        *(SQUEEZE_N * rotations[0][:, 2]), 0.0, 0.0, 0.0,
        *(SQUEEZE_N * rotations[1][:, 2]), 0.0, 0.0, 0.0,
    ]  # fmt: skip
    return request, rotations


def test_a_friction_cone_the_closed_form_touches_is_named_active_on_the_fast_path() -> None:
    """μ of the left contact set to the closed form's own ‖f_t‖/f_n: the cone holds with no
    margin, so the closed form is the answer and the cone is active; the right contact's
    pyramid with twice that μ holds with margin and is not."""
    request, rotations = squeezed()
    free = solve(request)
    assert free["method"] == "closed_form"
    in_grapple = [r.T @ np.array(a["force"]) for r, a in zip(rotations, free["arms"], strict=True)]
    for force in in_grapple:
        assert force[2] == pytest.approx(SQUEEZE_N, rel=1e-12)
        assert np.hypot(force[0], force[1]) == pytest.approx(WEIGHT_N / 2, rel=1e-12)
    ratio = [float(np.hypot(f[0], f[1]) / f[2]) for f in in_grapple]
    request["arms"][0]["limits"] = {"friction": {"mu": ratio[0]}}
    request["arms"][1]["limits"] = {"friction": {"mu": 2.0 * ratio[1], "model": "pyramid"}}
    reply = solve(request)
    assert (reply["status"], reply["method"]) == ("optimal", "closed_form")
    assert reply["active_limits"] == [
        {"name": "left", "limits": ["friction_cone"]},
        {"name": "right", "limits": []},
    ]
    assert [a["force"] for a in reply["arms"]] == [a["force"] for a in free["arms"]]


def held_at_forty(request: dict[str, Any]) -> dict[str, Any]:
    """The left arm's lift (task z) bounded from both sides at 40 N, the right's below 80 N."""
    limited = copy.deepcopy(request)
    limited["arms"][0]["limits"] = {
        "frame": "task", "force_min": [None, None, 40.0], "force_max": [None, None, 40.0],
    }  # fmt: skip
    limited["arms"][1]["limits"] = {"frame": "task", "force_max": [None, None, 80.0]}
    return limited


def assert_held_at_forty(reply: dict[str, Any]) -> None:
    assert (reply["status"], reply["method"]) == ("optimal", "daqp")
    left, right = (np.array(a["force"]) for a in reply["arms"])
    assert left[2] == pytest.approx(40.0, abs=1e-9)
    assert right[2] == pytest.approx(WEIGHT_N - 40.0, rel=1e-12)
    np.testing.assert_allclose(left[:2] + right[:2], 0.0, atol=1e-9)
    assert reply["active_limits"] == [
        {"name": "left", "limits": ["force_max.z", "force_min.z"]},
        {"name": "right", "limits": []},
    ]


def test_every_active_row_of_a_binding_box_is_named() -> None:
    """The closed form lifts 49.05 N with each arm; the left arm may lift exactly 40 N: the
    solver's answer lifts 40 N with the left arm and the rest with the right, and both sides
    of the left arm's bound are active."""
    request, _ = squeezed()
    assert_held_at_forty(solve(held_at_forty(request)))


def test_a_binding_box_solved_in_a_fresh_thread_gets_the_same_reply() -> None:
    """Each service thread keeps its own solver workspace: a thread that has never solved
    answers exactly as one that has."""
    request, _ = squeezed()
    limited = held_at_forty(request)
    here = solve(limited)
    there: dict[str, Any] = {}
    thread = threading.Thread(target=lambda: there.update(reply=solve(limited)))
    thread.start()
    thread.join()
    assert there["reply"] == here
    assert_held_at_forty(there["reply"])


@pytest.mark.parametrize("weight", [0.2, 1.0, 3.0])
def test_the_rows_route_gives_the_library_s_answer_to_the_bit(weight: float) -> None:
    """The codec solves a binding box from its packed rows; `allocate_with_limits` solves the
    same problem as an `AllocationProblem`: the same program, solver and certificate, so the
    same wrenches to the last bit, at costs below and above 1 (P = 2C sets the variable scale)."""
    request, _ = squeezed()
    limited = held_at_forty(request)
    for arm in limited["arms"]:
        arm["cost"] = {"weight": weight}
    reply = solve(limited)
    problem, _ = problem_of(limited)
    allocation = allocate_with_limits(problem)
    assert (allocation.status, allocation.method) == ("optimal", reply["method"])
    wire = np.array([[*arm["force"], *arm["torque"]] for arm in reply["arms"]])
    assert allocation.wrenches is not None
    assert wire.tobytes() == np.asarray(allocation.wrenches, dtype=float).tobytes()


EVERY_LIMIT = [
    *(f"{kind}_{side}.{axis}" for kind in ("force", "torque") for axis in "xyz"
      for side in ("max", "min")),
    "normal_min", "normal_max", "torsion", "friction_cone", "force_norm_max", "torque_norm_max",
]  # fmt: skip


def test_every_limit_of_fully_packed_arms_is_named_active_on_the_fast_path() -> None:
    """Each arm with every limit an arm can have (both component bounds of each axis, both
    normal bounds, torsion, the exact cone and both norms), all touching the closed form: it
    is the answer, and every row and cone of both arms is active — more active limits than the
    arms have rows."""
    request, rotations = squeezed()
    request["internal_wrench"][5] = 5.0  # and a torque pair about task z: no net wrench
    request["internal_wrench"][11] = -5.0
    free = solve(request)
    assert free["method"] == "closed_form"
    for arm, (rotation, answer) in enumerate(zip(rotations, free["arms"], strict=True)):
        force, torque = answer["force"], answer["torque"]
        in_grapple = rotation.T @ np.array(force)
        request["arms"][arm]["limits"] = {
            "frame": "task",
            "force_min": force, "force_max": force, "torque_min": torque, "torque_max": torque,
            "force_norm_max": float(np.linalg.norm(force)),
            "torque_norm_max": float(np.linalg.norm(torque)),
            "friction": {
                "mu": float(np.hypot(in_grapple[0], in_grapple[1]) / in_grapple[2]),
                "normal_min": float(in_grapple[2]), "normal_max": float(in_grapple[2]),
                "torsion_mu": 0.0,
            },
        }  # fmt: skip
    reply = solve(request)
    assert (reply["status"], reply["method"]) == ("optimal", "closed_form")
    assert reply["active_limits"] == [
        {"name": "left", "limits": EVERY_LIMIT},
        {"name": "right", "limits": EVERY_LIMIT},
    ]
