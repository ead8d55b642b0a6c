"""The codec's refusals, exactly: code, JSON Pointer and message of each, in-process.

A client reads the pointer to find the field to fix and shows the message to a person, so both
are part of the answer: each case here asserts them in full (the live service sends these same
bodies; `tests/service` checks the transport). The oracle is the request itself — the pointer of
the field the case breaks, the message that names it.
"""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from allocsvc.codec.caps import Caps
from allocsvc.codec.dispatch import handle_payload
from allocsvc.codec.operations import OperationContext
from allocsvc.codec.schemas import MAX_MESSAGE_CHARS, validator
from allocsvc.errors import InvalidRequest

from ..vector_cases import load_cases

ROOT = Path(__file__).resolve().parents[2]

SERVICE_CONTEXT = OperationContext(single=True, cross_check_single=True)

SQUEEZE: dict[str, Any] = next(
    case.case["request"]
    for case in load_cases()
    if case.key == "decompose" and case.case["request"]["measured"][0]["force"] == [-10, 0, 0]
)
"""The shared vectors' decompose request of a pure squeeze: arms left (+0.3 m) and right."""


def refusal(operation: str, request: Any, context: OperationContext = SERVICE_CONTEXT) -> Any:
    """The error object of a request the codec must refuse."""
    outcome = handle_payload(operation, json.dumps(request).encode(), context)
    body = json.loads(outcome.body)
    assert not outcome.ok, body
    return body["error"]


def squeeze(**changes: Any) -> dict[str, Any]:
    request = copy.deepcopy(SQUEEZE)
    request.update(changes)
    return request


def wrench(name: str, force: list[float], torque: list[float] | None = None) -> dict[str, Any]:
    return {"name": name, "force": force, "torque": torque or [0.0, 0.0, 0.0]}


@pytest.mark.parametrize("part", ["measured", "nominal"])
def test_an_arm_given_twice_is_named_where_it_repeats(part: str) -> None:
    wrenches = [wrench("left", [1, 0, 0]), wrench("right", [2, 0, 0]), wrench("left", [3, 0, 0])]
    error = refusal("decompose", squeeze(**{part: wrenches}))
    assert error == {
        "code": "invalid_request",
        "message": "arm 'left' appears twice",
        "path": f"/{part}/2/name",
    }


@pytest.mark.parametrize("part", ["measured", "nominal"])
def test_an_arm_without_a_wrench_is_named(part: str) -> None:
    error = refusal("decompose", squeeze(**{part: [wrench("right", [2, 0, 0])]}))
    assert error == {
        "code": "invalid_request",
        "message": "no wrench given for arm(s) left",
        "path": f"/{part}",
    }


def test_an_unknown_arm_is_named() -> None:
    measured = [wrench("left", [1, 0, 0]), wrench("middle", [2, 0, 0])]
    error = refusal("decompose", squeeze(measured=measured))
    assert error == {
        "code": "invalid_request",
        "message": "arm 'middle' is not among the request's arms",
        "path": "/measured/1/name",
    }


@pytest.mark.parametrize(
    "measured",
    [
        # co-active part and net wrench overflow: the same force 1e308 on both arms sums to inf.
        [wrench("left", [1e308, 0, 0]), wrench("right", [1e308, 0, 0])],
        # only the counter-active norm overflows: a squeeze of 1e308 N along x and along y is
        # exact (co-active 0, net 0), its norm 2e308 is not a float.
        [wrench("left", [-1e308, 1e308, 0]), wrench("right", [1e308, -1e308, 0])],
    ],
    ids=["net", "norm"],
)
def test_a_split_out_of_float_range_is_refused_at_the_measured_wrenches(
    measured: list[dict[str, Any]],
) -> None:
    error = refusal("decompose", squeeze(measured=measured))
    assert error == {
        "code": "invalid_request",
        "message": "the wrenches overflow the floating-point range",
        "path": "/measured",
    }


def test_the_largest_representable_squeeze_is_split_not_refused() -> None:
    """Next to the overflow cases: 1e308 N along one axis only, norm √2·1e308 < float max."""
    measured = [wrench("left", [-1e308, 0, 0]), wrench("right", [1e308, 0, 0])]
    outcome = handle_payload("decompose", json.dumps(squeeze(measured=measured)).encode(),
                             SERVICE_CONTEXT)  # fmt: skip
    reply = json.loads(outcome.body)
    assert outcome.ok, reply
    assert reply["counteractive_norm"] == pytest.approx(np.sqrt(2.0) * 1e308, rel=1e-15)
    assert reply["net_wrench"] == {"force": [0, 0, 0], "torque": [0, 0, 0]}


def test_too_many_arms_name_the_count_and_the_cap() -> None:
    context = OperationContext(single=True, cross_check_single=True, caps=Caps(max_arms=1))
    error = refusal("decompose", squeeze(), context)
    assert error == {
        "code": "too_large",
        "message": "2 arms exceed the cap of 1",
        "path": "/arms",
    }


@pytest.mark.parametrize(
    ("field", "pointer"),
    [("a/b", "/a~1b"), ("c~d", "/c~0d"), ("~/", "/~0~1")],
)
def test_an_unknown_field_is_pointed_at_with_its_name_escaped(field: str, pointer: str) -> None:
    """RFC 6901: '~' is written '~0' and '/' is written '~1' inside a pointer's part."""
    error = refusal("decompose", squeeze(**{field: 1}))
    assert error == {
        "code": "invalid_request",
        "message": f"unknown field(s): {field}",
        "path": pointer,
    }


@pytest.mark.parametrize(
    ("diagonal", "pointer", "message"),
    [
        ([1, 2], "/arms/1/cost/diagonal", "[1,2] has less than 6 items"),
        # Two errors in the diagonal's branch (too short, and a string): the deeper one.
        ([1, 2, "x"], "/arms/1/cost/diagonal/2", '"x" is not of type "number"'),
    ],
)
def test_a_cost_that_fails_every_form_is_pointed_at_the_deepest_field(
    diagonal: list[Any], pointer: str, message: str
) -> None:
    """`{"diagonal": [1, 2]}` fails every branch of the cost's oneOf; the useful error is the
    one that got deepest — the diagonal's length — not "matrix is required" at the cost."""
    request = squeeze()
    request["arms"][1]["cost"] = {"diagonal": diagonal}
    error = refusal("decompose", request)
    assert error == {"code": "invalid_request", "message": f"{pointer}: {message}", "path": pointer}


def test_a_long_message_is_cut_to_the_cap_with_an_ellipsis() -> None:
    """The validator quotes the offending value; a huge one is cut to MAX_MESSAGE_CHARS."""
    long_name = "x" * (3 * MAX_MESSAGE_CHARS)
    request = squeeze()
    request["arms"][0]["grapple"] = long_name
    error = refusal("decompose", request)
    assert error["path"] == "/arms/0/grapple"
    full = f'/arms/0/grapple: {json.dumps(long_name)} is not of type "object"'
    assert len(error["message"]) == MAX_MESSAGE_CHARS
    assert error["message"] == full[: MAX_MESSAGE_CHARS - 1] + "…"


def test_a_schema_refusal_raises_with_message_and_pointer() -> None:
    """`validator` itself (built per call here, so nothing is cached from an import)."""
    validate = validator("decompose.request.schema.json")
    validate(SQUEEZE)
    with pytest.raises(InvalidRequest) as raised:
        validate(squeeze(split="diagonal"))
    assert raised.value.path == "/split"
    assert str(raised.value).startswith("/split: ")
    # numpy numbers are judged as the JSON they would be sent as.
    validate(squeeze(measured=[wrench("left", [np.float64(-10), 0, 0]),
                               wrench("right", [10, np.int64(0), 0])]))  # fmt: skip
    with pytest.raises(InvalidRequest) as raised:
        validate(squeeze(measured=np.float64(1.0)))
    assert raised.value.path == "/measured"
    # a library caller's non-finite float reaches the validator as JSON's null: the refusal
    # names the value given, nested (numpy's too) or as the whole request
    for given, pointer, shown in (
        (squeeze(measured=[wrench("left", [np.float64("nan"), 0, 0])]), "/measured/0/force/0",
         "nan"),
        (squeeze(measured=[wrench("left", [-math.inf, 0, 0])]), "/measured/0/force/0", "-inf"),
        (math.inf, "", "inf"),
    ):  # fmt: skip
        with pytest.raises(InvalidRequest) as raised:
            validate(given)
        assert raised.value.path == pointer
        assert str(raised.value) == (f"{pointer}: " if pointer else "") + (
            f"{shown} is not a finite number"
        )


def test_a_missing_field_and_a_value_of_no_form_are_named_exactly() -> None:
    """A missing required field is pointed at itself; a value that no ``oneOf`` branch takes at
    its own depth keeps the ``oneOf`` message (no branch got deeper to blame)."""
    validate = validator("solve.request.schema.json")
    request = copy.deepcopy(FRICTION_GRASP)
    del request["load"]["mass"]
    with pytest.raises(InvalidRequest) as raised:
        validate(request)
    assert (raised.value.path, str(raised.value)) == (
        "/load/mass",
        "missing required field(s): mass",
    )
    request = copy.deepcopy(FRICTION_GRASP)
    request["arms"][0]["cost"] = 5
    with pytest.raises(InvalidRequest) as raised:
        validate(request)
    assert (raised.value.path, str(raised.value)) == (
        "/arms/0/cost",
        "/arms/0/cost: 5 is not valid under any of the schemas listed in the 'oneOf' keyword",
    )


def arm_changed(index: int, **changes: Any) -> dict[str, Any]:
    request = squeeze()
    request["arms"][index].update(changes)
    return request


NOT_SPD = [[1.0 if i == j else 0.0 for j in range(6)] for i in range(6)]
NOT_SPD[5][5] = -1.0
ASYMMETRIC = [[1.0 if i == j else 0.0 for j in range(6)] for i in range(6)]
ASYMMETRIC[0][1] = 0.5


@pytest.mark.parametrize(
    ("request_", "message", "pointer"),
    [
        (arm_changed(1, cost={"matrix": NOT_SPD}), "cost matrix must be symmetric positive "
         "definite", "/arms/1/cost/matrix"),
        (arm_changed(1, cost={"matrix": ASYMMETRIC}), "cost matrix must be symmetric positive "
         "definite", "/arms/1/cost/matrix"),
        (arm_changed(1, name="left"), "arm name 'left' is used twice", "/arms/1/name"),
        (dict(squeeze(), load={"inertia": [[1, 0, 0], [0, -1, 0], [0, 0, 1]]}),
         "inertia about the CoM must be symmetric positive definite", "/load/inertia"),
        (arm_changed(0, grapple={"orientation": [0, 0, 0, 0]}), "quaternion [x, y, z, w] must "
         "have unit norm (|q| = 0, tolerance 1e-06)", "/arms/0/grapple/orientation"),
        (arm_changed(0, grapple={"orientation": [0, 0, 0, 2]}), "quaternion [x, y, z, w] must "
         "have unit norm (|q| = 2, tolerance 1e-06)", "/arms/0/grapple/orientation"),
        # D out of float range: a cost weight of 1e-320 makes C⁻¹ overflow; the arms to blame.
        (arm_changed(1, cost={"weight": 1e-320}), "the distribution D is not finite: the lever "
         "arms or the costs are out of floating-point range", "/arms"),
    ],
    ids=["matrix", "asymmetric", "name", "inertia", "quaternion-0", "quaternion-2", "D"],
)  # fmt: skip
def test_a_decoded_field_that_breaks_the_model_is_named(
    request_: dict[str, Any], message: str, pointer: str
) -> None:
    """Refusals past the schema, by the decoders and the model: the field, in full."""
    error = refusal("decompose", request_)
    assert error == {"code": "invalid_request", "message": message, "path": pointer}


@pytest.mark.parametrize("where", ["force", "torque"])
def test_a_non_finite_number_from_a_library_caller_is_named(where: str) -> None:
    """JSON has no inf, but a Python caller of the codec can pass one: the entry is named."""
    from allocsvc.codec.decompose import handle_decompose

    request = squeeze()
    request["measured"][0][where] = [0.0, math.inf, 0.0]
    with pytest.raises(InvalidRequest) as raised:
        handle_decompose(request)
    assert raised.value.path == f"/measured/0/{where}/1"
    assert str(raised.value) == f"/measured/0/{where}/1: inf is not a finite number"


FRICTION_GRASP = json.loads((ROOT / "examples" / "friction_grasp.json").read_text())
"""The shipped friction example: two arms, each with a friction cone and a normal maximum."""


@pytest.mark.parametrize(
    ("pointer", "value", "shown"),
    [
        ("/arms/0/limits/friction/normal_max", math.inf, "inf"),
        ("/load/mass", math.nan, "nan"),
        ("/arms/1/grapple/position/1", -math.inf, "-inf"),
    ],
)
def test_a_library_caller_s_non_finite_value_is_named_as_given(
    pointer: str, value: float, shown: str
) -> None:
    """The validator sees a non-finite float as JSON's null; the refusal names the value the
    caller gave (not "null is not of type ..."), at its field, from the library's solve."""
    from allocsvc.codec.operations import solve_operation

    request = copy.deepcopy(FRICTION_GRASP)
    *parents, key, last = pointer.strip("/").split("/")
    holder: Any = request
    for part in parents:
        holder = holder[int(part)] if isinstance(holder, list) else holder[part]
    place = holder[key]
    if isinstance(place, list):
        place = holder[key] = np.array(place, dtype=float)  # as a library caller may pass
        place[int(last)] = value
    else:
        place[last] = value
    with pytest.raises(InvalidRequest) as raised:
        solve_operation(request, OperationContext())
    assert raised.value.path == pointer
    assert str(raised.value) == f"{pointer}: {shown} is not a finite number"


@pytest.mark.filterwarnings("ignore:overflow encountered in reduce:RuntimeWarning")
def test_huge_finite_numbers_are_not_mistaken_for_non_finite_ones() -> None:
    """1e308 + 1e308 overflows the sum the finiteness check starts with; each entry is finite."""
    measured = [wrench("left", [-1e308, -1e308, 0]), wrench("right", [1e308, 1e308, 0])]
    error = refusal("decompose", squeeze(measured=measured))
    assert error["message"] == "the wrenches overflow the floating-point range"  # not "finite"


SMALL_CAPS = Caps(
    max_payload_bytes=12345, max_arms=3, max_batch=7, max_depth=9, max_columnar_problems=11
)


def test_info_reports_the_caps_it_runs_with() -> None:
    """The caps a client must respect, as this context has them (not the defaults)."""
    from allocsvc.robots.models import MAX_ROBOT_JOINTS, MAX_URDF_BYTES
    from allocsvc.solvers import available_solvers, default_cross_check_solver

    context = OperationContext(single=True, cross_check_single=True, caps=SMALL_CAPS)
    outcome = handle_payload("info", b"{}", context)
    reply = json.loads(outcome.body)
    assert outcome.ok, reply
    assert reply["limits"] == {
        "max_payload_bytes": 12345,
        "max_arms": 3,
        "max_batch": 7,
        "max_depth": 9,
        "max_urdf_bytes": MAX_URDF_BYTES,
        "max_robot_joints": MAX_ROBOT_JOINTS,
        "max_columnar_problems": 11,
    }
    assert reply["solvers"] == available_solvers()
    assert reply["default_solver"] == reply["cross_check_solver"] == default_cross_check_solver()


def test_only_a_lone_request_is_cross_checked_by_default() -> None:
    """The service's default (cross-check on) is for a lone request; a batch's items are not
    cross-checked unless they ask."""
    request = squeeze(load={"mass": 2.0, "inertia": [[0.1, 0, 0], [0, 0.2, 0], [0, 0, 0.3]]})
    request.pop("measured")
    outcome = handle_payload("solve", json.dumps(request).encode(), SERVICE_CONTEXT)
    assert "cross_check" in json.loads(outcome.body)
    asking = dict(request, options={"cross_check": True})
    outcome = handle_payload("solve", json.dumps([request, asking]).encode(), SERVICE_CONTEXT)
    assert ["cross_check" in item for item in json.loads(outcome.body)] == [False, True]


@pytest.mark.parametrize("operation", ["decompose", "motion", "plan"])
def test_a_request_that_is_not_an_object_is_invalid_not_internal(operation: str) -> None:
    """The arm cap is checked before the schema: a number, a string or null must pass it."""
    for payload in (b"5", b'"arms"', b"null"):
        outcome = handle_payload(operation, payload, SERVICE_CONTEXT)
        body = json.loads(outcome.body)
        assert not outcome.ok and body["error"]["code"] == "invalid_request", (payload, body)
