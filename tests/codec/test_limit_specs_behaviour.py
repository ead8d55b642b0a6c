"""A request's ``limits`` as the codec packs them: the refusals `parse_limits` owes past the
schema (message and pointer in full), the bounds-only shortcut against the general path, and
the surface pads' blocks per arm.

The oracle of the shortcut is the general path itself (`parse_limits` then `spec_row`): the
shortcut may only take bounds that path accepts unchanged, and must give its very row. The
pads' blocks are counted from `SURFACE_ROW_NAMES` (16 rows a pad).
"""

from __future__ import annotations

import copy
import math
from typing import Any

import numpy as np
import pytest

from allocsvc.allocation.limits.constraints import limit_constraints, spec_row
from allocsvc.allocation.limits.surface import SURFACE_ROW_NAMES
from allocsvc.codec import limits as codec_limits
from allocsvc.codec.limits import (
    _FRAME_CODES,
    arm_spec,
    decode_arm_limits,
    decode_limit_constraints,
    parse_limits,
    request_limit_spec,
)
from allocsvc.codec.solve import solve_items
from allocsvc.errors import InvalidRequest
from allocsvc.kernels import request_rows as kernel

PATH = "/arms/0/limits"


@pytest.mark.parametrize(
    ("limits", "message", "pointer"),
    [
        ({"friction": 5}, "friction must be an object", "/friction"),
        ({"friction": {}}, "missing required field(s): mu", "/friction/mu"),
        ({"friction": {"mu": 0.5, "model": "surface"}}, "a surface contact needs a patch",
         "/friction/patch"),
        ({"friction": {"mu": 0.5, "torsion_mu": True}}, "torsion_mu must be a number",
         "/friction/torsion_mu"),
        ({"friction": {"mu": 0.5, "torsion_mu": math.inf}}, "torsion_mu must be finite",
         "/friction/torsion_mu"),
        ({"friction": {"mu": "high"}}, "mu must be a number", "/friction/mu"),
        ({"friction": {"mu": 0.5, "normal_min": math.nan}}, "normal_min must be finite",
         "/friction/normal_min"),
        ({"friction": {"mu": 0.5, "normal_max": "x"}}, "normal_max must be a number",
         "/friction/normal_max"),
        ({"friction": {"mu": 0.5, "model": "surface",
                       "patch": {"half_length": "x", "half_width": 0.1}}},
         "half_length must be a number", "/friction/patch/half_length"),
        ({"frame": "world"}, "frame must be grapple, task or load", "/frame"),
        ({"force_norm_max": "x"}, "force_norm_max must be a number", "/force_norm_max"),
        ({"torque_norm_max": math.inf}, "torque_norm_max must be finite", "/torque_norm_max"),
        ({"force_norm_max": -1.0}, "force_norm_max must be a finite number > 0",
         "/force_norm_max"),
        ({"torque_norm_max": 0.0}, "torque_norm_max must be a finite number > 0",
         "/torque_norm_max"),
        ({"force_min": [5.0, 0.0, 0.0], "force_max": [1.0, 1.0, 1.0]},
         "force_max[0] (1) is below force_min[0] (5)", "/force_max/0"),
        (7, "limits must be an object", ""),
    ],
)  # fmt: skip
def test_parse_limits_names_what_the_schema_cannot_check(
    limits: Any, message: str, pointer: str
) -> None:
    with pytest.raises(InvalidRequest) as raised:
        parse_limits(limits, PATH)
    assert (raised.value.message, raised.value.path) == (message, PATH + pointer)


def test_a_surface_patch_keeps_its_half_sizes_and_defaults() -> None:
    parsed = parse_limits(
        {"friction": {"mu": 0.4, "model": "surface",
                      "patch": {"half_length": 0.05, "half_width": 0.02}}}, PATH,
    )  # fmt: skip
    assert parsed.friction == (0.4, 0.0, None, "surface", 4, None, 0.05, 0.02)
    parsed = parse_limits({"friction": {"mu": 0.4, "torsion_mu": 0.1, "normal_min": 2.0}}, PATH)
    assert parsed.friction == (0.4, 2.0, None, "cone", 4, 0.1, None, None)


BOXES = [
    {"force_max": [1.0, 2.0, None]},
    {"frame": "task", "force_min": [-1.0, None, -3.0]},
    {"frame": "load", "torque_max": [None, None, 0.5], "force_max": [4.0, 4.0, 4.0]},
    {"force_min": [-1.0, -1.0, -1.0], "torque_min": [-2.0, -2.0, -2.0], "torque_max": None},
    {"frame": "grapple", "force_max": [5.0, 5.0, 5.0], "torque_min": [-1.0, -1.0, -1.0]},
]


@pytest.mark.parametrize("limits", BOXES)
def test_bounds_only_limits_pack_as_the_general_path_packs_them(limits: dict[str, Any]) -> None:
    parsed = parse_limits(limits, PATH)
    general = spec_row(_FRAME_CODES[parsed.frame], parsed.bounds, parsed.force_norm_max,
                       parsed.torque_norm_max, parsed.friction)  # fmt: skip
    row, friction = arm_spec(limits, 0)
    assert friction is None
    assert row == general
    spec = request_limit_spec([None, limits])
    assert spec.error is None and not spec.has_cones
    assert spec.values == spec_row(None, None) + general


def test_bounds_given_on_both_sides_are_checked_for_their_order() -> None:
    """A force bounded below and above (and a torque bound after them): the order needs the
    general path's check, so min > max is refused there, at the component."""
    limits = {"force_min": [5.0, 0.0, 0.0], "force_max": [1.0, 1.0, 1.0],
              "torque_max": [1.0, 1.0, 1.0]}  # fmt: skip
    spec = request_limit_spec([limits])
    assert spec.error is not None
    assert (spec.error.message, spec.error.path) == (
        "force_max[0] (1) is below force_min[0] (5)",
        "/arms/0/limits/force_max/0",
    )


SURFACE = {"friction": {"mu": 0.5, "model": "surface",
                        "patch": {"half_length": 0.05, "half_width": 0.03}}}  # fmt: skip


@pytest.mark.parametrize(
    ("arm_limits", "starts"),
    [([SURFACE, None], [0, 16, 16]), ([None, SURFACE], [0, 0, 16]),
     ([SURFACE, {"force_max": [1.0, 1.0, 1.0]}, SURFACE], [0, 16, 16, 32])],
)  # fmt: skip
def test_each_surface_pad_owns_its_blocks(arm_limits: list[Any], starts: list[int]) -> None:
    spec = request_limit_spec(copy.deepcopy(arm_limits))
    assert spec.error is None
    assert spec.block_start.tolist() == starts
    pads = sum(1 for limits in arm_limits if limits is SURFACE)
    assert spec.blocks.shape[0] == 16 * pads == len(spec.block_names)
    assert spec.block_names == SURFACE_ROW_NAMES * pads
    assert len(SURFACE_ROW_NAMES) == 16


@pytest.mark.parametrize(
    ("limits", "cones"),
    [({"friction": {"mu": 0.5}}, True), ({"force_norm_max": 3.0}, True),
     ({"friction": {"mu": 0.5, "model": "pyramid"}}, False), ({"force_max": [1.0] * 3}, False)],
)  # fmt: skip
def test_a_spec_says_whether_its_limits_need_a_cone(limits: dict[str, Any], cones: bool) -> None:
    assert request_limit_spec([None, limits]).has_cones is cones
    assert request_limit_spec([limits, {"force_max": [2.0] * 3}]).has_cones is cones


def _request(n_arms: int, limits: dict[str, Any]) -> dict[str, Any]:
    return {
        "required_wrench": {"force": [0.0, 0.0, 2.0 * n_arms], "torque": [0.0, 0.0, 0.0]},
        "load": {},
        "arms": [
            {"name": f"arm{i}", "grapple": {"position": [0.3 * math.cos(i), 0.3 * math.sin(i),
                                                         0.0]},
             "limits": copy.deepcopy(limits)}
            for i in range(n_arms)
        ],
    }  # fmt: skip


def test_a_cone_limit_is_refused_to_a_solver_without_cones() -> None:
    request = _request(2, {"friction": {"mu": 0.5}})
    request["options"] = {"solver": "daqp"}
    [error] = solve_items([request], False, 16)
    assert isinstance(error, InvalidRequest)
    assert error.path == "/options/solver"
    assert error.message.startswith("solver 'daqp' cannot take second-order cones")


def test_limited_requests_of_several_arm_counts_are_answered(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Each arm count has its own (shared) block starts, made at its first request: answered
    whatever count came before (the cache starts empty here, as in a fresh process)."""
    monkeypatch.setattr(codec_limits, "_BLOCK_STARTS", {})
    for n_arms in (5, 7, 6, 7):
        _answered_within_the_bound(n_arms)


def _answered_within_the_bound(n_arms: int) -> None:
    [reply] = solve_items([_request(n_arms, {"frame": "task", "force_max": [None, None, 3.0]})],
                          False, 16)  # fmt: skip
    assert isinstance(reply, dict) and reply["status"] == "optimal", reply
    forces = np.array([arm["force"] for arm in reply["arms"]])
    assert forces[:, 2].sum() == pytest.approx(2.0 * n_arms, rel=1e-9)
    assert np.all(forces[:, 2] <= 3.0 + 1e-9)


def test_the_one_pass_decoder_gives_the_rows_of_the_library_limits() -> None:
    """`decode_limit_constraints` (JSON straight into rows) against `limit_constraints` of each
    arm's `ArmLimits`, on turned grapple and load frames: the same rows, cones and names."""
    turn = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    grapples = np.stack(
        [turn.reshape(-1), (turn @ turn).reshape(-1), np.eye(3).reshape(-1), turn.T.reshape(-1)]
    )
    load = turn.T
    limits = [
        {"frame": "load", "force_max": [10.0, None, 30.0], "torque_min": [-1.0, -2.0, -3.0]},
        None,
        {"friction": {"mu": 0.3, "model": "pyramid", "facets": 5}, "force_norm_max": 50.0,
         "torque_norm_max": 4.0},
        copy.deepcopy(SURFACE),
    ]  # fmt: skip
    arm_out = np.zeros((4, kernel.ARM_OUT_FIELDS))
    arm_out[:, kernel.ARM_OUT_GRAPPLE_ROTATION : kernel.ARM_OUT_GRAPPLE_ROTATION + 9] = grapples
    summary = np.zeros(kernel.OUT_FIELDS)
    summary[kernel.OUT_LOAD_ROTATION : kernel.OUT_LOAD_ROTATION + 9] = load.reshape(-1)
    arms = [{} if lim is None else {"limits": lim} for lim in limits]
    decoded = decode_limit_constraints(arms, arm_out, summary)
    library = limit_constraints(
        [
            decode_arm_limits(lim, grapples[i].reshape(3, 3), load, f"/arms/{i}/limits")
            for i, lim in enumerate(limits)
        ]
    )
    for field in ("arm_rows", "row_arm", "g", "cone_matrices", "cone_parts", "cone_sizes",
                  "cone_directions", "cone_bounds", "cone_arm"):  # fmt: skip
        np.testing.assert_array_equal(getattr(decoded, field), getattr(library, field), field)
    assert decoded.linear_labels == library.linear_labels
    assert decoded.cone_labels == library.cone_labels
    # arm 0: its bounds; arm 2: 5 facets and normal_min; arm 3: normal_min and its pad's 16
    assert decoded.arm_rows.shape[0] == (2 + 3) + (5 + 1) + (1 + 16)
    assert [label for _, label in decoded.cone_labels] == ["force_norm_max", "torque_norm_max"]


def _binding(bound: float, lift: float) -> dict[str, Any]:
    """Two arms, arm a's task-z force at most `bound`: the closed form's lift/2 breaks it, and
    arm b can take the rest."""
    return {
        "required_wrench": {"force": [0.0, 0.0, lift], "torque": [0.0, 0.0, 0.0]},
        "load": {},
        "arms": [
            {"name": "a", "grapple": {"position": [0.3, 0.1, 0.0]},
             "limits": {"frame": "task", "force_max": [None, None, bound]}},
            {"name": "b", "grapple": {"position": [-0.3, 0.0, 0.1]}},
        ],
    }  # fmt: skip


def test_limited_requests_of_one_payload_are_each_settled_by_their_own_rows() -> None:
    """Two requests whose closed forms break their bounds, in one batch: each settled from its
    own arms' rows and spec rows, as it is alone."""
    first, second = _binding(4.0, 20.0), _binding(6.0, 16.0)
    together = solve_items([first, second], False, 16)
    assert together == [solve_items([item], False, 16)[0] for item in (first, second)]
    for reply, bound in zip(together, (4.0, 6.0), strict=True):
        assert isinstance(reply, dict) and reply["status"] == "optimal", reply
        assert reply["arms"][0]["force"][2] == pytest.approx(bound, rel=1e-9)


def test_a_limited_request_standing_at_its_closed_form_is_answered_alone_in_a_batch() -> None:
    """A limited request whose closed form keeps its bound (so its rows settle it as standing),
    before other requests in one batch: its reply has its own arms only, as alone."""
    standing, after = _binding(30.0, 20.0), _binding(4.0, 20.0)
    together = solve_items([standing, after, standing], False, 16)
    assert together == [solve_items([item], False, 16)[0] for item in (standing, after, standing)]
    reply = together[0]
    assert isinstance(reply, dict) and reply["method"] == "closed_form", reply
    assert [arm["name"] for arm in reply["arms"]] == ["a", "b"]
    assert reply["active_limits"] == [{"name": "a", "limits": []}, {"name": "b", "limits": []}]
