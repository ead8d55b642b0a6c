"""The solve fast lane answers exactly what the reference path answers, and only what it can.

Every request is run twice through the dispatcher the service and the CLI use: with the lane
(the default) and with ``fast_lane=False`` (decode → allocate → encode). The replies must have
the same fields and the same numbers to 1e-9 of their scale; the lane must actually have served
the requests it is meant to serve (checked on `fast_solve_replies` directly), and must leave to
the reference path every request it cannot certify.
"""

from __future__ import annotations

import copy
import json
from typing import Any

import numpy as np
import pytest

from allocsvc.codec.dispatch import _depth_exceeds, handle_payload, paused_gc
from allocsvc.codec.operations import OperationContext
from allocsvc.codec.solve_lane import SOLVE_REQUEST_MAX_DEPTH, fast_solve_replies
from allocsvc.core.distribution import solve_closed_form
from allocsvc.core.grasp import grasp_blocks
from allocsvc.core.problem import AllocationProblem
from allocsvc.kernels import packed

from .random_problems import random_request

pytestmark = pytest.mark.skipif(not packed.available, reason="the lane needs numba")

LANE = OperationContext(single=True, cross_check_single=False)
REFERENCE = OperationContext(single=True, cross_check_single=False, fast_lane=False)
TOLERANCE = 1e-9
SEEDS = range(12)


@pytest.fixture(scope="module", autouse=True)
def _kernel_loaded() -> None:
    packed.warm_up()


def reply(request: Any, context: OperationContext) -> tuple[bool, Any]:
    outcome = handle_payload("solve", json.dumps(request).encode(), context)
    return outcome.ok, json.loads(outcome.body)


def assert_close(lane: Any, reference: Any, scale: float, path: str = "") -> None:
    """Same structure, same strings and booleans, numbers within TOLERANCE · scale."""
    assert type(lane) is type(reference) or (
        isinstance(lane, (int, float)) and isinstance(reference, (int, float))
    ), path
    if isinstance(reference, dict):
        assert list(lane) == list(reference), path
        for key in reference:
            assert_close(lane[key], reference[key], scale, f"{path}/{key}")
    elif isinstance(reference, list):
        assert len(lane) == len(reference), path
        for index, (a, b) in enumerate(zip(lane, reference, strict=True)):
            assert_close(a, b, scale, f"{path}/{index}")
    elif isinstance(reference, float) and not isinstance(reference, bool):
        assert abs(lane - reference) <= TOLERANCE * scale, (path, lane, reference)
    else:
        assert lane == reference, path


def scale_of(body: Any) -> float:
    """max(1, largest |number|) of a reply: the scale its numbers are compared at."""
    numbers = [abs(v) for v in _numbers(body)]
    return max([1.0, *numbers])


def _numbers(value: Any) -> list[float]:
    if isinstance(value, dict):
        return [n for v in value.values() for n in _numbers(v)]
    if isinstance(value, list):
        return [n for v in value for n in _numbers(v)]
    if isinstance(value, float):
        return [value]
    return []


def lane_requests(seed: int) -> list[dict[str, Any]]:
    """Seeded requests of every shape the lane serves: 1–6 arms, every cost form and frame."""
    rng = np.random.default_rng(seed)
    requests = []
    for n in range(1, 7):
        for kind in ("weight", "diagonal"):
            for frame in ("task", "load", "grapple"):
                request = random_request(rng, n, kind, frame)
                request["id"] = f"{seed}-{n}-{kind}-{frame}"
                variant = rng.integers(4)
                if variant == 1:  # h given: the dynamics are not evaluated
                    request["required_wrench"] = {
                        "force": (rng.normal(size=3) * 50).tolist(),
                        "torque": (rng.normal(size=3) * 5).tolist(),
                    }
                elif variant == 2:  # defaults: no pose, twist, cost or cost frame
                    for key in ("pose", "twist", "acceleration"):
                        request["load"].pop(key)
                    for arm in request["arms"]:
                        arm.pop("cost")
                        arm.pop("cost_frame")
                        arm["grapple"].pop("orientation")
                elif variant == 3:
                    request["gravity"] = [0.0, 0.0, -1.62]
                    request["options"] = {
                        "method": "closed_form",
                        "cross_check": False,
                        "strict": True,
                        "deadline_ms": 60_000,
                    }
                requests.append(request)
    return requests


@pytest.mark.parametrize("seed", SEEDS)
def test_lane_replies_equal_the_reference_replies(seed: int) -> None:
    requests = lane_requests(seed)
    served = fast_solve_replies(requests, default_cross_check=False, max_arms=64)
    assert sorted(served) == list(range(len(requests)))  # the lane served every one of them
    for request in requests:
        ok_lane, lane = reply(request, LANE)
        ok_ref, reference = reply(request, REFERENCE)
        assert ok_lane and ok_ref, (lane, reference)
        assert reference["warnings"] == []
        assert_close(lane, reference, scale_of(reference))


@pytest.mark.parametrize("seed", SEEDS)
def test_lane_batch_equals_the_reference_batch(seed: int) -> None:
    """A batch mixing lane items, reference-only items and errors keeps order and indices."""
    rng = np.random.default_rng(1000 + seed)
    batch: list[Any] = lane_requests(seed)[:10]
    broken = copy.deepcopy(batch[8])  # 2 arms
    batch.insert(3, random_request(rng, 3, "matrix", "grapple"))  # reference path only
    broken["arms"][1]["name"] = broken["arms"][0]["name"]
    batch.insert(5, broken)  # an error from the reference path, at index 5
    batch.insert(7, "not an object")
    ok_lane, lane = reply(batch, LANE)
    ok_ref, reference = reply(batch, REFERENCE)
    assert ok_lane and ok_ref
    assert [set(item) == {"error"} for item in lane] == [
        index in (5, 7) for index in range(len(batch))
    ]
    assert lane[5]["error"]["index"] == 5 and lane[7]["error"]["index"] == 7
    assert_close(lane, reference, scale_of(reference))


def test_packed_kernel_satisfies_the_equality_and_matches_eq_24b() -> None:
    """Kernel-level: B·φ = h to 1e-12 and φ = the reference closed form, random diag costs."""
    rng = np.random.default_rng(7)
    k, n = 50, 4
    loads = np.zeros((k, packed.LOAD_FIELDS))
    loads[:, packed.LOAD_QUATERNION + 3] = 1.0
    loads[:, packed.LOAD_COM : packed.LOAD_COM + 3] = rng.normal(size=(k, 3)) * 0.1
    loads[:, packed.LOAD_GIVEN_H] = 1.0
    h = rng.normal(size=(k, 6)) * 20
    loads[:, packed.LOAD_REQUIRED_WRENCH : packed.LOAD_REQUIRED_WRENCH + 6] = h
    arms = np.zeros((k * n, packed.ARM_FIELDS))
    arms[:, :3] = rng.normal(size=(k * n, 3)) * 0.5
    arms[:, packed.ARM_QUATERNION + 3] = 1.0
    arms[:, packed.ARM_COST : packed.ARM_COST + 6] = rng.uniform(0.2, 5.0, size=(k * n, 6))
    wrenches, summary = packed.solve_packed(loads, arms, np.arange(0, k * n + 1, n))
    assert np.all(summary[:, packed.SUMMARY_STATUS] == packed.SOLVED)
    for index in range(k):
        rows = slice(index * n, (index + 1) * n)
        com = loads[index, packed.LOAD_COM : packed.LOAD_COM + 3]
        blocks = grasp_blocks(arms[rows, :3], com)
        costs = np.stack([np.diag(c) for c in arms[rows, packed.ARM_COST : packed.ARM_COST + 6]])
        problem = AllocationProblem(
            grasp_blocks=blocks,
            cost_blocks=costs,
            required_wrench=h[index],
            arm_names=tuple(f"a{i}" for i in range(n)),
        )
        reference = solve_closed_form(problem)
        phi = wrenches[rows, packed.OUT_WRENCH : packed.OUT_WRENCH + 6]
        net = np.einsum("nij,nj->i", blocks, phi)
        assert np.max(np.abs(net - h[index])) <= 1e-12 * max(1.0, np.max(np.abs(h[index])))
        assert np.allclose(phi, reference.wrenches, rtol=0, atol=1e-12 * 20)
        assert summary[index, packed.SUMMARY_COST] == pytest.approx(reference.cost, rel=1e-12)


def test_h_zero_gives_phi_zero_in_the_lane() -> None:
    request = lane_requests(0)[0]
    request["required_wrench"] = {"force": [0, 0, 0], "torque": [0, 0, 0]}
    served = fast_solve_replies([request], default_cross_check=False, max_arms=64)
    assert all(v == 0.0 for arm in served[0]["arms"] for v in arm["force"] + arm["torque"])


def _with(request: dict[str, Any], path: str, value: Any) -> dict[str, Any]:
    changed = copy.deepcopy(request)
    *parents, last = path.strip("/").split("/")
    node: Any = changed
    for part in parents:
        node = node[int(part)] if isinstance(node, list) else node[part]
    node[last] = value
    return changed


BASE = next(r for r in lane_requests(3) if len(r["arms"]) == 2 and "pose" in r["load"])

LEFT_TO_THE_REFERENCE = {
    "quaternion off by 1e-5": ("/load/pose/orientation", [0.0, 0.0, 0.0, 1.00001]),
    "grapple quaternion off": ("/arms/1/grapple/orientation", [0.0, 0.0, 2.0, 0.0]),
    "inertia not SPD": ("/load/inertia", [[0.1, 0, 0], [0, -0.2, 0], [0, 0, 0.3]]),
    "inertia not symmetric": ("/load/inertia", [[0.1, 0.05, 0], [0, 0.2, 0], [0, 0, 0.3]]),
    "duplicate names": ("/arms/1/name", BASE["arms"][0]["name"]),
    "cost matrix": ("/arms/0/cost", {"matrix": np.diag([1.0, 2, 3, 4, 5, 6]).tolist()}),
    "limits": ("/arms/0/limits", {"force_max": [100, 100, 100]}),
    "internal wrench": ("/internal_wrench", [1.0] * 12),
    "internal wrench wrong length": ("/internal_wrench", [1.0] * 6),
    "method qp": ("/options", {"method": "qp"}),
    "distribution asked": ("/options", {"return_distribution": True}),
    "unknown solver": ("/options", {"solver": "no-such-solver"}),
    "schema-invalid": ("/load/mass", -1.0),
    "unknown field": ("/colour", "red"),
    "newer schema_version": ("/schema_version", 2),
    "deadline passed": ("/options", {"deadline_ms": 1e-9}),
}


@pytest.mark.parametrize("case", sorted(LEFT_TO_THE_REFERENCE))
def test_what_the_lane_cannot_certify_goes_to_the_reference_path(case: str) -> None:
    path, value = LEFT_TO_THE_REFERENCE[case]
    request = _with(BASE, path, value)
    received = 0.0 if case == "deadline passed" else None
    served = fast_solve_replies(
        [request], default_cross_check=False, max_arms=64, received_at=received
    )
    assert served == {}
    ok_lane, lane = reply(request, LANE)
    ok_ref, reference = reply(request, REFERENCE)
    assert ok_lane == ok_ref
    if ok_ref:
        assert_close(lane, reference, scale_of(reference))
    else:
        assert lane["error"]["code"] == reference["error"]["code"]
        assert lane["error"].get("path") == reference["error"].get("path")


@pytest.mark.parametrize("seed", SEEDS[:4])
def test_cross_checked_lane_replies_equal_the_reference_replies(seed: int) -> None:
    """The service's default for a lone request: the lane answers, a QP solver re-checks."""
    service_lane = OperationContext(single=True, cross_check_single=True)
    service_reference = OperationContext(single=True, cross_check_single=True, fast_lane=False)
    requests = lane_requests(seed)[::3]
    served = fast_solve_replies(requests, default_cross_check=True, max_arms=64)
    assert sorted(served) == list(range(len(requests)))
    for request in requests:
        request.pop("options", None)
        ok_lane, lane = reply(request, service_lane)
        ok_ref, reference = reply(request, service_reference)
        assert ok_lane and ok_ref
        assert lane["cross_check"]["agrees"] and reference["cross_check"]["agrees"]
        assert lane["cross_check"]["solver"] == reference["cross_check"]["solver"]
        assert_close(lane, reference, scale_of(reference))


def test_a_named_cross_check_solver_is_used_by_the_lane() -> None:
    request = _with(BASE, "/options", {"cross_check": True, "cross_check_solver": "quadprog"})
    served = fast_solve_replies([request], default_cross_check=False, max_arms=64)
    assert served[0]["cross_check"]["solver"] == "quadprog"
    assert served[0]["status"] == "optimal"


def test_more_arms_than_the_cap_go_to_the_reference_path() -> None:
    assert fast_solve_replies([BASE], default_cross_check=False, max_arms=1) == {}


def test_ill_conditioned_requests_go_to_the_reference_path_and_get_its_warning() -> None:
    """1 nm apart at 1e6 m (tests/core): scaled cond(M) ≈ 4e12 > 1e10."""
    request = {
        "load": {},
        "required_wrench": {"force": [1, 2, 3], "torque": [4, 5, 6]},
        "arms": [
            {"name": "a", "grapple": {"position": [1e6, 0.0, 0.0]}},
            {"name": "b", "grapple": {"position": [1e6, 1e-9, 0.0]}},
        ],
    }
    assert fast_solve_replies([request], default_cross_check=False, max_arms=64) == {}
    ok, body = reply(request, LANE)
    assert ok and [w["code"] for w in body["warnings"]] == ["ill_conditioned"]


def test_condition_bound_is_never_below_the_true_condition_number() -> None:
    """What certifies 'no ill_conditioned warning': the kernel's bound ≥ the reference's cond."""
    from allocsvc.core.distribution import scaled_condition_number

    rng = np.random.default_rng(11)
    for _ in range(200):
        n = int(rng.integers(1, 5))
        spread = 10.0 ** rng.uniform(-4, 0)
        positions = rng.normal(size=(n, 3)) * spread
        diag = 10.0 ** rng.uniform(-3, 3, size=(n, 6))
        blocks = grasp_blocks(positions, np.zeros(3))
        m = np.einsum("nij,nj,nkj->ik", blocks, 1.0 / diag, blocks)
        s = 1.0 / np.sqrt(np.diag(m))
        a = m * s[:, None] * s[None, :]
        lower = np.linalg.cholesky(a)
        bound = np.max(np.abs(a).sum(axis=1)) * np.sum(np.linalg.inv(lower) ** 2)
        assert bound >= scaled_condition_number(m) * (1 - 1e-9)


def test_deepest_valid_request_nests_as_the_lane_assumes() -> None:
    request = copy.deepcopy(BASE)
    request["arms"][0]["cost"] = {"matrix": np.eye(6).tolist()}
    request["arms"][1]["limits"] = {"friction": {"mu": 0.5}, "force_min": [None, None, 0.0]}
    ok, body = reply(request, REFERENCE)
    assert ok, body
    assert not _depth_exceeds(request, SOLVE_REQUEST_MAX_DEPTH)
    assert _depth_exceeds(request, SOLVE_REQUEST_MAX_DEPTH - 1)


def test_deep_items_beside_lane_items_still_hit_the_depth_cap() -> None:
    deep: Any = 0
    for _ in range(40):
        deep = [deep]
    batch = [BASE, {"load": {}, "arms": deep}]
    ok, body = reply(batch, LANE)
    assert not ok and body["error"]["code"] == "too_large"


def test_gc_pause_is_counted_across_overlapping_users() -> None:
    import gc

    assert gc.isenabled()
    with paused_gc():
        with paused_gc():
            assert not gc.isenabled()
        assert not gc.isenabled()
    assert gc.isenabled()


def test_received_context_is_dataclasses_replace() -> None:
    """The hot path's cheap copy keeps every field (a new field cannot be forgotten)."""
    import dataclasses

    context = OperationContext(single=False, cross_check_single=True, info={"a": 1})
    assert context.received(5.0) == dataclasses.replace(context, received_at=5.0)
    assert context.received_at is None
