"""``options.deadline_ms`` in motion and plan, as in solve: refused or cut with solver_failed at
/options/deadline_ms, never a late answer; an item past its budget fails alone in a batch."""

from __future__ import annotations

import copy
import json
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest

from allocsvc.codec.dispatch import handle_payload
from allocsvc.codec.motion import decode_plan
from allocsvc.codec.operations import OperationContext
from allocsvc.codec.robot_motion import joint_paths
from allocsvc.errors import SolverFailed
from allocsvc.motion.plan import plan_trajectory
from allocsvc.solvers import SOLVERS, QPSolution, QuadraticProgram

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def _carry() -> dict[str, Any]:
    """The worked example's plan (two UR5s, IK and effort limits), at 10 samples per second."""
    request = json.loads((EXAMPLES / "two_ur5_carry.json").read_text())
    request["trajectory"]["rate"] = 10.0
    return request


def _motion() -> dict[str, Any]:
    request = _carry()
    return {"trajectory": request["trajectory"], "arms": request["arms"]}


def _with_deadline(request: dict[str, Any], budget_ms: float | None) -> dict[str, Any]:
    late = copy.deepcopy(request)
    late.setdefault("options", {})["deadline_ms"] = budget_ms
    return late


@pytest.mark.parametrize(("operation", "request_of"), [("plan", _carry), ("motion", _motion)])
def test_a_budget_too_small_is_solver_failed_and_a_generous_one_changes_nothing(
    operation: str, request_of: Any
) -> None:
    request = request_of()
    plain = handle_payload(operation, json.dumps(request).encode(), OperationContext())
    generous = _with_deadline(request, 600_000.0)
    relaxed = handle_payload(operation, json.dumps(generous).encode(), OperationContext())
    assert plain.ok and relaxed.ok
    assert json.loads(relaxed.body) == json.loads(plain.body)
    none = _with_deadline(request, None)
    assert json.loads(
        handle_payload(operation, json.dumps(none).encode(), OperationContext()).body
    ) == json.loads(plain.body)

    late = _with_deadline(request, 1e-3)
    outcome = handle_payload(operation, json.dumps(late).encode(), OperationContext())
    assert not outcome.ok
    error = json.loads(outcome.body)["error"]
    assert (error["code"], error["path"]) == ("solver_failed", "/options/deadline_ms")
    # Checked from the receipt on, before any sample (not only once the work is done).
    assert f"deadline of 0.001 ms exceeded before the {operation} (" in error["message"]


def test_a_late_plan_fails_alone_in_its_batch() -> None:
    request = _carry()
    batch = [_with_deadline(request, 1e-3), _with_deadline(request, 600_000.0), request]
    outcome = handle_payload("plan", json.dumps(batch).encode(), OperationContext())
    replies = json.loads(outcome.body)
    assert replies[0]["error"]["code"] == "solver_failed"
    assert replies[0]["error"]["path"] == "/options/deadline_ms"
    assert replies[1]["status"] == replies[2]["status"] == "optimal"


def test_a_plan_is_checked_after_each_robot_s_ik_and_after_every_sample() -> None:
    """The stages a plan reports to its deadline check, in order; a check that raises at a
    sample stops the plan there with its error."""
    request = decode_plan(_carry(), default_cross_check=False)
    hook = request.robot_limits
    assert hook is not None
    states = request.trajectory.states
    mounts = tuple(arm.mount for arm in request.arms)
    stages: list[str] = []
    hook.paths = joint_paths(hook.robots, mounts, states, stages.append)
    assert stages == ["in the inverse kinematics of arm 0", "in the inverse kinematics of arm 1"]

    stages.clear()
    k = len(states)

    def cut_at_sample_5(stage: str) -> None:
        stages.append(stage)
        if stage.startswith("at sample 5 "):
            raise SolverFailed(f"deadline exceeded {stage}", "/options/deadline_ms")

    with pytest.raises(SolverFailed, match="at sample 5 of"):
        plan_trajectory(
            request.body,
            request.arms,
            states,
            request.gravity_in_task,
            request.task_wrench_in_task,
            request.options,
            allocate_sample=hook.allocate,
            check_deadline=cut_at_sample_5,
        )
    assert stages == [f"at sample {index} of {k}" for index in range(6)]


def test_a_motion_that_overruns_while_its_reply_is_built_is_cut_not_answered_late() -> None:
    """Without robots no inverse kinematics checks the budget: a long motion passes the check
    before it starts and spends its time on the hands and their samples, and is still cut."""
    request = _motion()
    for arm in request["arms"]:
        del arm["robot"]
    request["trajectory"]["rate"] = 500.0  # 1501 samples: far more than the budget to encode
    warm = copy.deepcopy(request)
    warm["trajectory"]["rate"] = 2.0
    assert handle_payload("motion", json.dumps(warm).encode(), OperationContext()).ok  # schemas
    late = _with_deadline(request, 25.0)
    context = OperationContext().received(time.monotonic())
    outcome = handle_payload("motion", json.dumps(late).encode(), context)
    assert not outcome.ok, "a reply after its deadline"
    error = json.loads(outcome.body)["error"]
    assert (error["code"], error["path"]) == ("solver_failed", "/options/deadline_ms")
    assert "exceeded after the motion" in error["message"], error["message"]


@dataclass
class _FirstCallPauses:
    """DAQP under a name of its own, pausing before its first answer only (a sample that takes
    longer than the whole budget; every later sample is as fast as DAQP)."""

    pause_s: float
    name: str = "first_call_pauses"
    supports_cones: bool = False
    calls: int = 0

    def solve(self, program: QuadraticProgram) -> QPSolution:
        self.calls += 1
        if self.calls == 1:
            time.sleep(self.pause_s)
        return SOLVERS["daqp"].solve(program)


def test_a_plan_whose_budget_runs_out_at_its_first_sample_is_cut_there(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Through the plan operation: the budget is counted from the receipt, passes the check
    before the plan, runs out while sample 0 is solved, and the check after sample 0 cuts the
    plan (not only the check once the reply is built)."""
    slow = _FirstCallPauses(pause_s=0.8)
    monkeypatch.setitem(SOLVERS, slow.name, slow)
    request = _motion()
    for arm in request["arms"]:
        del arm["robot"]  # no inverse kinematics: the first check after the plan's is sample 0's
    request["load"] = _carry()["load"]
    request["options"] = {"method": "qp", "solver": slow.name, "deadline_ms": 400}
    samples = 31  # 3 s at 10 samples per second
    context = OperationContext().received(time.monotonic())
    outcome = handle_payload("plan", json.dumps(request).encode(), context)
    assert not outcome.ok, "a reply after its deadline"
    error = json.loads(outcome.body)["error"]
    assert (error["code"], error["path"]) == ("solver_failed", "/options/deadline_ms")
    message = error["message"]
    assert message.startswith(f"deadline of 400 ms exceeded at sample 0 of {samples} ("), message
    assert slow.calls == 1
