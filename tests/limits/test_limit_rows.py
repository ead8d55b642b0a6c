"""The packed limit rows and their slack kernel, and the codec's fast path on the kernel's φ.

The slacks of every kind of limit (bounds in the three frames, pyramids, torsion, surface
pads, cones, norms, effort rows) equal a dense numpy oracle written here (g − G·φ and
aᵀφ + d − ‖Mφ + c‖ on the solver's G and cones); compiled and interpreted kernels give the same
bits; and a request whose closed form is within its limits gets the same reply from the
codec's fast path as from `allocate` on the full problem.
"""

from __future__ import annotations

import functools
import json

import numpy as np
import pytest

from allocsvc.allocation import SolveOptions, allocate
from allocsvc.allocation.limits import ArmLimits, FrictionLimits, limit_constraints
from allocsvc.allocation.limits.effort import EffortLimits
from allocsvc.allocation.limits.verification import fast_path
from allocsvc.codec.dispatch import handle_payload
from allocsvc.codec.operations import OperationContext
from allocsvc.codec.solve import problem_of
from allocsvc.kernels import limit_rows, programs
from allocsvc.kernels.batched import HAVE_NUMBA
from allocsvc.tolerances import ACTIVE_TOLERANCE

from ..random_problems import random_request


def _rotation(rng: np.random.Generator) -> np.ndarray:
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    return q * np.sign(np.diag(r))


def _every_kind(rng: np.random.Generator) -> list[ArmLimits | None]:
    """Three arms: boxes in the load frame with pyramid friction and torsion; a cone, norms and
    effort rows; a surface pad with task-frame bounds (and a fourth arm without limits)."""
    grapples = [_rotation(rng) for _ in range(3)]
    effort = EffortLimits(
        bias=rng.normal(size=5),
        matrix=rng.normal(size=(5, 6)),
        limit=np.array([20.0, np.inf, 15.0, 30.0, 10.0]),
        joint_names=("j1", "j2", "j3", "j4", "j5"),
    )
    return [
        ArmLimits(
            rotation_grapple_to_task=grapples[0],
            frame="load",
            rotation_frame_to_task=_rotation(rng),
            force_max=np.array([50.0, np.inf, 80.0]),
            force_min=np.array([-50.0, -60.0, -np.inf]),
            torque_max=np.array([5.0, 5.0, 5.0]),
            friction=FrictionLimits(
                mu=0.6, normal_min=1.0, normal_max=200.0, model="pyramid", facets=6, torsion_mu=0.02
            ),
        ),
        ArmLimits(
            rotation_grapple_to_task=grapples[1],
            force_norm_max=90.0,
            torque_norm_max=8.0,
            friction=FrictionLimits(mu=0.4),
            effort=effort,
        ),
        ArmLimits(
            rotation_grapple_to_task=grapples[2],
            frame="task",
            torque_min=np.array([-4.0, -np.inf, -3.0]),
            friction=FrictionLimits(mu=0.5, model="surface", half_length=0.05, half_width=0.03),
        ),
        None,
    ]


def _oracle_slacks(constraints, phi: np.ndarray) -> np.ndarray:  # type: ignore[no-untyped-def]
    """g − G·φ, then aᵀφ + d − ‖Mφ + c‖, on the dense matrices a solver's program gets."""
    linear = constraints.g - constraints.G @ phi
    conic = [
        cone.direction @ phi + cone.bound - np.linalg.norm(cone.matrix @ phi + cone.offset)
        for cone in constraints.cones
    ]
    return np.concatenate([linear, conic])


@pytest.mark.parametrize("seed", range(6))
def test_packed_slacks_equal_the_dense_oracle_for_every_kind_of_limit(seed: int) -> None:
    rng = np.random.default_rng(seed)
    constraints = limit_constraints(_every_kind(rng))
    names = {name for _, name in constraints.linear_labels + constraints.cone_labels}
    for kind in ("force_max.x", "force_min.y", "torque_max.z", "torque_min.x", "normal_max",
                 "friction_pyramid", "torsion", "friction_cone", "force_norm_max",
                 "torque_norm_max", "effort:j1:max", "effort:j5:min"):  # fmt: skip
        assert kind in names, kind
    assert not any(name.startswith("effort:j2") for name in names)  # unbounded joint: no row
    assert constraints.G.shape == (constraints.arm_rows.shape[0], 24)
    assert [c.matrix.shape[0] for c in constraints.cones] == [2, 3, 3]
    for _ in range(5):
        phi = rng.normal(size=24) * 40.0
        np.testing.assert_allclose(
            constraints.all_slacks(phi), _oracle_slacks(constraints, phi), rtol=1e-13, atol=1e-11
        )


@pytest.mark.skipif(not HAVE_NUMBA, reason="numba is not installed")
def test_compiled_and_interpreted_slack_kernels_give_the_same_bits() -> None:
    programs.install()
    rng = np.random.default_rng(11)
    constraints = limit_constraints(_every_kind(rng))
    compiled = programs.kernel("limit_slacks")
    interpreted = programs.kernel("limit_slacks", compiled=False)
    assert compiled is not interpreted
    for _ in range(20):
        phi = rng.normal(size=24) * 10.0 ** rng.uniform(-3, 3)
        outs = []
        smallest = []
        for function in (compiled, interpreted):
            out = np.empty(constraints.arm_rows.shape[0] + constraints.cone_bounds.shape[0])
            smallest.append(
                function(
                    constraints.arm_rows,
                    constraints.g,
                    constraints.row_arm,
                    constraints.cone_matrices,
                    constraints.cone_parts,
                    constraints.cone_directions,
                    constraints.cone_bounds,
                    constraints.cone_arm,
                    phi,
                    out,
                )
            )
            outs.append(out)
        assert outs[0].tobytes() == outs[1].tobytes()
        assert smallest[0] == smallest[1] == outs[0].min()


def test_the_smallest_slack_keeps_a_nan() -> None:
    constraints = limit_constraints([ArmLimits(force_max=np.array([1.0, 2.0, 3.0]))])
    phi = np.zeros(6)
    phi[1] = np.nan
    out = np.empty(3)
    assert np.isnan(constraints.slacks_into(phi, out))
    assert fast_path(constraints, phi, np.ones(6)) is None


def test_fast_path_takes_a_closed_form_within_its_limits_and_no_other() -> None:
    """Inside: the slacks and the active limits (a bound it touches within the tolerance);
    just outside by more than round-off: None."""
    limits = [ArmLimits(force_max=np.array([10.0, 10.0, 10.0]))]
    h = np.array([0.0, 0.0, 10.0, 0.0, 0.0, 0.0])
    touching = np.array([0.0, 0.0, 10.0 - 1e-9, 0.0, 0.0, 0.0])
    standing = fast_path(limit_constraints(limits), touching, h)
    assert standing is not None
    assert standing.active == (("force_max.z",),)
    assert ACTIVE_TOLERANCE * 10.0 > 1e-9
    assert (
        fast_path(limit_constraints(limits), touching + np.array([0, 0, 1e-6, 0, 0, 0]), h) is None
    )


LIMITS = {
    "slack box": {"force_max": [1e4, 1e4, 1e4]},
    "touching box": {"force_max": [1e4, 1e4, None], "force_min": [-1e4, None, -1e4]},
    "cone": {"friction": {"mu": 5.0}, "torque_norm_max": 1e3},
    "load frame": {"frame": "load", "torque_max": [1e3, 1e3, 1e3]},
}


@pytest.mark.parametrize("case", sorted(LIMITS))
@pytest.mark.parametrize("seed", range(4))
def test_the_codec_fast_path_answers_as_allocate_does(case: str, seed: int) -> None:
    """The reply from the kernel's φ (no AllocationProblem when the closed form keeps the
    limits) and `allocate` on the request's problem agree — status, method, active limits,
    wrenches and cost."""
    request = random_request(np.random.default_rng(seed), 2, "diagonal", "grapple")
    for arm in request["arms"]:
        arm["limits"] = LIMITS[case]
    request["options"] = {"cross_check": False}
    outcome = handle_payload("solve", json.dumps(request).encode(), OperationContext(single=True))
    assert outcome.ok, outcome.body[:300]
    reply = json.loads(outcome.body)
    problem, options = problem_of(request)
    expected = allocate(problem, options)
    # Where the closed form leaves the limits (a cone the arm would pull out of), both go to
    # the same solver; otherwise both answer by the closed form.
    assert reply["method"] == expected.method
    assert reply["status"] == expected.status == "optimal"
    assert [arm["limits"] for arm in reply["active_limits"]] == [
        list(active) for active in expected.active_limits or ()
    ]
    assert expected.wrenches is not None
    got = np.array([arm["force"] + arm["torque"] for arm in reply["arms"]])
    np.testing.assert_allclose(got, expected.wrenches, rtol=1e-12, atol=1e-12)
    assert reply["cost"] == pytest.approx(expected.cost, rel=1e-12)


def test_the_codec_fast_path_refuses_a_closed_form_outside_its_limits() -> None:
    """A binding bound: the reply comes from a solver (method is not closed_form), and the
    bound holds."""
    request = random_request(np.random.default_rng(3), 2, "diagonal", "grapple")
    problem, _ = problem_of(request)
    closed = allocate(problem, SolveOptions(cross_check=False))
    assert closed.wrenches is not None
    # Bound arm 0's task-frame z force 10 % under the closed form's (a binding box).
    z = float(closed.wrenches[0, 2])
    bound = [None, None, 0.9 * z] if z > 0 else [None, None, None]
    low = [None, None, None] if z > 0 else [None, None, 0.9 * z]
    request["arms"][0]["limits"] = {"frame": "task", "force_max": bound, "force_min": low}
    request["options"] = {"cross_check": False}
    outcome = handle_payload("solve", json.dumps(request).encode(), OperationContext(single=True))
    reply = json.loads(outcome.body)
    assert outcome.ok, reply
    assert reply["method"] != "closed_form"
    assert reply["status"] == "optimal"
    force_z = reply["arms"][0]["force"][2]
    assert force_z == pytest.approx(0.9 * z, rel=1e-6)


def test_interpreted_kernels_serve_the_fast_path_alike(monkeypatch: pytest.MonkeyPatch) -> None:
    request = random_request(np.random.default_rng(5), 2, "diagonal", "grapple")
    for arm in request["arms"]:
        arm["limits"] = LIMITS["slack box"]
    payload = json.dumps(request).encode()
    context = OperationContext(single=True, cross_check_single=False)
    compiled = handle_payload("solve", payload, context).body
    assert b'"closed_form"' in compiled
    monkeypatch.setattr(
        "allocsvc.allocation.limits.constraints.program_kernel",
        functools.partial(programs.kernel, compiled=False),
    )
    monkeypatch.setattr(limit_rows._kernels, "compiled", {})  # the row builder and standing check
    assert handle_payload("solve", payload, context).body == compiled
