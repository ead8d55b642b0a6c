"""What a library caller of `allocate_with_limits` sees of the route its problem takes.

- A binding linear problem is settled by the rows route by default, as the service settles the
  same request: the library's reply is the codec's to the bit (cost and residual too, which the
  solver route computes in another order), and no solver stage reaches the checkpoint.
- The checkpoint is called with each stage's name, on the cross-checked optimal route and on
  the cross-checked infeasible route (the names are the codec's deadline messages).
- `ArmLimits` refuses an unknown bound frame at ``/frame``, and holds its arrays as read-only
  copies: its fingerprint, the stream cache's key, is computed once, so a bound edited in place
  after a solve would otherwise be answered with the old bounds.
- Arms without row blocks build their rows from a fresh block-start cache (a first call for an
  arm count, as in a new process): each row's slack is the one written from the fields.
"""

from __future__ import annotations

import numpy as np
import pytest

from allocsvc.allocation import SolveOptions
from allocsvc.allocation.limits import (
    ArmLimits,
    allocate_with_limits,
    constraints,
    limit_constraints,
)
from allocsvc.allocation.limits.stream_cache import StreamCache
from allocsvc.codec.solve import encode_solve, problem_of, solve_items
from allocsvc.errors import InvalidRequest
from allocsvc.solvers import daqp_native

from .problems import arm_slacks
from .test_limit_rows import _rotation
from .test_limits_row_program import _binding

needs_daqp_entry = pytest.mark.skipif(
    not daqp_native.available(), reason="DAQP's C API layout is not known for this daqp"
)

FIRST = "before the first solver of the limits"
CERTIFYING = "before certifying infeasibility"
CROSS_CHECK = "before the cross-check"


def _task_binding(seed: int) -> dict:  # type: ignore[type-arg]
    request = _binding(seed, "task", squeeze=seed % 2 == 1)
    for arm in request["arms"][1:]:
        arm["limits"]["frame"] = "task"
    return request


def _out_of_reach(seed: int) -> dict:  # type: ignore[type-arg]
    """Every arm's force along task z within 1 N: h is out of reach."""
    request = _binding(seed, "task")
    for arm in request["arms"]:
        arm["limits"] = {"frame": "task", "force_max": [1e4, 1e4, 1.0], "force_min": [-1e4] * 3}
    return request


@needs_daqp_entry
@pytest.mark.parametrize("seed", [0, 2, 3])
def test_the_library_settles_a_binding_linear_problem_as_the_service_does(seed: int) -> None:
    request = _task_binding(seed)
    [reply] = solve_items([request], False, 16)
    assert isinstance(reply, dict) and reply["status"] == "optimal"
    problem, options = problem_of(request)
    stages: list[str] = []
    allocation = allocate_with_limits(problem, options, StreamCache(), stages.append)
    assert stages == []
    assert encode_solve(request, [a["name"] for a in request["arms"]], allocation) == reply


@pytest.mark.parametrize("seed", [0, 1])
def test_a_cross_checked_answer_passes_the_checkpoint_before_the_cross_check(seed: int) -> None:
    problem, _ = problem_of(_task_binding(seed))
    stages: list[str] = []
    options = SolveOptions(cross_check=True)
    allocation = allocate_with_limits(problem, options, StreamCache(), stages.append)
    assert (allocation.status, allocation.method) == ("optimal", "daqp")
    assert stages == [FIRST, CROSS_CHECK]


def test_a_cross_checked_infeasible_answer_passes_every_stage_s_checkpoint() -> None:
    problem, _ = problem_of(_out_of_reach(1))
    stages: list[str] = []
    options = SolveOptions(on_infeasible="least_squares", cross_check=True)
    allocation = allocate_with_limits(problem, options, StreamCache(), stages.append)
    assert allocation.status == "infeasible" and allocation.unallocated_wrench is not None
    assert stages == [FIRST, CERTIFYING, CROSS_CHECK]


@pytest.mark.parametrize("seed", range(6))
def test_a_cross_checked_least_squares_answer_is_certified_by_daqp_and_agrees(seed: int) -> None:
    """The closest-wrench QP (singular P) is DAQP's to answer exactly: its certified stage 1,
    and the cross-check's. Stopped at DAQP's default proximal tolerance (1e-6), seeds 0 and 3–5
    came out ``cross_check_failed``: both of DAQP's answers missed the certificate."""
    problem, _ = problem_of(_out_of_reach(seed))
    options = SolveOptions(on_infeasible="least_squares", cross_check=True)
    allocation = allocate_with_limits(problem, options, StreamCache())
    assert allocation.status == "infeasible" and allocation.unallocated_wrench is not None
    check = allocation.cross_check
    assert check is not None and check.agrees, check
    # stage 1 was DAQP's (the cross-check takes the next conic solver), not its fallback
    assert check.solver != "daqp", check


def test_the_proximal_tolerance_is_what_certifies_the_closest_wrench(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Pinned from the loose side: at DAQP's default proximal tolerance the same problems'
    least-squares answers fail their cross-check."""
    from allocsvc.solvers import daqp_

    monkeypatch.setitem(daqp_.SINGULAR_SETTINGS, "eta_prox", 1e-6)
    monkeypatch.setattr(daqp_, "_equality_settings", [])
    options = SolveOptions(on_infeasible="least_squares", cross_check=True)
    statuses = [
        allocate_with_limits(problem_of(_out_of_reach(seed))[0], options, StreamCache()).status
        for seed in range(6)
    ]
    assert "cross_check_failed" in statuses, statuses


def test_an_unknown_bound_frame_is_refused_at_its_pointer() -> None:
    with pytest.raises(InvalidRequest) as refused:
        ArmLimits(frame="world", force_max=np.ones(3))  # type: ignore[arg-type]
    assert refused.value.to_wire() == {
        "error": {
            "code": "invalid_request",
            "message": "frame must be grapple, task or load",
            "path": "/frame",
        }
    }


def test_the_limits_arrays_are_read_only_copies() -> None:
    """Editing a bound in place after a solve is refused; the caller's arrays stay its own."""
    problem, options = problem_of(_task_binding(0))
    assert allocate_with_limits(problem, options, StreamCache()).status == "optimal"
    limits = problem.limits[0]
    assert limits is not None
    for name in ("force_max", "force_min", "rotation_frame_to_task", "rotation_grapple_to_task"):
        array = getattr(limits, name)
        with pytest.raises(ValueError, match="read-only"):
            array[0] = 0.0
    given = np.array([5.0, 6.0, 7.0])
    rotation = np.eye(3)
    copied = ArmLimits(rotation_grapple_to_task=rotation, force_max=given)
    given[0], rotation[0, 0] = 1.0, 2.0
    assert copied.force_max is not None and copied.force_max.tolist() == [5.0, 6.0, 7.0]
    assert copied.rotation_grapple_to_task.tolist() == np.eye(3).tolist()


@pytest.mark.parametrize("n_arms", [1, 2, 3])
def test_arms_without_row_blocks_build_their_rows_on_a_fresh_cache(
    n_arms: int, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(constraints, "_NO_BLOCK_STARTS", {})
    rng = np.random.default_rng(n_arms)
    arms = [
        ArmLimits(
            rotation_grapple_to_task=_rotation(rng),
            frame=("grapple", "task", "grapple")[arm],
            force_max=np.array([30.0 + arm, np.inf, 20.0]),
            force_min=np.array([-25.0, -40.0, -np.inf]),
            torque_max=np.array([2.0, 3.0, 4.0 + arm]),
        )
        for arm in range(n_arms)
    ]
    built = limit_constraints(arms)
    phi = rng.normal(scale=20.0, size=6 * n_arms)
    slacks = built.all_slacks(phi)
    expected = [
        arm_slacks(arms[arm], phi[6 * arm : 6 * arm + 6])[name] for arm, name in built.linear_labels
    ]
    assert len(expected) == n_arms * 7
    np.testing.assert_allclose(slacks, expected, rtol=0.0, atol=1e-12 * 40.0)
