"""Limits through the codec at their edges: a bound without nulls that is not a finite float,
a torque bounded on both sides in the wrong order, a squeeze on the rows route, and the rows
route's accuracy warning.

The oracles: the refusal `parse_limits` states for each component (message and pointer), the
order rule of `ArmLimits` (min ≤ max per component), the general route (`allocate` with the
same limits, reached by asking for a cross-check) for the same optimum, and the warning's
relative residual as docs/design.md defines it: max|B·φ − h| / max|h|, from the reply itself.
"""

from __future__ import annotations

import copy
import math
from typing import Any

import numpy as np
import pytest

from allocsvc.codec.limits import parse_limits, request_limit_spec
from allocsvc.codec.solve import solve_items
from allocsvc.errors import InvalidRequest
from tests.robots.scenes import two_ur5_box

from .test_solve_routes_behaviour import ill

PATH = "/arms/0/limits"


def wrench(arm: dict[str, Any]) -> list[float]:
    """An arm's reply as [f; t]."""
    return [*arm["force"], *arm["torque"]]


@pytest.mark.parametrize(
    ("limits", "message", "pointer"),
    [({"force_max": [1.0, math.inf, 2.0]}, "force_max[1] must be finite", "/force_max/1"),
     ({"torque_min": [True, 1.0, 1.0]}, "torque_min[0] must be a number", "/torque_min/0"),
     ({"force_min": [1.0, 2.0, "3"]}, "force_min[2] must be a number", "/force_min/2")],
    ids=["inf", "bool", "string"],
)  # fmt: skip
def test_a_bound_without_nulls_is_checked_component_by_component(
    limits: dict[str, Any], message: str, pointer: str
) -> None:
    """A library caller's bound of three non-null components that are not all finite floats:
    the component is named (the schema in front of the service refuses these earlier)."""
    with pytest.raises(InvalidRequest) as raised:
        parse_limits(limits, PATH)
    assert (raised.value.message, raised.value.path) == (message, PATH + pointer)


def test_integer_bounds_are_read_as_floats() -> None:
    parsed = parse_limits({"force_max": [1, 2, 3]}, PATH)
    assert parsed.bounds[1] == [1.0, 2.0, 3.0]
    assert all(type(v) is float for v in parsed.bounds[1])


def test_a_torque_bounded_on_both_sides_is_checked_for_its_order() -> None:
    """Only the torque bounded below and above: the order check runs, and min > max is
    refused at the component (the force's one-sided bound is fine)."""
    limits = {"force_max": [1.0, 1.0, 1.0], "torque_min": [2.0, -1.0, -1.0],
              "torque_max": [0.5, 1.0, 1.0]}  # fmt: skip
    spec = request_limit_spec([limits])
    assert spec.error is not None
    assert (spec.error.message, spec.error.path) == (
        "torque_max[0] (0.5) is below torque_min[0] (2)",
        "/arms/0/limits/torque_max/0",
    )
    fine = request_limit_spec([dict(limits, torque_min=[-2.0, -1.0, -1.0])])
    assert fine.error is None


SQUEEZED: dict[str, Any] = {
    "required_wrench": {"force": [0.0, 0.0, 20.0], "torque": [0.0, 0.0, 0.0]},
    "load": {},
    "arms": [
        {"name": "a", "grapple": {"position": [0.3, 0.1, 0.0]},
         "limits": {"frame": "task", "force_max": [None, None, 4.0]}},
        {"name": "b", "grapple": {"position": [-0.3, 0.0, 0.1]}},
    ],
    "internal_wrench": [5.0, 1.0, 0.0, 0.0, 0.5, 0.0, -5.0, -1.0, 0.0, 0.0, -0.5, 0.0],
}  # fmt: skip


def test_a_commanded_squeeze_is_kept_on_the_rows_route() -> None:
    """Arm a may lift at most 4 N and the request commands a squeeze: the rows route (method
    auto, no cross-check) answers with the general route's optimum, squeeze included."""
    [rows] = solve_items([copy.deepcopy(SQUEEZED)], False, 16)
    [general] = solve_items([dict(copy.deepcopy(SQUEEZED), options={"cross_check": True})],
                            False, 16)  # fmt: skip
    assert isinstance(rows, dict) and isinstance(general, dict)
    assert rows["method"] == general["method"] == "daqp"
    assert general["cross_check"]["agrees"]
    assert (
        rows["active_limits"]
        == general["active_limits"]
        == [
            {"name": "a", "limits": ["force_max.z"]},
            {"name": "b", "limits": []},
        ]
    )
    for arm, expected in zip(rows["arms"], general["arms"], strict=True):
        np.testing.assert_allclose(wrench(arm), wrench(expected), rtol=0, atol=1e-9)
    assert rows["arms"][0]["force"][2] == pytest.approx(4.0, abs=1e-9)
    assert rows["arms"][0]["force"][0] == pytest.approx(-rows["arms"][1]["force"][0], abs=1e-9)
    assert abs(rows["arms"][0]["force"][0]) > 1.0  # the squeeze along x is there


@pytest.mark.parametrize("options", [{}, {"cross_check": True}], ids=["rows", "allocated"])
def test_the_rows_routes_warning_states_the_relative_residual_of_its_reply(
    options: dict[str, Any],
) -> None:
    """An ill-conditioned limited request: its warning's relative residual is the reply's
    residual over max|h| of the reply's required wrench, as on every other route."""
    request = ill(True, **options)
    [reply] = solve_items([request], False, 16)
    assert isinstance(reply, dict)
    assert reply["required_wrench"] == request["required_wrench"]
    h = reply["required_wrench"]["force"] + reply["required_wrench"]["torque"]
    relative = reply["residual"] / max(abs(v) for v in h)
    assert relative > 0.0
    [warning] = reply["warnings"]
    assert warning["message"].endswith(f"; relative residual {relative:.3g}")


def test_a_commanded_squeeze_is_kept_on_a_robots_rows_route() -> None:
    """Two UR5s, the right one's shoulder-lift effort limited to 60 N m (its share of the
    12 kg box needs ≈ 69 N m), and a commanded squeeze along y: the robot kernel's rows
    (method auto, no cross-check) give the general route's optimum, squeeze included."""
    request = copy.deepcopy(two_ur5_box(mass=12.0))
    request["arms"][1]["robot"]["effort_limit"] = [150.0, 60.0, 150.0, 28.0, 28.0, 28.0]
    request["internal_wrench"] = [0.0, -6.0, 0.0, 0.0, 0.0, 0.0, 0.0, 6.0, 0.0, 0.0, 0.0, 0.0]
    [rows] = solve_items([copy.deepcopy(request)], False, 16)
    [general] = solve_items([dict(request, options={"cross_check": True})], False, 16)
    assert isinstance(rows, dict) and isinstance(general, dict)
    assert rows["method"] == general["method"] == "daqp"
    assert rows["arms"][1]["effort_ratio"] == pytest.approx(1.0, abs=1e-7)
    for arm, expected in zip(rows["arms"], general["arms"], strict=True):
        np.testing.assert_allclose(wrench(arm), wrench(expected), rtol=0, atol=1e-6)
    assert rows["arms"][0]["force"][1] - rows["arms"][1]["force"][1] < -6.0  # squeezed along y
