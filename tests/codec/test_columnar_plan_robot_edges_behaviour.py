"""Edges of the columnar, plan and robot codecs that the other codec tests leave open.

Columnar (``.npz``) payloads in-process through `handle_columnar`: integer arrays taken as real
numbers (the answer equals the float payload's, also where int64 would wrap), a complex array
refused by name, a load state's inertia that is not SPD named, grapple positions of the wrong
shape named before the load state, a compressed payload answered as the stored one, a
decompose payload's measured wrenches of the wrong shape named, the status array's dtype.
Plans through `plan_operation`: the load's inertia refused at its pointer, the CoM's default
the origin, waypoint ends other than the default kept, the cross-check's largest difference a
number, a plan of one sample with arm limits, a sample count beyond float range. Robots
through `solve_operation`: a robot base's orientation that is not a unit quaternion refused at
its pointer; an effort limit binding on the second of two robot groups when effort limits are
the request's only limits.

Oracles: numpy (the same payload in float64), the same request in its explicit form,
Pinocchio's ``rnea`` with the external force (`tests.robots.scenes`).
"""

from __future__ import annotations

import copy
import io
from typing import Any

import numpy as np
import pytest

from allocsvc.codec import columnar
from allocsvc.codec.motion import MAX_SAMPLES
from allocsvc.codec.npz import ColumnarError, npz_bytes
from allocsvc.codec.operations import OperationContext, plan_operation, solve_operation
from allocsvc.errors import AllocError
from allocsvc.robots import named_model
from tests.robots.scenes import arm_pose, grapple_in_task, rnea_with_fext, two_ur5_box

from .test_columnar_behaviour import _answer, _error

pytestmark = pytest.mark.fast

K, N = 3, 2
RNG = np.random.default_rng(23)
POSITIONS = RNG.normal(size=(K, N, 3))
COM = RNG.normal(size=(K, 3))
WRENCH = RNG.normal(size=(K, 6))


def _outcome(operation: str, arrays: dict[str, np.ndarray]) -> columnar.ColumnarOutcome:
    return columnar.handle_columnar(operation, bytes(npz_bytes(arrays)), 10, 10)


def test_integer_arrays_are_real_numbers_and_answer_as_their_float_values() -> None:
    positions = np.rint(POSITIONS * 10).astype(np.int64)
    wrench = np.rint(WRENCH * 10).astype(np.int32)
    as_ints = _answer(
        _outcome("solve", {"grapple_positions": positions, "com": COM, "required_wrench": wrench})
    )
    as_floats = _answer(
        _outcome(
            "solve",
            {
                "grapple_positions": positions.astype(float),
                "com": COM,
                "required_wrench": wrench.astype(float),
            },
        )
    )
    assert list(as_ints) == list(as_floats)
    for name, array in as_floats.items():
        np.testing.assert_array_equal(as_ints[name], array)


def test_a_complex_array_is_refused_by_name() -> None:
    error = _error(
        _outcome(
            "solve",
            {
                "grapple_positions": POSITIONS,
                "com": COM.astype(np.complex128),
                "required_wrench": WRENCH,
            },
        )
    )
    assert error == {
        "code": "invalid_request",
        "message": "com must hold real numbers, not complex128",
        "path": "/com",
    }


def test_a_load_state_inertia_that_is_not_spd_is_named_with_its_problem() -> None:
    inertia = np.tile(np.eye(3), (K, 1, 1))
    inertia[1, 2, 2] = -1.0
    error = _error(
        _outcome(
            "solve",
            {"grapple_positions": POSITIONS, "com": COM, "mass": np.ones(K), "inertia": inertia},
        )
    )
    assert error == {
        "code": "invalid_request",
        "message": "problem 1: inertia must be symmetric positive definite",
        "path": "/inertia",
    }


def test_a_decompose_payload_s_measured_wrenches_of_the_wrong_shape_are_named() -> None:
    error = _error(
        _outcome(
            "decompose",
            {"grapple_positions": POSITIONS, "com": COM, "measured": np.zeros((K, N, 5))},
        )
    )
    assert error == {
        "code": "invalid_request",
        "message": f"measured must have shape (K, n, 6) = ({K}, {N}, 6), not ({K}, {N}, 5)",
        "path": "/measured",
    }


@pytest.mark.parametrize("positions", [np.array(1.0), np.ones(3), np.ones((2, 3))])
@pytest.mark.parametrize("mass", [np.ones(1), np.ones(0), np.array(2.0)])
def test_grapple_positions_of_the_wrong_shape_are_named_before_the_load_state(
    positions: np.ndarray, mass: np.ndarray
) -> None:
    """A library caller's `solve_columnar` with the load state: no K to shape the load state
    by, so grapple_positions is refused (the mass was named, or a ValueError came out)."""
    with pytest.raises(ColumnarError) as raised:
        columnar.solve_columnar(
            {"grapple_positions": positions, "com": np.zeros(3), "mass": mass}, 10, 10
        )
    shape = (1,) if positions.ndim == 0 else positions.shape
    assert (str(raised.value), raised.value.array) == (
        f"grapple_positions must have shape (K, n, 3) with n >= 1, not {shape}",
        "grapple_positions",
    )


def test_a_compressed_payload_within_its_bound_answers_as_the_stored_one() -> None:
    arrays = {"grapple_positions": POSITIONS, "com": COM, "required_wrench": WRENCH}
    stream = io.BytesIO()
    np.savez_compressed(stream, **arrays)  # type: ignore[arg-type]
    compressed = columnar.handle_columnar("solve", stream.getvalue(), 10, 10)
    stored = _answer(_outcome("solve", arrays))
    answer = _answer(compressed)
    assert list(answer) == list(stored)
    for name, array in stored.items():
        np.testing.assert_array_equal(answer[name], array)


def test_the_status_array_is_made_in_its_own_dtype() -> None:
    status = columnar.problem_status(WRENCH, np.array([0.0, 1.0, 0.0]))
    assert status.dtype == columnar.STATUS_DTYPE
    assert status.tolist() == [0, 1, 0]


INERTIA = [[0.1, 0.0, 0.0], [0.0, 0.2, 0.0], [0.0, 0.0, 0.3]]
WAYPOINTS = [
    {"t": 0.0, "pose": {"position": [0.0, 0.0, 1.0]}},
    {"t": 0.5, "pose": {"position": [0.2, 0.1, 1.1]}},
    {"t": 1.0, "pose": {"position": [0.3, 0.0, 1.0]}},
]


def _plan(load: dict[str, Any] | None = None, **trajectory: Any) -> dict[str, Any]:
    return {
        "load": {"mass": 3.0, "inertia": INERTIA, **(load or {})},
        "arms": [
            {
                "name": "a",
                "grapple": {"position": [0.3, 0.1, 0.0]},
                "cost": {"diagonal": [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]},
            },
            {
                "name": "b",
                "grapple": {"position": [-0.3, 0.0, 0.1]},
                "cost": {"diagonal": [2.0, 1.0, 1.0, 3.0, 1.0, 2.0]},
            },
        ],
        "trajectory": {"waypoints": copy.deepcopy(WAYPOINTS), "rate": 10, **trajectory},
    }


def _planned(request: dict[str, Any], context: OperationContext | None = None) -> dict[str, Any]:
    return plan_operation(copy.deepcopy(request), context or OperationContext())


def _refusal(request: dict[str, Any]) -> tuple[str, str, str | None]:
    with pytest.raises(AllocError) as caught:
        _planned(request)
    return caught.value.code, caught.value.message, caught.value.path


def test_a_plan_s_inertia_that_is_not_spd_is_refused_at_its_pointer() -> None:
    inertia = [[0.1, 0.0, 0.0], [0.0, 0.2, 0.0], [0.0, 0.0, -0.3]]
    code, _, path = _refusal(_plan({"inertia": inertia}))
    assert (code, path) == ("invalid_request", "/load/inertia")


def test_a_plan_s_com_defaults_to_the_load_frame_s_origin() -> None:
    implicit = _planned(_plan())
    explicit = _planned(_plan({"com": [0.0, 0.0, 0.0]}))
    assert implicit == explicit
    moved = _planned(_plan({"com": [0.1, 0.0, 0.0]}))
    assert moved["arms"] != implicit["arms"]


def test_a_plan_s_waypoint_ends_are_kept_as_given() -> None:
    rest, free = _planned(_plan()), _planned(_plan(ends="free"))
    assert (rest["trajectory"]["ends"], free["trajectory"]["ends"]) == ("rest", "free")
    assert rest["arms"] != free["arms"]  # the load starts moving: other wrenches at t = 0


def test_a_plan_s_cross_check_reports_its_largest_difference() -> None:
    reply = _planned(_plan(), OperationContext(single=True, cross_check_single=True))
    check = reply["cross_check"]
    assert check["agrees"] is True
    assert isinstance(check["max_abs_diff"], float)
    assert 0.0 <= check["max_abs_diff"] <= check["tolerance"]


def _solved(request: dict[str, Any]) -> dict[str, Any]:
    return solve_operation(copy.deepcopy(request), OperationContext())


def test_a_robot_base_orientation_that_is_not_a_unit_quaternion_is_refused_at_it() -> None:
    request = two_ur5_box()
    base = request["arms"][1]["robot"].setdefault("base", {})
    base["orientation"] = [0.0, 0.0, 0.5, 0.5]
    with pytest.raises(AllocError) as caught:
        _solved(request)
    assert (caught.value.code, caught.value.path) == (
        "invalid_request",
        "/arms/1/robot/base/orientation",
    )


def test_an_effort_limit_binds_on_the_second_of_two_robot_groups() -> None:
    """A UR5 beside a Panda (two models: two groups), the Panda's limits the request's only
    limits and one of them broken at the closed form: the answer keeps the Panda within it,
    its torques are Pinocchio's rnea under the answer's wrench."""
    request = two_ur5_box()
    panda = named_model("panda")
    robot = request["arms"][1]["robot"]
    robot.clear()
    robot.update(
        {
            "model": "panda",
            "q": [0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8, 0.02, 0.02],
            "effort_limit": [None] * panda.nv,
        }
    )
    plain = _solved(request)
    assert plain["method"] == "closed_form"
    tau = np.array(plain["arms"][1]["joint_torques"])
    joint = int(np.argmax(np.abs(tau)))
    limit: list[float | None] = [None] * panda.nv
    limit[joint] = 0.9 * abs(float(tau[joint]))
    robot["effort_limit"] = limit
    reply = _solved(request)
    assert reply["status"] == "optimal" and reply["method"] != "closed_form"
    side = "max" if tau[joint] > 0 else "min"
    assert reply["active_limits"][1]["limits"] == [f"effort:{panda.joint_names[joint]}:{side}"]
    arm = request["arms"][1]
    answer = reply["arms"][1]
    expected = rnea_with_fext(
        "panda",
        np.array(robot["q"], dtype=float),
        np.zeros(panda.nv),
        np.zeros(panda.nv),
        arm_pose(arm, "base"),
        np.array([0.0, 0.0, -9.81]),
        grapple_in_task(request, arm).translation,
        np.array([*answer["force"], *answer["torque"]]),
    )
    np.testing.assert_allclose(answer["joint_torques"], expected, rtol=0, atol=1e-8)
    assert abs(expected[joint]) <= limit[joint] * (1 + 1e-6)


def test_a_decompose_payload_of_integers_answers_as_its_float_values() -> None:
    """measured − nominal in float64: 2⁶² − (−2⁶²) = 2⁶³ (int64 arithmetic would wrap)."""
    measured = np.full((K, N, 6), 2**62, dtype=np.int64)
    arrays = {
        "grapple_positions": POSITIONS,
        "com": COM,
        "measured": measured,
        "nominal": -measured,
    }
    as_ints = _answer(_outcome("decompose", arrays))
    as_floats = _answer(
        _outcome(
            "decompose",
            {**arrays, "measured": measured.astype(float), "nominal": -measured.astype(float)},
        )
    )
    for name, array in as_floats.items():
        np.testing.assert_array_equal(as_ints[name], array)


def test_a_one_sample_plan_with_arm_limits_answers() -> None:
    """The limits are checked at the first sample before any work: a plan of one sample has
    only that one."""
    request = _plan()
    request["trajectory"] = {"samples": [{"t": 0.0, "pose": {"position": [0.0, 0.0, 1.0]}}]}
    request["arms"][1]["limits"] = {"frame": "task", "force_max": [100.0, 100.0, 100.0]}
    reply = _planned(request)
    assert reply["status"] == "optimal"
    assert len(reply["arms"][1]["samples"]) == 1


@pytest.mark.parametrize("times", [[0.0, 1e300], [0.0, 0.9e300, 1e300]])
def test_a_sample_count_beyond_float_range_is_refused_as_such(times: list[float]) -> None:
    """(t_end − t_0) · rate overflows to inf: refused as too large, the estimate said as inf."""
    request = _plan()
    request["trajectory"] = {
        "waypoints": [{"t": t, "pose": {"position": [0.0, 0.0, 1.0]}} for t in times],
        "rate": 1e9,
    }
    assert _refusal(request) == (
        "too_large",
        f"about inf samples (1e+300 s at 1e+09 Hz) exceed the cap of {MAX_SAMPLES}",
        "/trajectory/rate",
    )
