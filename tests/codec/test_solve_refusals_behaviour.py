"""Every refusal of a solve request past the schema, exactly: code, message and JSON pointer.

Two kinds of case. Requests the schema lets through but the model refuses (a quaternion off
unit, an inertia or cost matrix that is not SPD, numbers whose wrenches overflow) go the whole
way in-process, as a library caller or the service sends them (`solve_items`). Non-finite
numbers never pass the schema, but the request kernel still checks every row field: those
cases decode a valid request, put an infinity in one field of its rows, run the real kernel and
map its refusal (`refusal`), so the field the kernel names must come back as the pointer of the
request field the row holds. The oracle is the request's own layout, written out below.
"""

from __future__ import annotations

import copy
import math
import time
from typing import Any

import numpy as np
import pytest

from allocsvc.codec.solve import (
    decode_request,
    locate_out_of_range,
    problem_of,
    refusal,
    solve_items,
)
from allocsvc.core.load import STANDARD_GRAVITY_IN_TASK
from allocsvc.errors import (
    AllocError,
    InternalError,
    InvalidRequest,
    OutOfRange,
    SolverFailed,
    TooLarge,
)
from allocsvc.kernels import request_rows as kernel
from allocsvc.kernels.requests import solve_packed

INERTIA = [[0.1, 0.0, 0.0], [0.0, 0.2, 0.0], [0.0, 0.0, 0.3]]
BASE: dict[str, Any] = {
    "load": {"mass": 2.0, "inertia": INERTIA},
    "arms": [
        {"name": "a", "grapple": {"position": [0.3, 0.0, 0.0]}},
        {"name": "b", "grapple": {"position": [-0.3, 0.0, 0.0]}},
    ],
}
GIVEN_H = {"force": [0.0, 0.0, 20.0], "torque": [0.0, 0.0, 0.0]}
EYE6 = [[1.0 if i == j else 0.0 for j in range(6)] for i in range(6)]
NOT_SPD = [[-1.0 if i == j == 5 else value for j, value in enumerate(row)]
           for i, row in enumerate(EYE6)]  # fmt: skip


def request(**changes: Any) -> dict[str, Any]:
    out = copy.deepcopy(BASE)
    out.update(copy.deepcopy(changes))
    return out


HUGE_INVERSE = request(
    required_wrench={"force": [1e120, 0.0, 0.0], "torque": [0.0, 0.0, 0.0]},
    arms=[dict(arm, cost={"weight": 1e200}) for arm in BASE["arms"]],
)
"""h, C and M = Σ B_i C_i⁻¹ B_iᵀ (≈ 1e-200) all finite, M's Cholesky factor fine, but M⁻¹ h
(≈ 1e320) beyond the float range: the answer overflows inside the first solve step, so the
residual B·φ − h is infinite (the refinement stops there)."""


def with_arm(index: int, **changes: Any) -> dict[str, Any]:
    out = request()
    out["arms"][index].update(copy.deepcopy(changes))
    return out


def solved(item: dict[str, Any], max_arms: int = 16) -> dict[str, Any] | AllocError:
    return solve_items([item], False, max_arms)[0]


def as_triple(error: Any) -> tuple[str, str, str | None]:
    assert isinstance(error, AllocError), error
    return error.code, error.message, error.path


QUATERNION_MESSAGE = "quaternion [x, y, z, w] must have unit norm (|q| = 0.5, tolerance 1e-06)"
COST_OVERFLOW = (
    "the cost phi^T C phi overflows the floating-point range: the required wrench and the "
    "costs are too large together; state them in other units"
)


@pytest.mark.parametrize(
    ("item", "expected"),
    [
        (request(load={"mass": 2.0, "inertia": INERTIA, "pose": {"orientation": [0, 0, 0, 0.5]}}),
         ("invalid_request", QUATERNION_MESSAGE, "/load/pose/orientation")),
        (with_arm(1, grapple={"position": [0, 0, 0], "orientation": [0, 0, 0, 0.5]}),
         ("invalid_request", QUATERNION_MESSAGE, "/arms/1/grapple/orientation")),
        (request(load={"mass": 2.0, "inertia": [[1, 0, 0], [0, -1, 0], [0, 0, 1]]}),
         ("invalid_request", "inertia about the CoM must be symmetric positive definite",
          "/load/inertia")),
        (with_arm(1, cost={"matrix": NOT_SPD}),
         ("invalid_request", "cost matrix must be symmetric positive definite",
          "/arms/1/cost/matrix")),
        (request(load={"mass": 1e308, "inertia": INERTIA,
                       "acceleration": {"linear": [0, 0, 1e10]}}),
         ("invalid_request", "the required wrench overflows the floating-point range", "/load")),
        (request(internal_wrench=[1e308, 0, 0, 0, 0, 0, 1e308, 0, 0, 0, 0, 0]),
         ("invalid_request", "the wrenches overflow the floating-point range", "/load")),
        (request(internal_wrench=[1e308, 0, 0, 0, 0, 0, 1e308, 0, 0, 0, 0, 0],
                 required_wrench=GIVEN_H),
         ("invalid_request", "the wrenches overflow the floating-point range",
          "/required_wrench")),
        (HUGE_INVERSE,
         ("invalid_request", "the wrenches overflow the floating-point range",
          "/required_wrench")),
        (request(internal_wrench=[1.5e308, 0, 0, 0, 0, 0, -1.5e308, 0, 0, 0, 0, 0]),
         ("invalid_request", COST_OVERFLOW, "/load")),
        (request(required_wrench={"force": [0, 0, 0], "torque": [1e308, 0, 0]}),
         ("invalid_request", COST_OVERFLOW, "/required_wrench")),
        (with_arm(0, grapple={"position": [1e200, 0, 0]}),
         ("invalid_request", "M = B C^-1 B^T is numerically singular: the lever arms or the "
          "costs span more than floating-point precision", "/arms")),
        (request(arms=[*BASE["arms"], {"name": "c", "grapple": {}}]),
         ("too_large", "3 arms exceed the cap of 2", "/arms")),
        (request(internal_wrench=[0.0] * 11),
         ("invalid_request", "must be an array of 12 numbers", "/internal_wrench")),
        (with_arm(1, name="a"), ("invalid_request", "arm name 'a' is used twice", "/arms/1/name")),
    ],
    ids=["load-quaternion", "arm-quaternion", "inertia", "cost-matrix", "h-overflow",
         "wrench-overflow", "wrench-overflow-given-h", "huge-inverse", "cost-overflow",
         "cost-overflow-given-h", "singular", "arm-cap", "internal-length", "name-twice"],
)  # fmt: skip
def test_a_request_the_model_refuses_is_named_in_full(
    item: dict[str, Any], expected: tuple[str, str, str]
) -> None:
    assert as_triple(solved(item, max_arms=2)) == expected
    with pytest.raises(AllocError) as raised:
        problem_of(item) if expected[0] != "too_large" else decode_request(0, item, False, 2)
    assert as_triple(raised.value) == expected


@pytest.mark.parametrize(
    ("item", "quantity"),
    [
        (request(load={"mass": 1e308, "inertia": INERTIA,
                       "acceleration": {"linear": [0, 0, 1e10]}}), "required_wrench"),
        (request(internal_wrench=[1e308, 0, 0, 0, 0, 0, 1e308, 0, 0, 0, 0, 0]), "wrenches"),
        (request(required_wrench={"force": [0, 0, 0], "torque": [1e308, 0, 0]}), "cost"),
        (with_arm(0, grapple={"position": [1e200, 0, 0]}), "distribution"),
    ],
)  # fmt: skip
def test_an_out_of_range_refusal_names_the_quantity_that_overflowed(
    item: dict[str, Any], quantity: str
) -> None:
    error = solved(item)
    assert isinstance(error, OutOfRange)
    assert error.quantity == quantity


def test_the_arm_cap_is_a_too_large_error() -> None:
    error = solved(request(arms=[*BASE["arms"], {"name": "c", "grapple": {}}]), max_arms=2)
    assert isinstance(error, TooLarge)


def kernel_refusal(item: dict[str, Any], row: str, field: int, arm: int = 0) -> AllocError:
    """The error for `item` with an infinity in one field of its load row or arm `arm`'s row,
    as the real request kernel refuses it."""
    entry, load_row, arm_rows = decode_request(0, item, False, 16)
    loads = np.array(load_row, dtype=float).reshape(1, kernel.LOAD_FIELDS)
    arms = np.array(arm_rows, dtype=float).reshape(-1, kernel.ARM_FIELDS)
    (loads[0] if row == "load" else arms[arm])[field] = math.inf
    _, summary = solve_packed(loads, arms, np.array([0, arms.shape[0]], dtype=np.int64))
    expected = kernel.NON_FINITE_LOAD if row == "load" else kernel.NON_FINITE_ARM
    assert int(summary[0, kernel.OUT_STATUS]) == expected
    return refusal(entry, arms, summary[0])


FINITE = "numbers must be finite"


@pytest.mark.parametrize(
    ("field", "message", "pointer"),
    [
        (kernel.LOAD_POSITION, FINITE, "/load/pose/position"),
        (kernel.LOAD_POSITION + 2, FINITE, "/load/pose/position"),
        (kernel.LOAD_QUATERNION + 3, FINITE, "/load/pose/orientation"),
        (kernel.LOAD_COM + 1, FINITE, "/load/com"),
        (kernel.LOAD_VELOCITY, FINITE, "/load/twist/linear"),
        (kernel.LOAD_ANGULAR_VELOCITY + 2, FINITE, "/load/twist/angular"),
        (kernel.LOAD_ACCELERATION + 1, FINITE, "/load/acceleration/linear"),
        (kernel.LOAD_ANGULAR_ACCELERATION, FINITE, "/load/acceleration/angular"),
        (kernel.LOAD_MASS, "mass must be a finite number > 0 [kg]", "/load/mass"),
        (kernel.LOAD_INERTIA + 4, "inertia about the CoM must be finite", "/load/inertia"),
        (kernel.LOAD_GRAVITY + 2, FINITE, "/gravity"),
        (kernel.LOAD_TASK_WRENCH + 2, FINITE, "/task_wrench/force"),
        (kernel.LOAD_TASK_WRENCH + 5, FINITE, "/task_wrench/torque"),
        (kernel.LOAD_REQUIRED_WRENCH, FINITE, "/required_wrench/force"),
        (kernel.LOAD_REQUIRED_WRENCH + 4, FINITE, "/required_wrench/torque"),
    ],
)
def test_a_non_finite_load_field_is_named_by_its_pointer(
    field: int, message: str, pointer: str
) -> None:
    error = kernel_refusal(request(), "load", field)
    assert isinstance(error, InvalidRequest)
    assert as_triple(error) == ("invalid_request", message, pointer)


@pytest.mark.parametrize(
    ("cost", "field", "message", "pointer"),
    [
        (None, kernel.ARM_POSITION + 1, FINITE, "/arms/1/grapple/position"),
        (None, kernel.ARM_QUATERNION, FINITE, "/arms/1/grapple/orientation"),
        (None, kernel.ARM_QUATERNION + 3, FINITE, "/arms/1/grapple/orientation"),
        ({"weight": 2.0}, kernel.ARM_COST, "weight must be a finite number > 0",
         "/arms/1/cost/weight"),
        ({"diagonal": [1, 2, 3, 4, 5, 6]}, kernel.ARM_COST + 35, FINITE, "/arms/1/cost/diagonal"),
        ({"matrix": EYE6}, kernel.ARM_COST + 1, "cost matrix must be finite",
         "/arms/1/cost/matrix"),
        (None, kernel.ARM_COST, "cost matrix must be finite", "/arms/1/cost/matrix"),
        (None, kernel.ARM_INTERNAL + 5, FINITE, "/internal_wrench"),
    ],
)  # fmt: skip
def test_a_non_finite_arm_field_is_named_by_its_pointer(
    cost: dict[str, Any] | None, field: int, message: str, pointer: str
) -> None:
    item = request() if cost is None else with_arm(1, cost=cost)
    error = kernel_refusal(item, "arm", field, arm=1)
    assert as_triple(error) == ("invalid_request", message, pointer)


@pytest.mark.parametrize(
    ("cost", "message", "pointer"),
    [
        ({"weight": 2.0}, "weight must be a finite number > 0", "/arms/0/cost/weight"),
        ({"diagonal": [1, 2, 3, 4, 5, 6]}, "every diagonal entry must be > 0",
         "/arms/0/cost/diagonal"),
        (None, "cost matrix must be symmetric positive definite", "/arms/0/cost/matrix"),
    ],
)  # fmt: skip
def test_a_cost_the_kernel_finds_not_spd_is_named_by_its_form(
    cost: dict[str, Any] | None, message: str, pointer: str
) -> None:
    """The schema refuses a weight or diagonal ≤ 0 before the kernel; a row that reaches it
    anyway (a library caller's rows) is named in the form the request stated."""
    item = request() if cost is None else with_arm(0, cost=cost)
    entry, load_row, arm_rows = decode_request(0, item, False, 16)
    loads = np.array(load_row, dtype=float).reshape(1, kernel.LOAD_FIELDS)
    arms = np.array(arm_rows, dtype=float).reshape(-1, kernel.ARM_FIELDS)
    arms[0, kernel.ARM_COST] = -1.0
    _, summary = solve_packed(loads, arms, np.array([0, 2], dtype=np.int64))
    assert int(summary[0, kernel.OUT_STATUS]) == kernel.COST_NOT_SPD
    assert as_triple(refusal(entry, arms, summary[0])) == ("invalid_request", message, pointer)


def test_a_mass_the_kernel_finds_not_positive_is_named() -> None:
    entry, load_row, arm_rows = decode_request(0, request(), False, 16)
    loads = np.array(load_row, dtype=float).reshape(1, kernel.LOAD_FIELDS)
    arms = np.array(arm_rows, dtype=float).reshape(-1, kernel.ARM_FIELDS)
    loads[0, kernel.LOAD_MASS] = 0.0
    _, summary = solve_packed(loads, arms, np.array([0, 2], dtype=np.int64))
    assert int(summary[0, kernel.OUT_STATUS]) == kernel.MASS_NOT_POSITIVE
    assert as_triple(refusal(entry, arms, summary[0])) == (
        "invalid_request",
        "mass must be a finite number > 0 [kg]",
        "/load/mass",
    )


def test_an_unknown_kernel_status_is_an_internal_error_naming_it() -> None:
    entry, _, arm_rows = decode_request(0, request(), False, 16)
    summary_row = np.zeros(kernel.OUT_FIELDS)
    summary_row[kernel.OUT_STATUS] = 99
    error = refusal(entry, np.array(arm_rows).reshape(-1, kernel.ARM_FIELDS), summary_row)
    assert isinstance(error, InternalError)
    assert error.message == "the request kernel returned an unknown status 99"


@pytest.mark.parametrize(
    ("quantity", "given_h", "pointer"),
    [("distribution", False, "/arms"), ("distribution", True, "/arms"),
     ("wrenches", False, "/load"), ("wrenches", True, "/required_wrench"),
     ("cost", True, "/required_wrench")],
)  # fmt: skip
def test_an_out_of_range_error_from_the_core_is_pointed_at_its_cause(
    quantity: str, given_h: bool, pointer: str
) -> None:
    error = locate_out_of_range(OutOfRange("too big", quantity), given_h)
    assert (error.path, error.message, error.quantity) == (pointer, "too big", quantity)
    kept = locate_out_of_range(OutOfRange("too big", quantity, "/somewhere"), given_h)
    assert kept.path == "/somewhere"


def test_a_number_beyond_float64_fails_its_own_item_only() -> None:
    """A 400-digit integer cannot be packed: that item is refused, and each other item of the
    batch gets its own answer or its own error, in order."""
    huge = request(required_wrench={"force": [10**400, 0, 0], "torque": [0, 0, 0]})
    twice = with_arm(1, name="a")
    good = request(required_wrench=GIVEN_H)
    results = solve_items([huge, twice, good, huge], False, 16)
    assert len(results) == 4
    assert as_triple(results[0]) == (
        "invalid_request",
        "numbers must be finite and within the float64 range",
        None,
    )
    assert as_triple(results[1]) == ("invalid_request", "arm name 'a' is used twice",
                                     "/arms/1/name")  # fmt: skip
    reply = results[2]
    assert isinstance(reply, dict) and reply["status"] == "optimal"
    assert [arm["force"] for arm in reply["arms"]] == [[0.0, 0.0, 10.0], [0.0, 0.0, 10.0]]
    assert as_triple(results[3]) == as_triple(results[0])
    timed = request(required_wrench=GIVEN_H, options={"deadline_ms": 5})
    late = solve_items([huge, timed], False, 16, time.monotonic() - 10.0)[1]
    assert isinstance(late, SolverFailed) and late.path == "/options/deadline_ms"
    assert late.message.startswith("deadline of 5 ms exceeded before solving (")
    with pytest.raises(InvalidRequest) as raised:
        problem_of(huge)
    assert as_triple(raised.value) == as_triple(results[0])


def test_refusals_in_one_batch_leave_the_other_requests_answered() -> None:
    """One kernel call for the whole batch: a refused request (of each kind the kernel
    refuses) is refused alone, and every request after it is still solved."""
    good = request(required_wrench=GIVEN_H)
    refused = [
        request(load={"mass": 2.0, "inertia": INERTIA, "pose": {"orientation": [0, 0, 0, 0.5]}}),
        with_arm(1, grapple={"position": [0, 0, 0], "orientation": [0, 0, 0, 0.5]}),
        request(load={"mass": 2.0, "inertia": [[1, 0, 0], [0, -1, 0], [0, 0, 1]]}),
        with_arm(1, cost={"matrix": NOT_SPD}),
        request(internal_wrench=[1e308, 0, 0, 0, 0, 0, 1e308, 0, 0, 0, 0, 0]),
        with_arm(0, grapple={"position": [1e200, 0, 0]}),
        request(load={"mass": 1e308, "inertia": INERTIA, "acceleration": {"linear": [0, 0, 1e10]}}),
        request(required_wrench={"force": [0, 0, 0], "torque": [1e308, 0, 0]}),
        HUGE_INVERSE,
    ]
    batch = [item for bad in refused for item in (bad, good)]
    results = solve_items(batch, False, 16)
    alone = solve_items([good], False, 16)[0]
    for index, (item, result) in enumerate(zip(batch, results, strict=True)):
        if index % 2:
            assert result == alone, index
        else:
            assert as_triple(result) == as_triple(solved(item)), index


def test_the_kernel_reads_the_internal_wrench_only_when_the_load_row_says_so() -> None:
    """Arm rows whose internal-wrench fields hold numbers, with the load row's flag off: the
    kernel answers as without them (the flag, not the fields, says whether a squeeze is given)."""
    _, load_row, arm_rows = decode_request(0, request(required_wrench=GIVEN_H), False, 16)
    loads = np.array(load_row, dtype=float).reshape(1, kernel.LOAD_FIELDS)
    arms = np.array(arm_rows, dtype=float).reshape(-1, kernel.ARM_FIELDS)
    starts = np.array([0, 2], dtype=np.int64)
    plain, _ = solve_packed(loads, arms, starts)
    assert loads[0, kernel.LOAD_HAS_INTERNAL] == 0.0
    arms[:, kernel.ARM_INTERNAL : kernel.ARM_INTERNAL + 6] = 5.0
    filled, _ = solve_packed(loads, arms, starts)
    wrench = slice(kernel.ARM_OUT_WRENCH, kernel.ARM_OUT_WRENCH + 6)
    assert filled[:, wrench].tobytes() == plain[:, wrench].tobytes()
    loads[0, kernel.LOAD_HAS_INTERNAL] = 1.0
    squeezed, _ = solve_packed(loads, arms, starts)
    assert not np.array_equal(squeezed[:, wrench], plain[:, wrench])


def test_a_light_load_is_solved_and_a_singular_grasp_names_no_arm() -> None:
    """A mass below 1 kg is a mass like any other; M singular is the whole grasp's fault, so
    the kernel names no arm and no field for it."""
    light = solved(request(load={"mass": 0.25, "inertia": INERTIA}))
    assert isinstance(light, dict) and light["status"] == "optimal", light
    lift = sum(arm["force"][2] for arm in light["arms"])
    assert lift == pytest.approx(-0.25 * STANDARD_GRAVITY_IN_TASK[2], rel=1e-12)
    far = request()
    far["arms"][0]["grapple"]["position"] = [1e10, 0.0, 0.0]
    far["arms"][1]["grapple"]["position"] = [1e10, 1.0, 0.0]  # M's diagonal > 0, no factor
    for item in (with_arm(0, grapple={"position": [1e200, 0, 0]}), far):
        _, load_row, arm_rows = decode_request(0, item, False, 16)
        loads = np.array(load_row, dtype=float).reshape(1, kernel.LOAD_FIELDS)
        arms = np.array(arm_rows, dtype=float).reshape(-1, kernel.ARM_FIELDS)
        _, summary = solve_packed(loads, arms, np.array([0, 2], dtype=np.int64))
        assert int(summary[0, kernel.OUT_STATUS]) == kernel.DISTRIBUTION_SINGULAR
        status_arm_and_field = (
            summary[0, kernel.OUT_STATUS_ARM],
            summary[0, kernel.OUT_STATUS_FIELD],
        )
        assert status_arm_and_field == (-1, -1)
