"""The ``limits`` object on the wire: frames from the geometry, JSON Pointers to bad values."""

from __future__ import annotations

import copy
import json
from typing import Any

import numpy as np
import pytest

from allocsvc.codec.dispatch import handle_payload
from allocsvc.codec.geometry import decode_geometry
from allocsvc.codec.limits import decode_arm_limits
from allocsvc.codec.operations import OperationContext
from allocsvc.codec.solve import problem_of
from allocsvc.errors import InvalidRequest

QUARTER_TURN_X = [0.7071067811865476, 0.0, 0.0, 0.7071067811865476]
QUARTER_TURN_Z = [0.0, 0.0, 0.7071067811865476, 0.7071067811865476]

REQUEST: dict[str, Any] = {
    "load": {
        "mass": 10.0,
        "inertia": [[0.1, 0, 0], [0, 0.1, 0], [0, 0, 0.1]],
        "pose": {"position": [1.0, 2.0, 0.5], "orientation": QUARTER_TURN_Z},
    },
    "arms": [
        {
            "name": "left",
            "grapple": {"position": [0, 0.2, 0], "orientation": QUARTER_TURN_X},
            "limits": {"friction": {"mu": 0.5}},
        },
        {
            "name": "right",
            "grapple": {
                "position": [0, -0.2, 0],
                "orientation": [-0.7071067811865476, 0, 0, 0.7071067811865476],
            },
            "limits": {"friction": {"mu": 0.5}},
        },
    ],
}


def _solve(request: dict[str, Any]) -> tuple[bool, dict[str, Any]]:
    outcome = handle_payload("solve", json.dumps(request).encode(), OperationContext())
    return outcome.ok, json.loads(outcome.body)


def test_frames_come_from_the_geometry() -> None:
    """The limits' axes are the grapple's, the load's or the task's, as Pinocchio composes them."""
    geometry = decode_geometry(REQUEST, need_dynamics=True)
    grapple = geometry.transforms_grapple_to_task[0].rotation
    load = geometry.load.transform_load_to_task.rotation
    for frame, expected in (("grapple", grapple), ("load", load), ("task", np.eye(3))):
        limits = decode_arm_limits(
            {"frame": frame, "force_max": [1, None, 3]}, grapple, load, "/arms/0/limits"
        )
        assert limits is not None
        np.testing.assert_allclose(limits.rotation_frame_to_task, expected, atol=1e-15)
        np.testing.assert_allclose(limits.rotation_grapple_to_task, grapple, atol=1e-15)
        assert limits.force_max is not None and np.isinf(limits.force_max[1])
    assert decode_arm_limits(None, grapple, load, "/arms/0/limits") is None
    # The solve path's rotations (from the request kernel) are the same axes.
    problem, _ = problem_of(REQUEST)
    assert problem.limits is not None
    for index, arm_limits in enumerate(problem.limits):
        assert arm_limits is not None
        np.testing.assert_allclose(
            arm_limits.rotation_grapple_to_task,
            geometry.transforms_grapple_to_task[index].rotation,
            atol=1e-14,
        )


def test_squeezing_grasp_reply_shows_the_active_cone() -> None:
    ok, reply = _solve(REQUEST)
    assert ok and reply["status"] == "optimal" and reply["method"] == "clarabel_socp"
    assert reply["active_limits"] == [
        {"name": "left", "limits": ["friction_cone"]},
        {"name": "right", "limits": ["friction_cone"]},
    ]
    # Each arm lifts half the weight through friction, so it squeezes with f_n = W/(2μ) = W.
    weight = 10.0 * 9.81
    for arm in reply["arms"]:
        assert arm["force"][2] == pytest.approx(weight / 2, rel=1e-9)
        assert abs(arm["force"][0] ** 2 + arm["force"][1] ** 2) ** 0.5 == pytest.approx(
            weight, rel=1e-7
        )


@pytest.mark.parametrize(
    ("limits", "pointer"),
    [
        ({"force_min": [0, 0, 5], "force_max": [1, 1, 4]}, "/arms/1/limits/force_max/2"),
        ({"torque_min": [1, 0, 0], "torque_max": [0, 1, 1]}, "/arms/1/limits/torque_max/0"),
        ({"friction": {"mu": -0.5}}, "/arms/1/limits/friction/mu"),
        (
            {"friction": {"mu": 0.5, "facets": 2, "model": "pyramid"}},
            "/arms/1/limits/friction/facets",
        ),
        (
            {"friction": {"mu": 0.5, "normal_min": 10, "normal_max": 5}},
            "/arms/1/limits/friction/normal_max",
        ),
        ({"friction": {"mu": 0.5, "torsion_mu": -0.01}}, "/arms/1/limits/friction/torsion_mu"),
        ({"force_norm_max": -1}, "/arms/1/limits/force_norm_max"),
        ({"frame": "world"}, "/arms/1/limits/frame"),
        ({"force_max": [1, 2]}, "/arms/1/limits/force_max"),
        ({"friction": {"normal_min": 1}}, "/arms/1/limits/friction/mu"),
    ],
)
def test_bad_values_get_a_json_pointer(limits: dict[str, Any], pointer: str) -> None:
    request = copy.deepcopy(REQUEST)
    request["arms"][1]["limits"] = limits
    ok, reply = _solve(request)
    assert not ok
    assert reply["error"]["code"] == "invalid_request"
    assert reply["error"]["path"] == pointer, reply


def test_decoder_alone_reports_pointers_for_what_a_schema_may_miss() -> None:
    identity = np.eye(3)
    with pytest.raises(InvalidRequest) as error:
        decode_arm_limits({"force_max": [1, float("nan"), 3]}, identity, identity, "/arms/0/limits")
    assert error.value.path == "/arms/0/limits/force_max/1"
    with pytest.raises(InvalidRequest) as error:
        decode_arm_limits(
            {"friction": {"mu": 0.5, "facets": 3.5}}, identity, identity, "/arms/0/limits"
        )
    assert error.value.path == "/arms/0/limits/friction/facets"


def test_method_closed_form_with_limits_is_refused() -> None:
    request = copy.deepcopy(REQUEST)
    request["options"] = {"method": "closed_form"}
    ok, reply = _solve(request)
    assert not ok and reply["error"]["path"] == "/options/method"
