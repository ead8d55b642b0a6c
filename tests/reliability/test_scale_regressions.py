"""Regression tests: wrong numbers that were once presented as ``optimal``, and extremes that
once gave ``null`` or ``internal``. Each case is the reproducer as a user met it, through every
way in: a lone request (cross-check on, as the service answers), ``cross_check: false``, a
batch, and the real command line.

The expected numbers are worked out by hand from the geometry (see each test), not taken from
the code under test.
"""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path
from typing import Any

import pytest

from allocsvc.codec.dispatch import handle_payload
from allocsvc.codec.operations import OperationContext

from ..cli_runner import run_cli

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
SERVICE = OperationContext(single=True, cross_check_single=True)
BATCH = OperationContext(single=False)

# examples/friction_grasp.json: 10 kg, 1 m/s² up, two arms squeezing through the exact cone
# μ = 0.6. Each arm lifts half of m (a − g)·ẑ = 10 · 10.81 / 2 = 54.05 N; friction carries it
# only with f_n = 54.05 / 0.6 = 90.0833 N. Arm "left" sits at +x and pushes towards −x.
LIFT_PER_ARM = 54.05
SQUEEZE_PER_ARM = LIFT_PER_ARM / 0.6


def example(name: str) -> dict[str, Any]:
    return json.loads((EXAMPLES / name).read_text(encoding="utf-8"))


def solve(request: Any, context: OperationContext = SERVICE) -> tuple[bool, Any]:
    outcome = handle_payload("solve", json.dumps(request).encode(), context)
    return outcome.ok, json.loads(outcome.body)


def with_weight(request: dict[str, Any], weight: float) -> dict[str, Any]:
    request = copy.deepcopy(request)
    for arm in request["arms"]:
        arm["cost"] = {"weight": weight}
    return request


def every_way(request: dict[str, Any]) -> list[dict[str, Any]]:
    """The reply to `request` as a lone request, with cross_check false, in a batch, by the CLI."""
    replies = []
    ok, reply = solve(request)
    assert ok, reply
    replies.append(reply)
    unchecked = copy.deepcopy(request)
    unchecked["options"] = {**unchecked.get("options", {}), "cross_check": False}
    ok, reply = solve(unchecked)
    assert ok, reply
    replies.append(reply)
    ok, batch = solve([request, unchecked], BATCH)
    assert ok, batch
    replies.extend(batch)
    done = run_cli("solve", "-", stdin=json.dumps(request).encode())
    assert done.returncode == 0, done.stderr
    assert done.stderr == b""
    replies.append(json.loads(done.stdout))
    return replies


def assert_squeezes(reply: dict[str, Any], lift: float, squeeze: float, rel: float) -> None:
    assert reply["status"] == "optimal", reply
    left, right = (arm["force"] for arm in reply["arms"])
    assert left == pytest.approx([-squeeze, 0.0, lift], rel=rel, abs=rel * squeeze)
    assert right == pytest.approx([squeeze, 0.0, lift], rel=rel, abs=rel * squeeze)
    assert [a["limits"] for a in reply["active_limits"]] == [["friction_cone"]] * 2
    if "cross_check" in reply:
        assert reply["cross_check"]["agrees"], reply["cross_check"]


@pytest.mark.parametrize("weight", [1e8, 1e-12])
def test_exact_cone_under_a_uniform_cost_weight(weight: float) -> None:
    """Once: left force [-103.8, 0, 54.05] at weight 1e8 (+24 % cost), 1 % off at 1e-12."""
    request = with_weight(example("friction_grasp.json"), weight)
    expected_cost = 2 * weight * (SQUEEZE_PER_ARM**2 + LIFT_PER_ARM**2)
    for reply in every_way(request):
        assert_squeezes(reply, LIFT_PER_ARM, SQUEEZE_PER_ARM, rel=1e-8)
        assert reply["cost"] == pytest.approx(expected_cost, rel=1e-8)


@pytest.mark.parametrize("mass", [1e5, 1e6])
def test_exact_cone_under_a_heavy_load(mass: float) -> None:
    """Once: left [-1204672, 0, 540531] at 1e5 kg (+58 % cost), +130 % at 1e6 kg."""
    request = example("friction_grasp.json")
    request["load"]["mass"] = mass
    for arm in request["arms"]:
        arm["limits"]["friction"]["normal_max"] = None
    lift = mass * (1.0 + 9.81) / 2
    for reply in every_way(request):
        assert_squeezes(reply, lift, lift / 0.6, rel=1e-8)


def test_a_cost_that_overflows_is_an_error_not_null() -> None:
    """Once: a 10 kg load at 1e154 m/s² gave "cost": null with status optimal, exit 0."""
    request = example("box.json")
    request["load"]["mass"] = 10.0
    request["load"]["acceleration"] = {"linear": [1e154, 0.0, 0.0]}
    for context in (SERVICE, BATCH):
        ok, body = solve(request, context)
        assert not ok
        assert body["error"]["code"] == "invalid_request"
        assert body["error"]["path"] == "/load"
        assert "overflows" in body["error"]["message"]
    given_h = example("box.json")
    given_h["load"].pop("acceleration")
    given_h["required_wrench"] = {"force": [1e155, 0.0, 0.0], "torque": [0.0, 0.0, 0.0]}
    ok, body = solve(given_h)
    assert not ok and body["error"]["path"] == "/required_wrench"
    done = run_cli("solve", "-", stdin=json.dumps(request).encode())
    assert done.returncode == 1
    assert b"Traceback" not in done.stderr
    assert json.loads(done.stderr)["error"]["code"] == "invalid_request"


def test_a_plan_whose_cost_overflows_is_an_error() -> None:
    """Once: plan with a 1e300 kg load gave cost null on every sample (plan.reply wants numbers)."""
    request = example("carry_and_turn.json")
    request["load"]["mass"] = 1e300
    outcome = handle_payload("plan", json.dumps(request).encode(), SERVICE)
    body = json.loads(outcome.body)
    assert not outcome.ok
    assert body["error"] == {
        "code": "invalid_request",
        "message": body["error"]["message"],
        "path": "/load",
    }


@pytest.mark.parametrize("limits", [False, True])
def test_lever_arms_out_of_range_are_invalid_request(limits: bool) -> None:
    """Once: grapples at ±1e160 m raised LinAlgError in eigvalsh: code internal, a traceback."""
    request = example("friction_grasp.json" if limits else "box.json")
    request["arms"][0]["grapple"]["position"] = [1e160, 0.0, 0.0]
    request["arms"][1]["grapple"]["position"] = [-1e160, 0.0, 0.0]
    ok, body = solve(request)
    assert not ok
    assert body["error"]["code"] == "invalid_request"
    assert body["error"]["path"] == "/arms"
    done = run_cli("solve", "-", stdin=json.dumps(request).encode())
    assert done.returncode == 1
    assert b"Traceback" not in done.stderr
    assert json.loads(done.stderr)["error"]["path"] == "/arms"


def test_plan_with_lever_arms_out_of_range() -> None:
    request = example("carry_and_turn.json")
    request["arms"][0]["grapple"] = {"position": [1e160, 0.0, 0.0]}
    outcome = handle_payload("plan", json.dumps(request).encode(), SERVICE)
    assert not outcome.ok
    assert json.loads(outcome.body)["error"]["path"] == "/arms"


def test_no_false_cross_check_failure_at_cost_weight_1e12() -> None:
    """Once: the 2-arm lift at weight 1e12 (φ exactly 49.05 N per arm) was cross_check_failed
    with max_abs_diff null (DAQP found nothing in the unscaled program)."""
    request = with_weight(example("box.json"), 1e12)
    request["load"].update({"mass": 10.0, "com": [0.0, 0.0, 0.0]})
    request["load"].pop("acceleration")
    ok, reply = solve(request)
    assert ok
    assert reply["status"] == "optimal"
    assert reply["cross_check"]["agrees"] and reply["cross_check"]["max_abs_diff"] is not None
    for arm in reply["arms"]:
        assert arm["force"] == pytest.approx([0.0, 0.0, 49.05], abs=1e-12)


def test_no_false_cross_check_failure_on_the_pyramid_at_weight_1e8() -> None:
    """Once: the pyramid grasp at weight 1e8 was cross_check_failed (quadprog, null)."""
    request = with_weight(example("friction_grasp.json"), 1e8)
    for arm in request["arms"]:
        arm["limits"]["friction"]["model"] = "pyramid"
    ok, reply = solve(request)
    assert ok
    assert reply["status"] == "optimal"
    assert reply["cross_check"]["solver"] == "quadprog" and reply["cross_check"]["agrees"]
    # The inscribed 4-facet pyramid gives μ cos 45° along a facet normal (grapple x here).
    squeeze = LIFT_PER_ARM / (0.6 * math.cos(math.pi / 4))
    assert reply["arms"][0]["force"] == pytest.approx([-squeeze, 0.0, LIFT_PER_ARM], rel=1e-9)


@pytest.mark.parametrize("normal_min", [1e-6, 1.0, 1e6])
def test_a_squeeze_set_by_normal_min_alone(normal_min: float) -> None:
    """h = 0: the closed form is 0 and gives no size, only normal_min does. The cheapest answer
    presses each contact with exactly normal_min (once: 5.5e-6 N for 1e-6, 1008993 N for 1e6,
    the solver having been handed a program in the wrong units)."""
    request = example("friction_grasp.json")
    request["load"] = {}
    request["required_wrench"] = {"force": [0.0, 0.0, 0.0], "torque": [0.0, 0.0, 0.0]}
    for arm in request["arms"]:
        arm["limits"]["friction"].update({"normal_min": normal_min, "normal_max": None})
    ok, reply = solve(request)
    assert ok, reply
    assert reply["status"] == "optimal", reply.get("cross_check")
    left, right = (arm["force"] for arm in reply["arms"])
    assert left == pytest.approx([-normal_min, 0.0, 0.0], rel=1e-8, abs=1e-8 * normal_min)
    assert right == pytest.approx([normal_min, 0.0, 0.0], rel=1e-8, abs=1e-8 * normal_min)
