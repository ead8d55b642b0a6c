"""The limit objects as a library caller builds them: exact refusals, accepted forms, effort rows.

Refusals carry the message and the JSON Pointer (relative to the limits object) the codec
forwards; the effort rows are checked against the rows written out by hand from their
definition (`allocation.limits.effort`): A_j φ ≤ limit_j − τ₀_j and −A_j φ ≤ limit_j + τ₀_j,
each divided by ‖A_j‖, for every joint with a finite limit that the hand's wrench moves.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from allocsvc.allocation.limits import ArmLimits, FrictionLimits, allocate_with_limits
from allocsvc.allocation.limits.effort import EffortLimits, effort_limits_along
from allocsvc.allocation.limits.stream_cache import StreamCache
from allocsvc.core.grasp import grasp_blocks
from allocsvc.core.problem import AllocationProblem
from allocsvc.errors import InvalidRequest


def refusal(build: object, **fields: object) -> tuple[str, str | None]:
    """(message, path) of the refusal of `build(**fields)`."""
    with pytest.raises(InvalidRequest) as info:
        build(**fields)  # type: ignore[operator]
    return info.value.message, info.value.path


FACETS_MESSAGE = "facets must be an integer from 3 to 256"


@pytest.mark.parametrize(
    ("fields", "expected"),
    [
        ({"normal_max": math.inf}, ("normal_max must be finite [N]", "/normal_max")),
        ({"normal_max": math.nan}, ("normal_max must be finite [N]", "/normal_max")),
        (
            {"model": "wedge"},
            ("model must be cone, pyramid, pyramid_outer or surface", "/model"),
        ),
        ({"model": "pyramid", "facets": 2}, (FACETS_MESSAGE, "/facets")),
        ({"model": "pyramid", "facets": 3.5}, (FACETS_MESSAGE, "/facets")),
        ({"model": "pyramid", "facets": 257}, (FACETS_MESSAGE, "/facets")),
    ],
)
def test_a_friction_value_no_contact_can_have_is_refused_exactly(
    fields: dict[str, object], expected: tuple[str, str]
) -> None:
    assert refusal(FrictionLimits, mu=0.5, **fields) == expected


@pytest.mark.parametrize(
    ("fields", "expected"),
    [
        (
            {"force_max": [1.0, math.nan, 2.0]},
            ("force_max components must be finite numbers or null", "/force_max/1"),
        ),
        (
            {"force_min": [-1.0, -2.0, math.inf]},
            ("force_min components must be finite numbers or null", "/force_min/2"),
        ),
        (
            {"torque_min": [0.0, math.inf, 0.0]},
            ("torque_min components must be finite numbers or null", "/torque_min/1"),
        ),
        ({"torque_max": [1.0, 2.0]}, ("torque_max must have 3 components", "/torque_max")),
    ],
)
def test_a_bound_component_that_is_not_a_number_or_null_is_refused_exactly(
    fields: dict[str, object], expected: tuple[str, str]
) -> None:
    """An infinite bound on the wrong side (a force_min of +∞ would exclude every force; −∞ is
    "no bound", like null) is refused like NaN."""
    assert refusal(ArmLimits, **fields) == expected


@pytest.mark.parametrize(
    ("fields", "expected"),
    [
        ({"mu": -0.1}, ("mu must be a finite number >= 0 [-]", "/mu")),
        ({"torsion_mu": -0.01}, ("torsion_mu must be a finite number >= 0 [m]", "/torsion_mu")),
        (
            {"model": "surface", "half_width": 0.02},
            ("a surface contact needs patch.half_length, a finite number >= 0 [m]",
             "/patch/half_length"),
        ),
        (
            {"model": "surface", "half_length": 0.05},
            ("a surface contact needs patch.half_width, a finite number >= 0 [m]",
             "/patch/half_width"),
        ),
        (
            {"model": "surface", "half_length": 0.05, "half_width": -0.02},
            ("a surface contact needs patch.half_width, a finite number >= 0 [m]",
             "/patch/half_width"),
        ),
    ],
)  # fmt: skip
def test_a_friction_coefficient_or_patch_no_contact_can_have_is_refused_exactly(
    fields: dict[str, object], expected: tuple[str, str]
) -> None:
    assert refusal(FrictionLimits, **{"mu": 0.5, **fields}) == expected


def test_a_frictionless_contact_and_a_point_patch_are_accepted() -> None:
    """μ = 0 (a slippery contact: the arm may only push along the normal) and a pad of zero
    extent are limits a caller can state; the rules are ≥ 0, not > 0."""
    assert FrictionLimits(mu=0.0).mu == 0.0
    surface = FrictionLimits(mu=0.3, model="surface", half_length=0.0, half_width=0.0)
    assert (surface.half_length, surface.half_width) == (0.0, 0.0)
    assert FrictionLimits(mu=0.3, torsion_mu=0.0).torsion_mu == 0.0


def test_bounds_in_the_load_frame_without_its_rotation_are_refused_exactly() -> None:
    assert refusal(ArmLimits, frame="load", force_max=[1.0, 1.0, 1.0]) == (
        "bounds in the load frame need its rotation",
        "/frame",
    )


def test_rotations_given_as_nested_lists_are_held_as_float_arrays() -> None:
    """A caller's rotations in any array form (here lists of integers) are stored as float64
    3 × 3 arrays: the bound frame defaults to the grapple's, and both key the stream cache."""
    quarter_turn = [[0, -1, 0], [1, 0, 0], [0, 0, 1]]
    limits = ArmLimits(rotation_grapple_to_task=quarter_turn, force_max=[1.0, 2.0, 3.0])  # type: ignore[arg-type]
    for rotation in (limits.rotation_grapple_to_task, limits.rotation_frame_to_task):
        assert isinstance(rotation, np.ndarray) and rotation.dtype == np.float64
        np.testing.assert_array_equal(rotation, np.array(quarter_turn, dtype=float))
    stated = ArmLimits(
        rotation_grapple_to_task=np.eye(3),
        frame="task",
        rotation_frame_to_task=quarter_turn,  # type: ignore[arg-type]
    )
    assert stated.rotation_frame_to_task.dtype == np.float64
    np.testing.assert_array_equal(stated.rotation_frame_to_task, np.array(quarter_turn, float))
    assert limits.fingerprint() != stated.fingerprint()


def test_bounds_are_taken_from_any_array_of_three_and_null_is_unbounded() -> None:
    limits = ArmLimits(
        force_max=np.array([[1.0, 2.0, 3.0]]),  # a row, as a caller may hold it
        force_min=np.array([-1.0, None, -math.inf], dtype=object),
        torque_max=[4.0, None, 6.0],  # type: ignore[arg-type]
    )
    np.testing.assert_array_equal(limits.force_max, [1.0, 2.0, 3.0])
    np.testing.assert_array_equal(limits.force_min, [-1.0, -math.inf, -math.inf])
    np.testing.assert_array_equal(limits.torque_max, [4.0, math.inf, 6.0])
    assert limits.torque_min is None


# --- effort rows -------------------------------------------------------------------------------

JOINTS = ("shoulder", "elbow", "wrist")


def hand_rows(
    bias: np.ndarray, matrix: np.ndarray, limit: np.ndarray
) -> tuple[np.ndarray, np.ndarray, tuple[str, ...]]:
    """The rows of the module docstring, joint by joint."""
    ups, downs, up_rhs, down_rhs, kept = [], [], [], [], []
    for j, name in enumerate(JOINTS):
        norm = float(np.linalg.norm(matrix[j]))
        if not (math.isfinite(limit[j]) and norm > 0.0):
            continue
        ups.append(matrix[j] / norm)
        downs.append(-matrix[j] / norm)
        up_rhs.append((limit[j] - bias[j]) / norm)
        down_rhs.append((limit[j] + bias[j]) / norm)
        kept.append(name)
    names = tuple(f"effort:{n}:max" for n in kept) + tuple(f"effort:{n}:min" for n in kept)
    return np.array(ups + downs), np.array(up_rhs + down_rhs), names


def states(rng: np.random.Generator, count: int) -> tuple[np.ndarray, np.ndarray]:
    """τ₀ (count, 3) and A (count, 3, 6) of `count` arm states."""
    return rng.normal(size=(count, 3)), rng.normal(size=(count, 3, 6))


def assert_hand_rows(effort: EffortLimits, limit: np.ndarray) -> None:
    rows, rhs, names = effort.rows()
    expected_rows, expected_rhs, expected_names = hand_rows(effort.bias, effort.matrix, limit)
    np.testing.assert_allclose(rows, expected_rows, rtol=1e-15, atol=1e-15)
    np.testing.assert_allclose(rhs, expected_rhs, rtol=1e-14, atol=1e-14)
    assert names == expected_names
    for array in (rows, rhs):  # shared between states: no caller may change them
        with pytest.raises(ValueError, match="read-only"):
            array[0] = 0.0


@pytest.mark.parametrize("per_state", [False, True], ids=["one_limit", "limit_per_state"])
def test_effort_rows_along_states_are_each_state_s_own(per_state: bool) -> None:
    bias, matrix = states(np.random.default_rng(7), 4)
    limit = np.array([50.0, math.inf, 12.0])
    limits = np.stack([limit * (1.0 + k) for k in range(4)]) if per_state else limit
    efforts = effort_limits_along(bias, matrix, limits, JOINTS)
    assert len(efforts) == 4
    for k, effort in enumerate(efforts):
        own = limits[k] if per_state else limit
        np.testing.assert_array_equal(effort.limit, own)
        np.testing.assert_array_equal(effort.bias, bias[k])
        assert_hand_rows(effort, own)


def test_states_that_keep_different_joints_each_get_their_own_rows() -> None:
    """At state 1 the hand's wrench cannot move the elbow (a singularity): it has no elbow
    rows there, while state 0 has them."""
    bias, matrix = states(np.random.default_rng(8), 2)
    matrix[1, 1] = 0.0
    limit = np.array([50.0, 30.0, 12.0])
    efforts = effort_limits_along(bias, matrix, limit, JOINTS)
    assert efforts[0].rows()[2] == tuple(
        f"effort:{j}:{side}" for side in ("max", "min") for j in JOINTS
    )
    assert "effort:elbow:max" not in efforts[1].rows()[2]
    for effort in efforts:
        assert_hand_rows(effort, limit)


def test_a_lone_state_s_rows_are_read_only_too() -> None:
    bias, matrix = states(np.random.default_rng(9), 1)
    effort = EffortLimits(bias[0], matrix[0], np.array([5.0, 6.0, 7.0]), JOINTS)
    assert_hand_rows(effort, effort.limit)


def effort_problem(limit: float) -> AllocationProblem:
    """One arm at the CoM whose one joint carries f_z (τ = f_z), |τ| ≤ limit, asked for
    f_z = 3 N."""
    effort = EffortLimits(np.zeros(1), np.eye(1, 6, 2), np.array([limit]), ("lift",))
    return AllocationProblem(
        grasp_blocks=grasp_blocks(np.zeros((1, 3)), np.zeros(3)),
        cost_blocks=np.eye(6)[None],
        required_wrench=np.array([0.0, 0.0, 3.0, 0.0, 0.0, 0.0]),
        arm_names=("a",),
        limits=(ArmLimits(effort=effort),),
    )


def test_effort_limits_hold_read_only_copies_so_a_caller_s_edit_cannot_go_stale() -> None:
    """The caller edits its limit array in place after a solve: the problem still holds the
    limit it was built with (|τ| ≤ 5: f_z = 3 stands), so the stream cache's answer is that
    limit's; and the problem's own arrays refuse an edit."""
    limit = np.array([5.0])
    effort = EffortLimits(np.zeros(1), np.eye(1, 6, 2), limit, ("lift",))
    problem = AllocationProblem(
        grasp_blocks=grasp_blocks(np.zeros((1, 3)), np.zeros(3)),
        cost_blocks=np.eye(6)[None],
        required_wrench=np.array([0.0, 0.0, 3.0, 0.0, 0.0, 0.0]),
        arm_names=("a",),
        limits=(ArmLimits(effort=effort),),
    )
    cache = StreamCache()
    assert allocate_with_limits(problem, cache=cache).status == "optimal"
    limit[0] = 2.0  # would make f_z = 3 infeasible, were the problem still reading it
    again = allocate_with_limits(problem, cache=cache)
    fresh = allocate_with_limits(problem, cache=StreamCache())
    assert effort.limit.tolist() == [5.0]
    assert (again.status, fresh.status) == ("optimal", "optimal")
    assert again.wrenches is not None and again.wrenches[0, 2] == 3.0
    for name in ("bias", "matrix", "limit"):
        with pytest.raises(ValueError, match="read-only"):
            getattr(effort, name)[0] = 0.0


def test_problems_that_differ_only_in_their_effort_limits_are_cached_apart() -> None:
    """|τ| ≤ 5: f_z = 3 stands; |τ| ≤ 2: infeasible — through one stream cache."""
    cache = StreamCache()
    wide = allocate_with_limits(effort_problem(5.0), cache=cache)
    narrow = allocate_with_limits(effort_problem(2.0), cache=cache)
    assert (wide.status, wide.method) == ("optimal", "closed_form")
    assert wide.wrenches is not None and wide.wrenches[0, 2] == 3.0
    assert narrow.status == "infeasible"
    assert narrow.diagnostics[0].message.endswith("binding there: a: effort:lift:max")
