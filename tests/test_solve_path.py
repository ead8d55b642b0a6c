"""Every solve request takes one path (codec → request kernel → reply): its answers equal the
oracle's, on arrays and reply by reply, for every request form, compiled and interpreted.

The oracle (`tests/oracle.py`) is the Pinocchio-based formulation: pin poses, pin.Inertia for h,
stacked numpy solves for eq. 24b. Refusals carry exactly the error code and JSON pointer the
contract names.
"""

from __future__ import annotations

import copy
import functools
import json
import math
from typing import Any

import numpy as np
import pytest

from allocsvc.codec import solve as solve_codec
from allocsvc.codec.dispatch import _depth_exceeds, handle_parsed, handle_payload, paused_gc
from allocsvc.codec.operations import OperationContext
from allocsvc.codec.solve import SOLVE_REQUEST_MAX_DEPTH
from allocsvc.core.grasp import grasp_blocks
from allocsvc.kernels import request_rows as rows
from allocsvc.kernels import requests as request_kernel
from allocsvc.kernels.batched import HAVE_NUMBA

from .oracle import oracle
from .random_problems import random_request

SERVICE = OperationContext(single=True, cross_check_single=False)
TOLERANCE = 1e-9
"""Replies equal the oracle to this · max(1, max|h|, max|φ|): both sides solve eq. 24b in
float64 by different routes (pin vs quaternion algebra, LU vs Cholesky); measured ≤ 1e-13."""
SEEDS = range(8)
KERNELS = ["compiled", "interpreted"] if HAVE_NUMBA else ["interpreted"]


@pytest.fixture(params=KERNELS)
def kernel_kind(request: pytest.FixtureRequest, monkeypatch: pytest.MonkeyPatch) -> str:
    """Run the test once per kernel: numba-compiled and interpreted (the same source)."""
    compiled = request.param == "compiled"
    if compiled:
        request_kernel.warm_up()
    monkeypatch.setattr(
        solve_codec,
        "solve_packed",
        functools.partial(request_kernel.solve_packed, compiled=compiled),
    )
    return str(request.param)


def reply(request: Any, context: OperationContext = SERVICE) -> tuple[bool, Any]:
    outcome = handle_payload("solve", json.dumps(request).encode(), context)
    return outcome.ok, json.loads(outcome.body)


def requests_of_every_form(
    seed: int, kinds: tuple[str, ...] = ("weight", "diagonal", "matrix")
) -> list[dict[str, Any]]:
    """Seeded requests: 1–6 arms, every cost form and frame, h given or from the dynamics,
    defaults, a commanded internal wrench, the distribution asked for."""
    rng = np.random.default_rng(seed)
    requests = []
    for n in range(1, 7):
        for kind in kinds:
            for frame in ("task", "load", "grapple"):
                request = random_request(rng, n, kind, frame)
                request["id"] = f"{seed}-{n}-{kind}-{frame}"
                variant = int(rng.integers(6))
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
                elif variant == 4:
                    request["internal_wrench"] = (rng.normal(size=6 * n) * 10).tolist()
                elif variant == 5:
                    request["options"] = {"return_distribution": True}
                requests.append(request)
    return requests


def assert_reply_equals_oracle(request: dict[str, Any], body: dict[str, Any]) -> None:
    expected = oracle(request)
    scale = expected.scale
    assert body["status"] == "optimal" and body["method"] == "closed_form", body
    assert body["warnings"] == []
    got = np.array([arm["force"] + arm["torque"] for arm in body["arms"]])
    assert [arm["name"] for arm in body["arms"]] == list(expected.problem.arm_names)
    assert np.max(np.abs(got - expected.closed.wrenches)) <= TOLERANCE * scale
    h = body["required_wrench"]["force"] + body["required_wrench"]["torque"]
    assert np.max(np.abs(np.array(h) - expected.problem.required_wrench)) <= TOLERANCE * scale
    assert body["cost"] == pytest.approx(expected.closed.cost, rel=TOLERANCE, abs=TOLERANCE)
    net = np.einsum("nij,nj->i", expected.problem.grasp_blocks, got)
    assert body["residual"] <= 1e-12 * scale
    assert np.max(np.abs(net - expected.problem.required_wrench)) <= 1e-11 * scale
    if (request.get("options") or {}).get("return_distribution"):
        distribution = np.array(body["distribution"])
        assert np.max(np.abs(distribution - expected.closed.distribution)) <= TOLERANCE * max(
            1.0, float(np.max(np.abs(expected.closed.distribution)))
        )
    else:
        assert "distribution" not in body


@pytest.mark.parametrize("seed", SEEDS)
def test_lone_replies_equal_the_oracle(seed: int, kernel_kind: str) -> None:
    for request in requests_of_every_form(seed):
        ok, body = reply(request)
        assert ok, body
        assert body["id"] == request["id"]
        assert_reply_equals_oracle(request, body)


@pytest.mark.parametrize("seed", SEEDS[:3])
def test_batch_replies_equal_the_oracle_and_keep_order_and_indices(
    seed: int, kernel_kind: str
) -> None:
    batch: list[Any] = requests_of_every_form(seed)
    broken = copy.deepcopy(next(r for r in batch if len(r["arms"]) == 3))
    broken["arms"][0]["name"] = "twin"
    broken["arms"][1]["name"] = "twin"
    batch.insert(5, broken)
    batch.insert(7, "not an object")
    ok, body = reply(batch)
    assert ok and len(body) == len(batch)
    assert body[5]["error"] == {**body[5]["error"], "code": "invalid_request", "index": 5}
    assert body[5]["error"]["path"] == "/arms/1/name"
    assert body[7]["error"]["code"] == "invalid_request" and body[7]["error"]["index"] == 7
    for index, (request, item) in enumerate(zip(batch, body, strict=True)):
        if index not in (5, 7):
            assert_reply_equals_oracle(request, item)


def test_compiled_and_interpreted_kernels_agree_on_arrays() -> None:
    """The same source, compiled by numba or run by the interpreter: the same bits."""
    if not HAVE_NUMBA:
        pytest.skip("numba is not installed")
    requests = requests_of_every_form(42)
    entries = [solve_codec.decode_request(i, r, False, 64) for i, r in enumerate(requests)]
    loads = np.array([row for _, row, _ in entries], dtype=float)
    arms = np.array([value for _, _, arm_rows in entries for value in arm_rows]).reshape(
        -1, rows.ARM_FIELDS
    )
    arm_start = np.cumsum([0] + [len(entry.names) for entry, _, _ in entries])
    compiled = request_kernel.solve_packed(loads, arms, arm_start, compiled=True)
    interpreted = request_kernel.solve_packed(loads, arms, arm_start, compiled=False)
    assert np.all(compiled[1][:, rows.OUT_STATUS] == rows.SOLVED)
    # Bit for bit: every arm output but the D_i slots (filled only where asked for), every
    # summary field.
    kept = slice(0, rows.ARM_OUT_DISTRIBUTION)
    assert np.array_equal(compiled[0][:, kept], interpreted[0][:, kept])
    assert np.array_equal(compiled[1], interpreted[1])


def test_kernel_arrays_satisfy_the_equality_and_match_the_oracle(kernel_kind: str) -> None:
    """On arrays: B·φ = h to round-off, φ, cost and C_i in task axes as the oracle has them."""
    for request in requests_of_every_form(7):
        _, load_row, arm_rows = solve_codec.decode_request(0, request, False, 64)
        loads = np.array([load_row], dtype=float)
        arms = np.array(arm_rows, dtype=float).reshape(-1, rows.ARM_FIELDS)
        arm_out, summary = solve_codec.solve_packed(loads, arms, np.array([0, len(arms)]))
        expected = oracle(request)
        scale = expected.scale
        phi = arm_out[:, rows.ARM_OUT_WRENCH : rows.ARM_OUT_WRENCH + 6]
        costs = arm_out[:, rows.ARM_OUT_COST : rows.ARM_OUT_COST + 36].reshape(-1, 6, 6)
        h = summary[0, rows.OUT_REQUIRED_WRENCH : rows.OUT_REQUIRED_WRENCH + 6]
        assert summary[0, rows.OUT_STATUS] == rows.SOLVED
        assert np.max(np.abs(costs - expected.problem.cost_blocks)) <= 1e-12 * np.max(
            np.abs(expected.problem.cost_blocks)
        )
        blocks = grasp_blocks(arm_out[:, rows.ARM_OUT_LEVER : rows.ARM_OUT_LEVER + 3], np.zeros(3))
        assert np.max(np.abs(blocks - expected.problem.grasp_blocks)) <= 1e-12 * scale
        assert np.max(np.abs(h - expected.problem.required_wrench)) <= 1e-12 * scale
        assert np.max(np.abs(np.einsum("nij,nj->i", blocks, phi) - h)) <= 1e-12 * scale
        assert np.max(np.abs(phi - expected.closed.wrenches)) <= TOLERANCE * scale
        assert summary[0, rows.OUT_COST] == pytest.approx(expected.closed.cost, rel=1e-12)
        assert summary[0, rows.OUT_CONDITION_BOUND] >= expected.closed.condition_number * (1 - 1e-9)


def _with(request: dict[str, Any], path: str, value: Any) -> dict[str, Any]:
    changed = copy.deepcopy(request)
    *parents, last = path.strip("/").split("/")
    node: Any = changed
    for part in parents:
        node = node[int(part)] if isinstance(node, list) else node[part]
    node[last] = value
    return changed


BASE = random_request(np.random.default_rng(3), 2, "weight", "grapple")


def _asymmetric(scale: float, asymmetry: float) -> np.ndarray:
    """A zero matrix but for one off-diagonal pair that differs by `asymmetry` (added to a
    scale·I cost: relative asymmetry asymmetry / scale)."""
    extra = np.zeros((6, 6))
    extra[0, 1] = asymmetry
    return extra


def test_h_zero_gives_phi_zero() -> None:
    request = copy.deepcopy(BASE)
    request["required_wrench"] = {"force": [0, 0, 0], "torque": [0, 0, 0]}
    ok, body = reply(request)
    assert ok and all(v == 0.0 for arm in body["arms"] for v in arm["force"] + arm["torque"])


REFUSALS = {
    # case: (field, value, error code, JSON pointer)
    "load quaternion off by 1e-5": (
        "/load/pose/orientation",
        [0.0, 0.0, 0.0, 1.00001],
        "invalid_request",
        "/load/pose/orientation",
    ),
    "grapple quaternion off": (
        "/arms/1/grapple/orientation",
        [0.0, 0.0, 2.0, 0.0],
        "invalid_request",
        "/arms/1/grapple/orientation",
    ),
    "inertia not SPD": (
        "/load/inertia",
        [[0.1, 0, 0], [0, -0.2, 0], [0, 0, 0.3]],
        "invalid_request",
        "/load/inertia",
    ),
    "inertia not symmetric": (
        "/load/inertia",
        [[0.1, 0.05, 0], [0, 0.2, 0], [0, 0, 0.3]],
        "invalid_request",
        "/load/inertia",
    ),
    "mass zero": ("/load/mass", 0.0, "invalid_request", "/load/mass"),
    "duplicate names": ("/arms/1/name", BASE["arms"][0]["name"], "invalid_request", "/arms/1/name"),
    "weight zero": ("/arms/1/cost", {"weight": 0.0}, "invalid_request", "/arms/1/cost/weight"),
    "diagonal entry zero": (
        "/arms/0/cost",
        {"diagonal": [1, 1, 0, 1, 1, 1]},
        "invalid_request",
        "/arms/0/cost/diagonal/2",
    ),
    "cost matrix not SPD": (
        "/arms/1/cost",
        {"matrix": np.diag([1.0, 2, 3, 4, 5, -6]).tolist()},
        "invalid_request",
        "/arms/1/cost/matrix",
    ),
    "cost matrix not symmetric": (
        "/arms/0/cost",
        {"matrix": (np.eye(6) + np.triu(np.ones((6, 6)), 1)).tolist()},
        "invalid_request",
        "/arms/0/cost/matrix",
    ),
    "cost matrix singular (positive semidefinite only)": (
        "/arms/1/cost",
        {"matrix": np.diag([1.0, 2, 3, 4, 5, 0]).tolist()},
        "invalid_request",
        "/arms/1/cost/matrix",
    ),
    "small cost matrix, asymmetric beyond round-off": (
        "/arms/0/cost",
        {"matrix": (1e-3 * np.eye(6) + _asymmetric(1e-3, 1e-11)).tolist()},
        "invalid_request",
        "/arms/0/cost/matrix",
    ),
    "internal wrench wrong length": (
        "/internal_wrench",
        [1.0] * 6,
        "invalid_request",
        "/internal_wrench",
    ),
    "unknown solver": (
        "/options",
        {"solver": "no-such-solver"},
        "invalid_request",
        "/options/solver",
    ),
    "schema-invalid": ("/load/mass", -1.0, "invalid_request", "/load/mass"),
    "unknown field": ("/colour", "red", "invalid_request", "/colour"),
    "newer schema_version": ("/schema_version", 2, "unsupported_version", "/schema_version"),
    "h overflows": ("/load/mass", 1e308, "invalid_request", "/load"),
    "lever arms beyond range": (
        "/arms/1/grapple/position",
        [1e200, 0.0, 0.0],
        "invalid_request",
        "/arms",
    ),
}


@pytest.mark.parametrize("case", sorted(REFUSALS))
def test_each_refusal_names_its_code_and_field(case: str, kernel_kind: str) -> None:
    field, value, code, pointer = REFUSALS[case]
    ok, body = reply(_with(BASE, field, value))
    assert not ok, body
    assert body["error"]["code"] == code, body
    assert body["error"]["path"] == pointer, body


@pytest.mark.parametrize(
    ("field", "pointer"),
    [
        ("/load/pose/position", "/load/pose/position/0"),
        ("/load/com", "/load/com/0"),
        ("/load/twist/angular", "/load/twist/angular/0"),
        ("/load/inertia", "/load/inertia/0/0"),
        ("/task_wrench/torque", "/task_wrench/torque/0"),
        ("/arms/1/grapple/position", "/arms/1/grapple/position/0"),
        ("/arms/0/cost", "/arms/0/cost/weight"),
    ],
)
def test_non_finite_numbers_from_a_library_caller_name_their_field(
    field: str, pointer: str, kernel_kind: str
) -> None:
    """JSON cannot carry NaN, a Python caller can: the refusal names the number."""
    request = copy.deepcopy(BASE)
    node: Any = request
    *parents, last = field.strip("/").split("/")
    for part in parents:
        node = node[int(part)] if isinstance(node, list) else node[part]
    value = node[last]
    if isinstance(value, dict):
        value = {key: math.nan for key in value}
    elif isinstance(value[0], list):
        value = [[math.nan, *row[1:]] for row in value]
    else:
        value = [math.nan, *value[1:]]
    node[last] = value
    outcome = handle_parsed("solve", request, SERVICE)
    body = json.loads(outcome.body)
    assert not outcome.ok and body["error"]["code"] == "invalid_request"
    assert body["error"]["path"] == pointer


def test_deadline_passed_before_solving_is_solver_failed() -> None:
    request = _with(BASE, "/options", {"deadline_ms": 1e-9})
    outcome = handle_parsed("solve", request, SERVICE.received(0.0))
    body = json.loads(outcome.body)
    assert not outcome.ok and body["error"]["code"] == "solver_failed"
    assert body["error"]["path"] == "/options/deadline_ms"


def test_more_arms_than_the_cap_are_too_large() -> None:
    from allocsvc.codec.caps import Caps

    context = OperationContext(caps=Caps(max_arms=1))
    ok, body = reply(BASE, context)
    assert not ok and body["error"]["code"] == "too_large" and body["error"]["path"] == "/arms"


@pytest.mark.parametrize("seed", SEEDS[:3])
def test_cross_checked_replies_agree_with_a_solver(seed: int, kernel_kind: str) -> None:
    """The service's default for a lone request: the closed form, re-checked by a QP solver."""
    service = OperationContext(single=True, cross_check_single=True)
    for request in requests_of_every_form(seed)[::4]:
        request.pop("options", None)
        ok, body = reply(request, service)
        assert ok, body
        assert body["status"] == "optimal" and body["cross_check"]["agrees"], body
        assert body["cross_check"]["max_abs_diff"] <= body["cross_check"]["tolerance"]
        assert_reply_equals_oracle(request, {**body, "warnings": body["warnings"]})


def test_a_named_cross_check_solver_is_used() -> None:
    request = _with(BASE, "/options", {"cross_check": True, "cross_check_solver": "quadprog"})
    ok, body = reply(request)
    assert ok and body["cross_check"]["solver"] == "quadprog" and body["status"] == "optimal"


def test_ill_conditioned_requests_get_the_warning_with_the_true_condition_number(
    kernel_kind: str,
) -> None:
    """1 nm apart at 1e6 m: scaled cond(M) ≈ 4e12 > 1e10."""
    request = {
        "load": {},
        "required_wrench": {"force": [1, 2, 3], "torque": [4, 5, 6]},
        "arms": [
            {"name": "a", "grapple": {"position": [1e6, 0.0, 0.0]}},
            {"name": "b", "grapple": {"position": [1e6, 1e-9, 0.0]}},
        ],
    }
    ok, body = reply(request)
    assert ok and [w["code"] for w in body["warnings"]] == ["ill_conditioned"]
    expected = oracle(request)
    assert body["warnings"][0]["condition_number"] == pytest.approx(
        expected.closed.condition_number, rel=1e-3
    )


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


def test_deepest_valid_request_nests_as_the_dispatcher_assumes() -> None:
    request = copy.deepcopy(BASE)
    request["arms"][0]["cost"] = {"matrix": np.eye(6).tolist()}
    request["arms"][1]["limits"] = {"friction": {"mu": 0.5}, "force_min": [None, None, 0.0]}
    ok, body = reply(request, SERVICE)
    assert ok, body
    assert not _depth_exceeds(request, SOLVE_REQUEST_MAX_DEPTH)
    assert _depth_exceeds(request, SOLVE_REQUEST_MAX_DEPTH - 1)


def test_deep_items_beside_valid_items_still_hit_the_depth_cap() -> None:
    deep: Any = 0
    for _ in range(40):
        deep = [deep]
    batch = [BASE, {"load": {}, "arms": deep}]
    ok, body = reply(batch, SERVICE)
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


def test_a_number_beyond_float64_fails_its_own_item_only() -> None:
    """A 400-digit integer (valid JSON, valid for the schema) is refused where it stands."""
    huge = _with(BASE, "/load/mass", 10**400)
    outcome = handle_parsed("solve", [copy.deepcopy(BASE), huge, copy.deepcopy(BASE)], SERVICE)
    body = json.loads(outcome.body)
    assert outcome.ok and outcome.failed_items == 1
    assert body[1]["error"]["code"] == "invalid_request" and body[1]["error"]["index"] == 1
    assert body[0]["status"] == body[2]["status"] == "optimal"
    assert body[0]["arms"] == body[2]["arms"]


def test_refused_items_keep_no_traceback_alive() -> None:
    """A kept traceback would hold the whole payload in a cycle (the GC is paused for large
    payloads): the errors a batch returns carry none."""
    bad = _with(BASE, "/load/pose/orientation", [0.0, 0.0, 0.0, 2.0])
    results = solve_codec.solve_items([copy.deepcopy(BASE), bad, "not an object"], False, 64)
    errors = [r for r in results if isinstance(r, Exception)]
    assert len(errors) == 2 and all(e.__traceback__ is None for e in errors)


def test_a_huge_quaternion_is_invalid_not_internal() -> None:
    ok, body = reply(_with(BASE, "/load/pose/orientation", [1e200, 0.0, 0.0, 0.0]))
    assert not ok and body["error"]["code"] == "invalid_request"
    assert body["error"]["path"] == "/load/pose/orientation" and "inf" in body["error"]["message"]


def test_a_cost_spanning_many_decades_in_a_rotated_frame_is_not_called_non_positive() -> None:
    """W = Q C⁻¹ Qᵀ comes from the cost's own factor: no false 'entry must be > 0'."""
    request = {
        "load": {},
        "required_wrench": {"force": [1.0, 2.0, 3.0], "torque": [0.1, 0.2, 0.3]},
        "arms": [
            {
                "name": "a",
                "grapple": {
                    "orientation": (
                        np.array([0.3, 0.5, -0.2, 0.8]) / np.linalg.norm([0.3, 0.5, -0.2, 0.8])
                    ).tolist()
                },
                "cost": {"diagonal": [1e-9, 1e-9, 1e9, 1.0, 1.0, 1.0]},
                "cost_frame": "grapple",
            }
        ],
    }
    ok, body = reply(request)
    if ok:  # one arm: φ = B⁻¹ h whatever the cost
        got = np.array(body["arms"][0]["force"] + body["arms"][0]["torque"])
        assert np.allclose(got, [1.0, 2.0, 3.0, 0.1, 0.2, 0.3], atol=1e-6)
    else:
        assert body["error"]["path"] == "/arms", body


def test_a_late_request_that_is_also_invalid_gets_its_refusal() -> None:
    request = _with(BASE, "/load/pose/orientation", [0.0, 0.0, 0.0, 2.0])
    request["options"] = {"deadline_ms": 500}
    outcome = handle_parsed("solve", request, SERVICE.received(-10.0))
    body = json.loads(outcome.body)
    assert body["error"]["code"] == "invalid_request"
    assert body["error"]["path"] == "/load/pose/orientation"


def test_arms_as_a_tuple_still_meet_the_arm_cap() -> None:
    from allocsvc.codec.caps import Caps

    request = copy.deepcopy(BASE)
    request["arms"] = tuple(request["arms"])
    outcome = handle_parsed("solve", request, OperationContext(caps=Caps(max_arms=1)))
    assert json.loads(outcome.body)["error"]["code"] == "too_large"


def test_an_id_beyond_64_bits_is_not_echoed_and_does_not_break_the_reply() -> None:
    outcome = handle_parsed("solve", {**copy.deepcopy(BASE), "id": 2**64}, SERVICE)
    assert outcome.ok and "id" not in json.loads(outcome.body)


def test_round_off_asymmetry_of_a_large_cost_matrix_is_accepted(kernel_kind: str) -> None:
    """Symmetry is judged relative to the matrix's size: 1e-7 on a 1e3 matrix is round-off."""
    request = _with(
        BASE, "/arms/0/cost", {"matrix": (1e3 * np.eye(6) + _asymmetric(1e3, 1e-7)).tolist()}
    )
    ok, body = reply(request)
    assert ok, body
    assert_reply_equals_oracle(request, body)


def test_nearly_unit_quaternions_are_normalised_as_the_oracle_does(kernel_kind: str) -> None:
    """Quaternions within the tolerance but not exactly unit (|q| = 1 + 5e-7): the rotation
    is that of q/|q|, as the oracle computes it, to 1e-9 — not q itself (an error of 1e-6)."""
    for request in requests_of_every_form(11)[::3]:
        near = copy.deepcopy(request)
        poses = [near["load"].get("pose")] + [arm["grapple"] for arm in near["arms"]]
        for pose in poses:
            if pose is not None and "orientation" in pose:
                pose["orientation"] = (np.asarray(pose["orientation"]) * (1 + 5e-7)).tolist()
        ok, body = reply(near)
        assert ok, body
        assert_reply_equals_oracle(near, body)
