"""The limit rows and cones: frames, signs, pyramid inner ⊂ cone ⊂ outer, labels, validation."""

from __future__ import annotations

import math

import numpy as np
import pytest

from allocsvc.allocation.limits import (
    ArmLimits,
    FrictionLimits,
    allocate_with_limits,
    limit_constraints,
)
from allocsvc.core.grasp import grasp_blocks
from allocsvc.core.problem import AllocationProblem
from allocsvc.errors import InvalidRequest

from .problems import random_rotation


def _single_arm(limits: ArmLimits, h: np.ndarray) -> AllocationProblem:
    return AllocationProblem(
        grasp_blocks=grasp_blocks(np.zeros((1, 3)), np.zeros(3)),
        cost_blocks=np.eye(6)[None],
        required_wrench=h,
        arm_names=("solo",),
        limits=(limits,),
    )


@pytest.mark.parametrize("facets", [3, 4, 5, 8, 16])
def test_inner_pyramid_inside_cone_inside_outer_pyramid(facets: int) -> None:
    rng = np.random.default_rng(facets)
    rotation = random_rotation(rng)
    mu = 0.6
    models = {
        model: limit_constraints(
            [
                ArmLimits(
                    rotation_grapple_to_task=rotation,
                    friction=FrictionLimits(mu=mu, model=model, facets=facets),  # type: ignore[arg-type]
                )
            ]
        )
        for model in ("pyramid", "cone", "pyramid_outer")
    }
    counts = dict.fromkeys(models, 0)
    for _ in range(4000):
        f_grapple = np.array([*rng.uniform(-1.0, 1.0, 2) * mu * 1.3, 1.0]) * rng.uniform(0.1, 50)
        phi = np.concatenate([rotation @ f_grapple, rng.normal(size=3)])
        inside = {name: c.max_violation(phi) == 0.0 for name, c in models.items()}
        for name, ok in inside.items():
            counts[name] += ok
        if inside["pyramid"]:
            assert models["cone"].max_violation(phi) <= 1e-12 * np.linalg.norm(phi)
        if inside["cone"]:
            assert inside["pyramid_outer"] or models["pyramid_outer"].max_violation(phi) <= 1e-12
    assert 0 < counts["pyramid"] < counts["cone"] < counts["pyramid_outer"] < 4000


@pytest.mark.parametrize("facets", [3, 4, 6])
def test_pyramid_vertices_touch_the_cone_and_outer_faces_are_tangent(facets: int) -> None:
    mu, normal = 0.5, 10.0
    inner = limit_constraints(
        [ArmLimits(friction=FrictionLimits(mu=mu, model="pyramid", facets=facets))]
    )
    outer = limit_constraints(
        [ArmLimits(friction=FrictionLimits(mu=mu, model="pyramid_outer", facets=facets))]
    )
    for j in range(facets):
        # Inner: vertices on the cone at (2j + 1)π/k, so exactly on two facets.
        alpha = (2 * j + 1) * math.pi / facets
        vertex = np.array([mu * normal * math.cos(alpha), mu * normal * math.sin(alpha), normal])
        linear, _ = inner.slacks(np.concatenate([vertex, np.zeros(3)]))
        assert np.sum(np.abs(linear[1:]) < 1e-12) == 2  # rows after normal_min
        # Outer: face centres at 2πj/k on the cone are on the facet.
        theta = 2 * j * math.pi / facets
        touch = np.array([mu * normal * math.cos(theta), mu * normal * math.sin(theta), normal])
        linear, _ = outer.slacks(np.concatenate([touch, np.zeros(3)]))
        assert np.min(np.abs(linear[1:])) < 1e-12


def test_friction_normal_is_grapple_z_pushing_into_the_load() -> None:
    """One arm holding 98.1 N up at the CoM: feasible if its grapple +z points up (it pushes),
    infeasible if +z points down (it would have to pull)."""
    h = np.array([0.0, 0.0, 98.1, 0.0, 0.0, 0.0])
    up = np.eye(3)
    down = np.diag([1.0, -1.0, -1.0])
    pushing = allocate_with_limits(
        _single_arm(ArmLimits(rotation_grapple_to_task=up, friction=FrictionLimits(mu=0.1)), h)
    )
    assert pushing.status == "optimal" and pushing.method == "closed_form"
    pulling = allocate_with_limits(
        _single_arm(ArmLimits(rotation_grapple_to_task=down, friction=FrictionLimits(mu=0.1)), h)
    )
    assert pulling.status == "infeasible"


def test_bounds_are_applied_in_their_frame() -> None:
    """force_max.x = 1 N in a frame turned 90° about z bounds the task-frame +y force."""
    turn = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])  # x_F = +y_task
    for frame, rotation in (("grapple", turn), ("load", turn), ("task", np.eye(3))):
        limits = ArmLimits(
            rotation_grapple_to_task=turn if frame == "grapple" else np.eye(3),
            frame=frame,  # type: ignore[arg-type]
            rotation_frame_to_task=rotation if frame == "load" else None,  # type: ignore[arg-type]
            force_max=np.array([1.0, np.inf, np.inf]),
        )
        h = np.array([0.0, 5.0, 0.0, 0.0, 0.0, 0.0])
        allocation = allocate_with_limits(_single_arm(limits, h))
        if frame == "task":  # bounds task x: the +y push is free
            assert allocation.status == "optimal" and allocation.method == "closed_form"
        else:
            assert allocation.status == "infeasible", frame


def test_torsion_rows_bound_the_moment_about_the_normal() -> None:
    limits = ArmLimits(friction=FrictionLimits(mu=0.5, torsion_mu=0.01))
    constraints = limit_constraints([limits])
    # f_n = 100 N allows |τ_z| ≤ 1 N m.
    assert constraints.max_violation(np.array([0, 0, 100.0, 0, 0, 0.999])) == 0.0
    assert constraints.max_violation(np.array([0, 0, 100.0, 0, 0, -1.01])) == pytest.approx(0.01)
    names = {name for _, name in constraints.linear_labels + constraints.cone_labels}
    assert names == {"normal_min", "friction_cone", "torsion"}


def test_labels_name_every_member() -> None:
    limits = ArmLimits(
        force_min=np.array([-1.0, -np.inf, -3.0]),
        force_max=np.array([1.0, 2.0, 3.0]),
        torque_max=np.array([np.inf, np.inf, 0.5]),
        force_norm_max=5.0,
        torque_norm_max=1.0,
        friction=FrictionLimits(mu=0.3, normal_min=1.0, normal_max=9.0, model="pyramid"),
    )
    constraints = limit_constraints([None, limits])
    labels = constraints.linear_labels + constraints.cone_labels
    assert {arm for arm, _ in labels} == {1}
    assert [name for _, name in labels] == [
        "force_max.x",
        "force_min.x",
        "force_max.y",
        "force_max.z",
        "force_min.z",
        "torque_max.z",
        "normal_min",
        "normal_max",
        *["friction_pyramid"] * 4,
        "force_norm_max",
        "torque_norm_max",
    ]
    assert constraints.G.shape == (12, 12) and np.all(constraints.G[:, :6] == 0.0)


@pytest.mark.parametrize(
    ("make", "path"),
    [
        (
            lambda: ArmLimits(force_min=np.ones(3), force_max=np.array([2.0, 0.5, 2.0])),
            "/force_max/1",
        ),
        (lambda: ArmLimits(torque_min=np.zeros(3), torque_max=-np.ones(3)), "/torque_max/0"),
        (lambda: ArmLimits(force_norm_max=0.0), "/force_norm_max"),
        (lambda: ArmLimits(frame="load"), "/frame"),
        (lambda: FrictionLimits(mu=-0.1), "/mu"),
        (lambda: FrictionLimits(mu=0.5, facets=2), "/facets"),
        (lambda: FrictionLimits(mu=0.5, normal_min=5.0, normal_max=4.0), "/normal_max"),
        (lambda: FrictionLimits(mu=0.5, torsion_mu=-1.0), "/torsion_mu"),
        (lambda: FrictionLimits(mu=0.5, model="sphere"), "/model"),  # type: ignore[arg-type]
    ],
)
def test_bad_values_are_refused_with_a_relative_pointer(make: object, path: str) -> None:
    with pytest.raises(InvalidRequest) as error:
        make()  # type: ignore[operator]
    assert error.value.path == path


def test_a_nan_slack_does_not_hide_a_violation_elsewhere() -> None:
    """Arm 0 breaks its force bound by 5 N; arm 1's φ is NaN. The minimum of slacks holding a
    NaN is NaN: read as max(0, NaN) it would say "no violation" and the fast path and the
    answer check would call φ within every limit."""
    from allocsvc.allocation.limits.verification import check_answer, fast_path

    limits = [ArmLimits(force_max=np.array([10.0, 10.0, 10.0])) for _ in range(2)]
    constraints = limit_constraints(limits)
    phi = np.zeros(12)
    phi[0] = 15.0  # f_x of arm 0: 5 N beyond its bound of 10 N
    h = np.array([15.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    assert constraints.max_violation(phi) == 5.0  # the violation, read on finite slacks
    phi[6] = math.nan
    assert constraints.max_violation(phi) == math.inf
    assert fast_path(constraints, phi, h) is None
    grasp = np.hstack(list(grasp_blocks(np.zeros((2, 3)), np.zeros(3))))
    assert not check_answer(constraints, grasp, h, phi).limits_ok
