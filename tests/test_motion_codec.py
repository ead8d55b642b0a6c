"""motion and plan over the wire: plan = solve at the same state, schemas, errors, defaults.

Run in-process through the dispatcher the service and the CLI use.
"""

from __future__ import annotations

import copy
import json
from pathlib import Path
from typing import Any

import jsonschema
import jsonschema_rs
import numpy as np
import pytest
from referencing import Registry, Resource

from allocsvc.codec.dispatch import handle_payload
from allocsvc.codec.motion import MAX_SAMPLES
from allocsvc.codec.operations import OperationContext
from allocsvc.motion.plan import LoadBody, PlanArm, plan_trajectory
from allocsvc.motion.trajectory import Waypoint, WaypointTrajectory

from .core.motion_fixtures import random_mount, random_pose
from .vector_cases import load_cases

SCHEMAS_DIR = Path(__file__).resolve().parents[1] / "schemas"
SCHEMAS = {p.name: json.loads(p.read_text()) for p in SCHEMAS_DIR.glob("*.schema.json")}
REGISTRY: Registry = Registry().with_resources(
    (s["$id"], Resource.from_contents(s)) for s in SCHEMAS.values()
)
KEYS = ("motion", "plan")
CLI = OperationContext(single=True, cross_check_single=False)
SERVICE = OperationContext(single=True, cross_check_single=True)
SEEDS = [0, 1, 2, 3]


def schema_check(name: str) -> jsonschema.Draft202012Validator:
    return jsonschema.Draft202012Validator(SCHEMAS[name], registry=REGISTRY)


def call(key: str, request: Any, context: OperationContext = CLI) -> tuple[bool, Any]:
    outcome = handle_payload(key, json.dumps(request).encode(), context)
    return outcome.ok, json.loads(outcome.body)


def pose_json(transform: Any) -> dict[str, list[float]]:
    from allocsvc.core.spatial import quaternion_from_rotation

    return {
        "position": transform.translation.tolist(),
        "orientation": quaternion_from_rotation(transform.rotation).tolist(),
    }


def random_plan_request(rng: np.random.Generator, interpolation: str) -> dict[str, Any]:
    """Three arms with random mounts, costs and cost frames; a 4-waypoint trajectory."""
    arms = []
    for index, frame in enumerate(("task", "load", "grapple")):
        mount = random_mount(rng, f"arm{index}")
        arms.append(
            {
                "name": mount.name,
                "base": pose_json(mount.transform_base_to_task),
                "grapple": pose_json(mount.transform_grapple_to_load),
                "hand_in_grapple": pose_json(mount.transform_hand_to_grapple),
                "cost": {"diagonal": rng.uniform(0.5, 5.0, 6).tolist()},
                "cost_frame": frame,
            }
        )
    root = rng.normal(size=(3, 3))
    waypoints = []
    transform = random_pose(rng)
    for t in (0.0, 0.8, 1.7, 2.5):
        waypoints.append({"t": t, "pose": pose_json(transform)})
        transform = transform * random_pose(rng, 0.4)
    return {
        "trajectory": {"waypoints": waypoints, "rate": 10, "interpolation": interpolation},
        "load": {
            "mass": float(rng.uniform(1, 20)),
            "inertia": (root @ root.T + np.eye(3)).tolist(),
            "com": rng.uniform(-0.2, 0.2, 3).tolist(),
        },
        "gravity": rng.normal(size=3).tolist(),
        "task_wrench": {
            "force": rng.normal(size=3).tolist(),
            "torque": rng.normal(size=3).tolist(),
        },
        "arms": arms,
    }


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("interpolation", ["decoupled", "screw"])
def test_plan_wrenches_equal_solve_at_the_same_state(seed: int, interpolation: str) -> None:
    request = random_plan_request(np.random.default_rng(seed), interpolation)
    ok, plan = call("plan", request)
    assert ok, plan
    for k, sample in enumerate(plan["load"]["samples"]):
        solve_request = {
            "load": {
                **request["load"],
                "pose": sample["pose"],
                "twist": sample["com"]["twist"],
                "acceleration": sample["com"]["acceleration"],
            },
            "gravity": request["gravity"],
            "task_wrench": request["task_wrench"],
            "arms": [
                {key: arm[key] for key in ("name", "grapple", "cost", "cost_frame")}
                for arm in request["arms"]
            ],
        }
        ok, solved = call("solve", solve_request)
        assert ok, solved
        assert np.allclose(
            [solved["required_wrench"]["force"], solved["required_wrench"]["torque"]],
            [sample["required_wrench"]["force"], sample["required_wrench"]["torque"]],
            atol=1e-9,
        )
        for arm, solved_arm in zip(plan["arms"], solved["arms"], strict=True):
            wrench = arm["samples"][k]["wrench"]
            assert np.allclose(wrench["force"], solved_arm["force"], atol=1e-9)
            assert np.allclose(wrench["torque"], solved_arm["torque"], atol=1e-9)


@pytest.mark.parametrize("seed", SEEDS)
def test_plan_com_motion_is_the_derivative_of_the_com_path(seed: int) -> None:
    rng = np.random.default_rng(50 + seed)
    waypoints = [Waypoint(t, random_pose(rng)) for t in (0.0, 1.0, 2.2)]
    trajectory = WaypointTrajectory(waypoints, "screw")
    body = LoadBody(2.0, np.eye(3), rng.uniform(-0.3, 0.3, 3))
    arms = (PlanArm(random_mount(rng, "a")), PlanArm(random_mount(rng, "b")))
    times = np.array([0.37, 0.81, 1.55, 1.9])
    delta = 1e-5
    plans = [
        plan_trajectory(body, arms, trajectory.evaluate(times + d)) for d in (-delta, 0, delta)
    ]
    velocity = (plans[2].com_positions_in_task - plans[0].com_positions_in_task) / (2 * delta)
    acceleration = (plans[2].com_twists_in_task - plans[0].com_twists_in_task) / (2 * delta)
    assert np.allclose(velocity, plans[1].com_twists_in_task[:, :3], atol=1e-6)
    assert np.allclose(acceleration, plans[1].com_accelerations_in_task, atol=1e-6)


@pytest.mark.parametrize("seed", SEEDS)
def test_replies_validate_against_the_reply_schemas(seed: int) -> None:
    request = random_plan_request(np.random.default_rng(100 + seed), "decoupled")
    ok, plan = call("plan", request, SERVICE)
    assert ok, plan
    schema_check("plan.reply.schema.json").validate(plan)
    assert plan["cross_check"]["agrees"] and plan["status"] == "optimal"
    motion_request = {
        "trajectory": request["trajectory"],
        "arms": [
            {key: arm[key] for key in ("name", "base", "grapple", "hand_in_grapple")}
            for arm in request["arms"]
        ],
    }
    ok, motion = call("motion", motion_request)
    assert ok, motion
    schema_check("motion.reply.schema.json").validate(motion)
    # motion is plan without the dynamics: the same hand samples.
    for arm_m, arm_p in zip(motion["arms"], plan["arms"], strict=True):
        for sample_m, sample_p in zip(arm_m["samples"], arm_p["samples"], strict=True):
            assert {k: sample_p[k] for k in sample_m} == sample_m


def _vector_items() -> list[Any]:
    items = []
    for case in load_cases():
        if case.key not in KEYS or "request" not in case.case:
            continue
        requests = case.case["request"] if case.case.get("batch") else [case.case["request"]]
        expects = (
            case.case["expect"]["reply"]
            if case.case.get("batch") and "reply" in case.case["expect"]
            else [case.case["expect"]] * len(requests)
        )
        for request, expect in zip(requests, expects, strict=True):
            items.append(pytest.param(case, request, expect, id=case.test_id))
    return items


@pytest.mark.parametrize(("case", "request_", "expect"), _vector_items())
def test_vector_requests_agree_with_the_request_schemas(
    case: Any, request_: Any, expect: dict[str, Any]
) -> None:
    """Reply cases pass both validators; invalid_request cases fail unless marked (code check)."""
    check = schema_check(f"{case.key}.request.schema.json")
    compiled = jsonschema_rs.validator_for(
        SCHEMAS[f"{case.key}.request.schema.json"],
        registry=jsonschema_rs.Registry([(s["$id"], s) for s in SCHEMAS.values()]),
    )
    valid = check.is_valid(request_)
    fast_valid = compiled.is_valid(request_)
    assert valid == fast_valid
    is_error_item = "error" in expect and isinstance(expect["error"], (str, dict))
    code = expect["error"] if isinstance(expect.get("error"), str) else None
    if isinstance(expect.get("error"), dict):
        code = expect["error"]["code"]
    if not is_error_item or "(code check)" in case.case["description"]:
        if code not in ("too_large", "unsupported_version"):
            assert valid, list(check.iter_errors(request_))
    elif code == "invalid_request":
        assert not valid, "the schema accepts it: mark the case (code check) or tighten it"


def test_expected_reply_fields_are_in_the_reply_schemas() -> None:
    for case in load_cases():
        if case.key not in KEYS or "reply" not in case.case["expect"]:
            continue
        known = set(SCHEMAS[f"{case.key}.reply.schema.json"]["properties"])
        replies = case.case["expect"]["reply"]
        for reply in replies if isinstance(replies, list) else [replies]:
            if set(reply) != {"error"}:
                assert set(reply) <= known, (case.test_id, sorted(set(reply) - known))


def test_request_schemas_are_closed() -> None:
    motion = {
        "trajectory": {"samples": [{"t": 0, "pose": {}}]},
        "arms": [{"name": "a", "grapple": {}}],
    }
    plan = {**motion, "load": {"mass": 1, "inertia": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}}
    for key, request in (("motion", motion), ("plan", plan)):
        check = schema_check(f"{key}.request.schema.json")
        assert check.is_valid(request)
        assert not check.is_valid({**request, "unknown": 1})
        for where in ("trajectory", "arm", "sample"):
            broken = copy.deepcopy(request)
            target = {
                "trajectory": broken["trajectory"],
                "arm": broken["arms"][0],
                "sample": broken["trajectory"]["samples"][0],
            }[where]
            target["unknown"] = 1
            assert not check.is_valid(broken), (key, where)


def test_errors_point_at_the_offending_field() -> None:
    base = {
        "trajectory": {"samples": [{"t": 0, "pose": {}}, {"t": 1, "pose": {}}]},
        "arms": [{"name": "a", "grapple": {}}],
    }
    bad_time = copy.deepcopy(base)
    bad_time["trajectory"]["samples"][1]["t"] = -1
    ok, body = call("motion", bad_time)
    assert not ok and body["error"] == {
        "code": "invalid_request",
        "message": body["error"]["message"],
        "path": "/trajectory/samples/1/t",
    }
    twice = copy.deepcopy(base)
    twice["arms"].append({"name": "a", "grapple": {}})
    ok, body = call("motion", twice)
    assert body["error"]["path"] == "/arms/1/name"
    bad_quaternion = copy.deepcopy(base)
    bad_quaternion["arms"][0]["hand_in_grapple"] = {"orientation": [0, 0, 0, 0.5]}
    ok, body = call("motion", bad_quaternion)
    assert body["error"]["path"] == "/arms/0/hand_in_grapple/orientation"
    too_many = {
        "trajectory": {
            "waypoints": [{"t": 0, "pose": {}}, {"t": MAX_SAMPLES, "pose": {}}],
            "rate": 1.0,
        },
        "arms": base["arms"],
    }
    ok, body = call("motion", too_many)
    assert body["error"]["code"] == "too_large" and body["error"]["path"] == "/trajectory/rate"


def test_defaults_are_visible_in_the_reply() -> None:
    arms = [{"name": "a", "grapple": {}}]
    _, sampled = call("motion", {"trajectory": {"samples": [{"t": 0, "pose": {}}]}, "arms": arms})
    assert sampled["trajectory"] == {
        "kind": "samples",
        "interpolation": "decoupled",
        "ends": "free",
        "missing_derivatives": "interpolate",
        "count": 1,
    }
    assert sampled["arms"][0]["base"] == {"position": [0, 0, 0], "orientation": [0, 0, 0, 1]}
    waypoints = {"waypoints": [{"t": 0, "pose": {}}, {"t": 1, "pose": {}}], "rate": 4}
    _, gridded = call("motion", {"trajectory": waypoints, "arms": arms})
    assert gridded["trajectory"] == {
        "kind": "waypoints",
        "interpolation": "decoupled",
        "ends": "rest",
        "rate": 4.0,
        "count": 5,
    }
    schema = SCHEMAS["motion.request.schema.json"]["$defs"]
    assert schema["sampled_trajectory"]["properties"]["ends"]["default"] == "free"
    assert schema["waypoint_trajectory"]["properties"]["ends"]["default"] == "rest"
    assert schema["interpolation"]["default"] == "decoupled"


def test_a_sampled_input_is_answered_at_exactly_its_times() -> None:
    times = [0.0, 0.013, 0.5, 0.51, 2.0 / 3.0, 1.7]
    request = {
        "trajectory": {"samples": [{"t": t, "pose": {"position": [t, t * t, 0]}} for t in times]},
        "arms": [{"name": "a", "grapple": {"position": [0, 0, 1]}}, {"name": "b", "grapple": {}}],
    }
    ok, reply = call("motion", request)
    assert ok
    for arm in reply["arms"]:
        assert [s["t"] for s in arm["samples"]] == times
    assert [s["t"] for s in reply["load"]["samples"]] == times


def test_plan_cross_check_follows_the_solve_default() -> None:
    request = random_plan_request(np.random.default_rng(9), "decoupled")
    _, lone = call("plan", request, SERVICE)
    assert "cross_check" in lone
    _, cli = call("plan", request, CLI)
    assert "cross_check" not in cli
    _, batch = call("plan", [request], SERVICE)
    assert "cross_check" not in batch[0]
    forced = {**request, "options": {"cross_check": True, "method": "qp"}}
    _, solver = call("plan", forced, CLI)
    assert solver["method"] != "closed_form" and solver["cross_check"]["agrees"]
    for a, b in zip(solver["arms"], cli["arms"], strict=True):
        for sa, sb in zip(a["samples"], b["samples"], strict=True):
            assert np.allclose(sa["wrench"]["force"], sb["wrench"]["force"], atol=1e-5)


def test_near_singular_hands_are_flagged_and_warned() -> None:
    up = [0.0, 0.7071067811865476, 0.0, 0.7071067811865476]  # pitch +90°: gimbal lock
    request = {
        "trajectory": {"samples": [{"t": 0, "pose": {}}, {"t": 1, "pose": {}}]},
        "arms": [{"name": "a", "grapple": {"orientation": up}}, {"name": "b", "grapple": {}}],
    }
    _, reply = call("motion", request)
    assert [s["near_singular"] for s in reply["arms"][0]["samples"]] == [True, True]
    assert [s["near_singular"] for s in reply["arms"][1]["samples"]] == [False, False]
    assert reply["warnings"] == [
        {
            "code": "near_singular",
            "message": reply["warnings"][0]["message"],
            "arm": "a",
            "count": 2,
            "first_t": 0.0,
        }
    ]
