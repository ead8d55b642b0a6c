"""Load trajectories: pass-through, C²/C³ at waypoints, no stop unless asked, primitives, samples.

Tolerances: pass-through is exact up to rounding of a few exp/products, 1e-12. Continuity at
a knot t_j compares one-sided values at t_j ∓ ε, ε = 1e-7 s: a continuous quantity moves by
at most 2ε·max|next derivative| ≲ 1e-4 here, while a jump in acceleration would be O(1).
The centred differences across a knot (δ = 1e-5 s) equal the acceleration to within
δ²·|snap|/12 plus rounding 1e-16·|p|/δ² ≈ 1e-5; checked at 1e-3, where a C¹-only curve
would miss by half its acceleration jump, O(1). The time law is C³: the pieces on either side
of a knot agree there in value, velocity, acceleration and jerk to 1e-9 relative (rounding).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from allocsvc.motion.timelaw import CONTINUITY, derivative_weights, hermite, step_basis
from allocsvc.motion.trajectory import (
    LoadFrameStates,
    Waypoint,
    WaypointTrajectory,
    _exp6,
    sample_count,
    sample_times,
    states_from_samples,
)

from .motion_fixtures import random_pose, random_trajectory

SEEDS = [0, 1, 2, 3, 4, 5]
INTERPOLATIONS = ["decoupled", "screw"]


def _stack(states: LoadFrameStates) -> dict[str, np.ndarray]:
    return {
        "position": states.positions_in_task,
        "rotation": states.rotations_load_to_task.reshape(-1, 9),
        "velocity": states.velocities_in_task,
        "omega": states.angular_velocities_in_task,
        "acceleration": states.accelerations_in_task,
        "omega_rate": states.angular_accelerations_in_task,
    }


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("interpolation", INTERPOLATIONS)
def test_passes_through_every_waypoint(seed: int, interpolation: str) -> None:
    rng = np.random.default_rng(seed)
    trajectory = random_trajectory(rng, 7, interpolation, stops=True)  # type: ignore[arg-type]
    states = trajectory.evaluate([w.time_s for w in trajectory.waypoints])
    for k, waypoint in enumerate(trajectory.waypoints):
        error = (
            states.transform_load_to_task(k).homogeneous
            - waypoint.transform_load_to_task.homogeneous
        )
        assert np.max(np.abs(error)) < 1e-12


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("interpolation", INTERPOLATIONS)
def test_is_c2_at_interior_waypoints(seed: int, interpolation: str) -> None:
    rng = np.random.default_rng(10 + seed)
    trajectory = random_trajectory(rng, 6, interpolation)  # type: ignore[arg-type]
    knots = trajectory.basis.knots_s[1:-1]
    eps = 1e-7
    left, right = _stack(trajectory.evaluate(knots - eps)), _stack(trajectory.evaluate(knots + eps))
    for name in left:
        assert np.max(np.abs(left[name] - right[name])) < 1e-4, name
    # Finite-difference check of the acceleration at the knot itself.
    delta = 1e-5
    at = trajectory.evaluate(knots)
    plus, minus = trajectory.evaluate(knots + delta), trajectory.evaluate(knots - delta)
    second = (
        plus.positions_in_task - 2 * at.positions_in_task + minus.positions_in_task
    ) / delta**2
    assert np.max(np.abs(second - at.accelerations_in_task)) < 1e-3
    omega_rate = (plus.angular_velocities_in_task - minus.angular_velocities_in_task) / (2 * delta)
    assert np.max(np.abs(omega_rate - at.angular_accelerations_in_task)) < 1e-3


def test_does_not_stop_at_interior_waypoints_unless_asked() -> None:
    line = [Waypoint(float(t), pin.SE3(np.eye(3), np.array([t, 0.0, 0.0]))) for t in range(4)]
    states = WaypointTrajectory(line).evaluate([1.0, 2.0])
    # The knot derivatives are exact for a uniform motion: full speed, no braking.
    assert np.allclose(states.velocities_in_task, [[1, 0, 0], [1, 0, 0]], atol=1e-14)
    assert np.allclose(states.accelerations_in_task, 0.0, atol=1e-14)
    stopped = [Waypoint(w.time_s, w.transform_load_to_task, stop=w.time_s == 1.0) for w in line]
    states = WaypointTrajectory(stopped).evaluate([1.0, 2.0])
    assert np.allclose(states.velocities_in_task[0], 0.0) and np.allclose(
        states.accelerations_in_task[0], 0.0
    )
    assert states.velocities_in_task[1, 0] > 0.5


@pytest.mark.parametrize("seed", SEEDS)
def test_between_two_stops_a_segment_is_line_plus_slerp_or_a_screw(seed: int) -> None:
    rng = np.random.default_rng(20 + seed)
    a, b = random_pose(rng), random_pose(rng)
    b = pin.SE3(a.rotation @ pin.exp3(pin.log3(a.rotation.T @ b.rotation) * 0.7), b.translation)
    times = np.linspace(0.0, 2.0, 9)
    tau = times / 2
    law = 35 * tau**4 - 84 * tau**5 + 70 * tau**6 - 20 * tau**7  # rest to rest, C³
    decoupled = WaypointTrajectory([Waypoint(0.0, a), Waypoint(2.0, b)]).evaluate(times)
    screw = WaypointTrajectory([Waypoint(0.0, a), Waypoint(2.0, b)], "screw").evaluate(times)
    qa, qb = pin.Quaternion(a.rotation), pin.Quaternion(b.rotation)
    xi = pin.log6(a.actInv(b))
    for k, s in enumerate(law):
        assert np.allclose(
            decoupled.positions_in_task[k], a.translation + s * (b.translation - a.translation)
        )
        assert np.allclose(decoupled.rotations_load_to_task[k], qa.slerp(s, qb).matrix())
        expected = a * pin.exp6(xi * s)
        assert np.allclose(screw.transform_load_to_task(k).homogeneous, expected.homogeneous)


def test_batched_exp6_equals_pinocchio() -> None:
    rng = np.random.default_rng(7)
    twists = np.concatenate([rng.normal(size=(20, 6)), 1e-9 * rng.normal(size=(5, 6))])
    rotations, translations = _exp6(twists)
    for k, twist in enumerate(twists):
        expected = pin.exp6(pin.Motion(twist))
        assert np.allclose(rotations[k], expected.rotation, atol=1e-14)
        assert np.allclose(translations[k], expected.translation, atol=1e-14)


def test_rest_to_rest_numbers_for_two_waypoints() -> None:
    # s = 35τ⁴ − 84τ⁵ + 70τ⁶ − 20τ⁷, τ = t/2: s(¼) = 1156/16384, ṡ = 140τ³(1−τ)³/2,
    # s̈ = 420τ²(1−τ)²(1−2τ)/4.
    basis = step_basis([0.0, 2.0])
    value, rate, rate2 = basis.evaluate(np.array([0.0, 0.5, 1.0, 1.5, 2.0]), 1)
    assert np.allclose(value, [0, 1156 / 16384, 0.5, 1 - 1156 / 16384, 1], atol=1e-14)
    assert np.allclose(rate, [0, 0.46142578125, 1.09375, 0.46142578125, 0], atol=1e-13)
    assert np.allclose(rate2, [0, 1.845703125, 0, -1.845703125, 0], atol=1e-12)


@pytest.mark.parametrize("seed", SEEDS)
def test_hermite_pieces_match_their_end_data(seed: int) -> None:
    rng = np.random.default_rng(30 + seed)
    m = CONTINUITY + 1
    data = rng.normal(size=(4, 2 * m))
    h = rng.uniform(0.1, 3.0, 4)
    for order in range(m):
        assert np.allclose(hermite(np.zeros(4), h, data, order), data[:, order])
        assert np.allclose(hermite(np.ones(4), h, data, order), data[:, m + order])


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("ends", ["rest", "free"])
def test_step_functions_are_c3_at_every_knot(seed: int, ends: str) -> None:
    rng = np.random.default_rng(60 + seed)
    knots = np.concatenate([[0.0], np.cumsum(rng.uniform(0.2, 2.0, 7))])
    basis = step_basis(knots, stops=rng.integers(0, 2, knots.size).astype(bool), ends=ends)  # type: ignore[arg-type]

    def derivative(segment: int, local_s: float, k: int, order: int) -> float:
        """Derivative `order` of β_k on one piece, evaluated on that piece at local_s."""
        j, steps = np.array([segment]), np.array([k])
        h = basis.knots_s[j + 1] - basis.knots_s[j]
        data = np.concatenate(
            [
                (j >= steps).astype(float)[:, None],
                basis.knot_derivatives(j, steps),
                (j + 1 >= steps).astype(float)[:, None],
                basis.knot_derivatives(j + 1, steps),
            ],
            axis=1,
        )
        return float(hermite(np.array([local_s]), h, data, order)[0])

    for k in range(1, knots.size):
        for knot in range(1, knots.size - 1):
            for order in range(CONTINUITY + 1):
                left = derivative(knot - 1, 1.0, k, order)  # the piece before the knot
                right = derivative(knot, 0.0, k, order)  # the piece after it
                assert abs(left - right) <= 1e-9 * (1 + abs(left)), (k, knot, order)
            assert abs(derivative(knot, 0.0, k, 0) - float(knot >= k)) < 1e-15  # passes


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("ends", ["rest", "free"])
def test_knot_derivatives_are_exact_for_quartics(seed: int, ends: str) -> None:
    rng = np.random.default_rng(40 + seed)
    knots = np.cumsum(rng.uniform(0.1, 2.0, 8))
    c = rng.normal(size=5)
    values = np.polynomial.polynomial.polyval(knots, c)
    exact = [
        np.polynomial.polynomial.polyval(knots, np.polynomial.polynomial.polyder(c, d))
        for d in (1, 2, 3)
    ]
    basis = step_basis(knots, ends=ends)  # type: ignore[arg-type]
    nodes = basis.window_start[:, None] + np.arange(basis.weights.shape[2])[None, :]
    estimate = np.einsum("jdc,jc->jd", basis.weights, values[nodes])
    inner = slice(None) if ends == "free" else slice(1, -1)
    for d in range(3):
        assert np.allclose(estimate[inner, d], exact[d][inner], rtol=1e-8, atol=1e-8)
    if ends == "rest":
        assert np.all(estimate[[0, -1]] == 0.0)
    assert np.allclose(derivative_weights(np.array([0.0, 1.0]), 0.0, 3), [[-1, 1], [0, 0], [0, 0]])


def test_sample_grid_includes_the_end() -> None:
    assert np.allclose(sample_times(0.0, 1.0, 4.0), [0, 0.25, 0.5, 0.75, 1.0])
    assert np.allclose(sample_times(0.0, 1.0, 3.0), [0, 1 / 3, 2 / 3, 1.0])
    assert sample_times(0.0, 1.0, 3.0)[-1] == 1.0
    assert np.allclose(sample_times(0.5, 0.7, 10.0), [0.5, 0.6, 0.7])
    for start, end, rate in [(0, 1, 4), (0, 1, 3), (0.5, 0.7, 10), (0, 3.3, 7.7), (1, 1.01, 1)]:
        assert sample_count(start, end, rate) == sample_times(start, end, rate).size


def test_samples_keep_given_derivatives_and_fill_the_others() -> None:
    times = [0.0, 1.0, 2.0]
    transforms = [pin.SE3(np.eye(3), np.array([t, 0.0, 0.0])) for t in times]
    given = np.array([9.0, 0, 0, 0, 0, 0])
    states = states_from_samples(times, transforms, [None, given, None], [None] * 3)
    assert np.allclose(states.velocities_in_task[[0, 2]], [[1, 0, 0], [1, 0, 0]])
    assert np.allclose(states.velocities_in_task[1], [9, 0, 0])
    zero = states_from_samples(times, transforms, [None] * 3, [None] * 3, fill="zero")
    assert np.allclose(zero.velocities_in_task, 0.0)
    single = states_from_samples([0.0], transforms[:1], [None], [None])
    assert np.allclose(single.velocities_in_task, 0.0)


def test_times_outside_the_span_are_refused() -> None:
    trajectory = WaypointTrajectory(
        [Waypoint(0.0, pin.SE3.Identity()), Waypoint(1.0, pin.SE3.Identity())]
    )
    with pytest.raises(ValueError):
        trajectory.evaluate([1.5])
    with pytest.raises(ValueError):
        WaypointTrajectory([Waypoint(0.0, pin.SE3.Identity()), Waypoint(0.0, pin.SE3.Identity())])
