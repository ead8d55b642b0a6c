"""Limited solves whose answer is far smaller or larger than some number of the program, and a
rows-route answer with more active limits than the reply's first buffer holds.

Each program is solved in units of the answer's expected size (the closed form's, or for h = 0
the program's own data), not of its largest number: a generous bound of 1e8 N beside a 1 N task
would otherwise make the scaled answer 1e-8 and an iterative solver's absolute tolerances
coarse. The oracles are written by hand: the minimum-norm closed form for C = I from numpy,
the pressing force a normal minimum sets, the closest wrench of a force box, and a request's
wrenches pinned by bounds on both sides.
"""

from __future__ import annotations

import copy
import json
import math
from typing import Any

import numpy as np
import pytest

from allocsvc.allocation import SolveOptions
from allocsvc.allocation.limits import ArmLimits, allocate_with_limits
from allocsvc.allocation.limits.stream_cache import StreamCache
from allocsvc.codec.dispatch import handle_payload
from allocsvc.codec.operations import OperationContext
from allocsvc.core.grasp import grasp_blocks
from allocsvc.core.problem import AllocationProblem
from allocsvc.solvers import SOLVERS
from allocsvc.tolerances import ACTIVE_TOLERANCE

from .test_limits_outcomes_behaviour import LEAST_SQUARES, one_arm_box, two_arm_pyramid
from .test_limits_standing_behaviour import WEIGHT_N, held_at_forty, squeezed

ITERATIVE = [name for name in ("proxqp", "piqp") if name in SOLVERS]


@pytest.mark.skipif(not ITERATIVE, reason="neither proxqp nor piqp is installed")
@pytest.mark.parametrize("solver", ITERATIVE)
def test_a_cross_check_beside_generous_bounds_is_solved_at_the_answer_s_size(solver: str) -> None:
    """Two arms at x = ±0.3 m share 1 N along z, each force component bounded by 1e8 N: the
    closed form (φ = Bᵀ(BBᵀ)⁻¹h for C = I) keeps the bounds and is the answer; the cross-check
    by an iterative solver agrees with it within its tolerance (solved at the program's largest
    number, 1e8, its answer would miss by 1e-4 N or more)."""
    levers = np.array([[0.3, 0.0, 0.0], [-0.3, 0.0, 0.0]])
    h = np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0])
    bounds = ArmLimits(frame="task", force_max=np.full(3, 1e8))
    problem = AllocationProblem(
        grasp_blocks=grasp_blocks(levers, np.zeros(3)),
        cost_blocks=np.stack([np.eye(6)] * 2),
        required_wrench=h,
        arm_names=("a", "b"),
        limits=(bounds, bounds),
    )
    options = SolveOptions(cross_check=True, cross_check_solver=solver)
    allocation = allocate_with_limits(problem, options, cache=StreamCache())
    b = np.hstack(list(grasp_blocks(levers, np.zeros(3))))
    expected = b.T @ np.linalg.solve(b @ b.T, h)
    assert (allocation.status, allocation.method) == ("optimal", "closed_form")
    assert allocation.wrenches is not None
    np.testing.assert_allclose(allocation.wrenches.reshape(-1), expected, rtol=0, atol=1e-15)
    check = allocation.cross_check
    assert check is not None and check.solver == solver
    assert check.agrees and check.max_abs_diff <= check.tolerance


@pytest.mark.parametrize("normal_min", [1e-6, 1e8])
def test_with_no_load_a_normal_minimum_of_any_size_is_pressed_exactly(normal_min: float) -> None:
    """h = 0 and no squeeze: the closed form is 0 and tells no size, so the program's own data
    (the normal minimum) set the scale. Clarabel, named, presses with exactly normal_min from
    each side (f_y = ∓normal_min) at 1 µN and at 1e8 N; solved at a unit scale it would press
    tens of times too hard at 1 µN and find no answer at 1e8 N."""
    problem = two_arm_pyramid(normal_min=normal_min, weight=0.0)
    allocation = allocate_with_limits(problem, SolveOptions(solver="clarabel"), cache=StreamCache())
    assert (allocation.status, allocation.method) == ("optimal", "clarabel")
    assert allocation.wrenches is not None
    expected = np.zeros((2, 6))
    expected[:, 1] = [-normal_min, normal_min]
    np.testing.assert_allclose(allocation.wrenches, expected, rtol=0, atol=1e-8 * normal_min)
    assert allocation.active_limits == (("normal_min",), ("normal_min",))


def test_the_closest_wrench_beside_a_generous_torque_bound_is_found() -> None:
    """One arm at the CoM asked for 10 N along z with each force component within 1 N, and
    each torque component within 1e12 N m: infeasible, the closest wrench f = (0, 0, 1) and
    9 N left unallocated. Stage 1 (DAQP on the closest-wrench QP) solved at the program's
    largest number, 1e12, would certify nothing and leave the infeasibility unestablished."""
    base = one_arm_box(force_max=1.0, weight=10.0)
    (box,) = base.limits or ()
    problem = AllocationProblem(
        grasp_blocks=base.grasp_blocks,
        cost_blocks=base.cost_blocks,
        required_wrench=base.required_wrench,
        arm_names=base.arm_names,
        limits=(ArmLimits(frame="task", force_max=box.force_max, torque_max=np.full(3, 1e12)),),
    )
    allocation = allocate_with_limits(problem, LEAST_SQUARES, cache=StreamCache())
    assert (allocation.status, allocation.method) == ("infeasible", "daqp")
    assert allocation.wrenches is not None and allocation.unallocated_wrench is not None
    # Within stage 2's band around the closest wrench (EXACT_BAND · max|h| = 1e-11 N).
    np.testing.assert_allclose(allocation.wrenches[0], [0, 0, 1, 0, 0, 0], rtol=0, atol=1e-10)
    np.testing.assert_allclose(allocation.unallocated_wrench, [0, 0, 9, 0, 0, 0], atol=1e-10)
    assert allocation.active_limits == (("force_max.z",),)


Q = 0.7071067811865476  # cos and sin of a quarter turn's half angle
FOUR_ARMS: dict[str, Any] = {
    "load": {
        "mass": 10.0,
        "inertia": [[0.1, 0, 0], [0, 0.1, 0], [0, 0, 0.1]],
        "pose": {"position": [1.0, 2.0, 0.5], "orientation": [0, 0, Q, Q]},
    },
    "arms": [
        {"name": "a", "grapple": {"position": [0, 0.2, 0], "orientation": [Q, 0, 0, Q]}},
        {"name": "b", "grapple": {"position": [0, -0.2, 0], "orientation": [-Q, 0, 0, Q]}},
        {"name": "c", "grapple": {"position": [0.2, 0, 0], "orientation": [0, Q, 0, Q]}},
        {"name": "d", "grapple": {"position": [-0.2, 0, 0], "orientation": [0, -Q, 0, Q]}},
    ],
}

BOX = [
    f"{kind}_{side}.{axis}" for kind in ("force", "torque") for axis in "xyz"
    for side in ("max", "min")
]  # fmt: skip


def _solve(request: dict[str, Any]) -> dict[str, Any]:
    outcome = handle_payload("solve", json.dumps(request).encode(), OperationContext())
    assert outcome.ok, outcome.body
    reply: dict[str, Any] = json.loads(outcome.body)
    return reply


def test_a_rows_route_answer_with_36_active_limits_names_them_all() -> None:
    """Four arms hold a 10 kg load; three of them have every force and torque component pinned
    (bounds on both sides) at the unsqueezed closed form, and the request squeezes arms c and d
    against each other with 30 N. That closed form breaks the pins, so the QP is solved from the
    rows: the pinned arms keep their pinned wrenches, the free arm takes the rest (the
    unsqueezed closed form's share, the only point left), and all 36 pinned bounds are named
    active — more than the reply's first label buffer holds, so the solve runs again with room."""
    free = _solve(FOUR_ARMS)
    assert free["method"] == "closed_form"
    request = copy.deepcopy(FOUR_ARMS)
    request["internal_wrench"] = [0.0] * 12 + [30.0, 0, 0, 0, 0, 0, -30.0, 0, 0, 0, 0, 0]
    for arm, pinned in zip(request["arms"][:3], free["arms"][:3], strict=True):
        arm["limits"] = {
            "frame": "task",
            "force_min": pinned["force"], "force_max": pinned["force"],
            "torque_min": pinned["torque"], "torque_max": pinned["torque"],
        }  # fmt: skip
    reply = _solve(request)
    assert (reply["status"], reply["method"]) == ("optimal", "daqp")
    for answer, pinned in zip(reply["arms"], free["arms"], strict=True):
        np.testing.assert_allclose(answer["force"], pinned["force"], rtol=0, atol=1e-12)
        np.testing.assert_allclose(answer["torque"], pinned["torque"], rtol=0, atol=1e-12)
    assert reply["active_limits"] == [
        {"name": "a", "limits": BOX},
        {"name": "b", "limits": BOX},
        {"name": "c", "limits": BOX},
        {"name": "d", "limits": []},
    ]


def test_at_an_infeasible_closest_wrench_limits_are_active_relative_to_the_answer_s_size() -> None:
    """One arm at the CoM asked for 10 N along z, with f_z ≤ 1 N and f_x held in [1e4, 1e4 +
    1e-3] N: the closest wrench is f = (1e4, 0, 1). The upper x bound's slack of 1e-3 N is
    within ACTIVE_TOLERANCE · max(|h|, |φ|) = 1e-2 N (not within 1e-6 · max|h| = 1e-5 N), so
    it is named with the two bounds that bind."""
    slack = 1e-3
    assert ACTIVE_TOLERANCE * 10.0 < slack < ACTIVE_TOLERANCE * 1e4
    problem = AllocationProblem(
        grasp_blocks=grasp_blocks(np.zeros((1, 3)), np.zeros(3)),
        cost_blocks=np.eye(6)[None],
        required_wrench=np.array([0.0, 0.0, 10.0, 0.0, 0.0, 0.0]),
        arm_names=("a",),
        limits=(
            ArmLimits(
                frame="task",
                force_min=np.array([1e4, -math.inf, -math.inf]),
                force_max=np.array([1e4 + slack, math.inf, 1.0]),
            ),
        ),
    )
    allocation = allocate_with_limits(problem, LEAST_SQUARES, cache=StreamCache())
    assert allocation.status == "infeasible" and allocation.wrenches is not None
    np.testing.assert_allclose(allocation.wrenches[0], [1e4, 0, 1, 0, 0, 0], rtol=0, atol=1e-7)
    assert allocation.active_limits == (("force_max.x", "force_min.x", "force_max.z"),)


@pytest.mark.parametrize("weight", [1.0, 1e-4])
@pytest.mark.parametrize(("slack", "named"), [(1e-3, []), (1e-6, ["force_max.z"])])
def test_a_rows_route_answer_names_limits_active_relative_to_its_own_size(
    weight: float, slack: float, named: list[str]
) -> None:
    """The squeezed two-arm grasp with the left arm's lift held at 40 N and the right arm's
    lift bounded `slack` above the 58.1 N it must then carry: ACTIVE_TOLERANCE · max(|h|, |φ|)
    is about 1.1e-4 N, so a slack of 1 mN is not active and one of 1 µN is — at a cost weight
    of 1 and of 1e-4 alike (the weight scales the cost, not φ, though it makes the request
    kernel's M = Σ B C⁻¹ Bᵀ 1e4 times larger)."""
    request, _ = squeezed()
    limited = held_at_forty(request)
    limited["arms"][1]["limits"]["force_max"] = [None, None, WEIGHT_N - 40.0 + slack]
    for arm in limited["arms"]:
        arm["cost"] = {"weight": weight}
    reply = _solve(limited)
    assert (reply["status"], reply["method"]) == ("optimal", "daqp")
    right = np.array(reply["arms"][1]["force"])
    assert right[2] == pytest.approx(WEIGHT_N - 40.0, rel=1e-12)
    assert reply["active_limits"] == [
        {"name": "left", "limits": ["force_max.z", "force_min.z"]},
        {"name": "right", "limits": named},
    ]
