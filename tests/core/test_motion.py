"""Hand kinematics (eq. 1–5): closure, finite differences, rigid grasp, coordinates, wrenches.

Tolerances: closure is exact algebra, 1e-12 [m] and [-]. Hand twists against central
differences of the hand poses with δ = 1e-5 s: truncation δ²·|p'''|/6 ≈ 1e-9 plus rounding
1e-16/δ ≈ 1e-11, checked at 1e-6. Accelerations against central differences of the analytic
twists (same δ, same bound) at 1e-6, and against second differences of the poses with
δ = 2e-4 s (truncation δ²·|p''''|/12 ≈ 3e-9·|p''''|, |p''''| ≲ 1e3 m/s⁴ for these short,
fast random segments; rounding 1e-16·|p|/δ² ≈ 1e-8) at 1e-4.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from allocsvc.core.spatial import rotation_from_quaternion, rotation_from_rpy
from allocsvc.motion.hands import (
    ArmMount,
    continuous_quaternions,
    coordinates_from_transform,
    hand_states,
    point_motion,
    transform_from_coordinates,
    transform_hand_to_base,
    wrench_at_hand,
)

from .motion_fixtures import random_mount, random_pose, random_trajectory, times_away_from_knots

SEEDS = [0, 1, 2, 3, 4]


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("interpolation", ["decoupled", "screw"])
def test_closure_of_the_transformation_graph_at_every_sample(seed: int, interpolation: str) -> None:
    rng = np.random.default_rng(seed)
    trajectory = random_trajectory(rng, 6, interpolation)  # type: ignore[arg-type]
    states = trajectory.evaluate(np.linspace(trajectory.start_s, trajectory.end_s, 101))
    for mount in (random_mount(rng, "a"), random_mount(rng, "b")):
        hands = hand_states(mount, states)
        for k in range(len(states)):
            left = states.transform_load_to_task(k) * mount.transform_grapple_to_load
            left = left * mount.transform_hand_to_grapple  # L·G_i·R_i
            right = mount.transform_base_to_task * hands.transform_hand_to_base(k)  # Base_i·H_i
            assert np.max(np.abs(left.homogeneous - right.homogeneous)) < 1e-12
            scalar = transform_hand_to_base(mount, states.transform_load_to_task(k))  # eq. 2
            assert (
                np.max(np.abs(scalar.homogeneous - hands.transform_hand_to_base(k).homogeneous))
                < 1e-12
            )


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("interpolation", ["decoupled", "screw"])
def test_hand_twist_and_acceleration_are_derivatives_of_the_hand_poses(
    seed: int, interpolation: str
) -> None:
    rng = np.random.default_rng(100 + seed)
    trajectory = random_trajectory(rng, 5, interpolation)  # type: ignore[arg-type]
    mount = random_mount(rng, "a")
    times = times_away_from_knots(trajectory, 20, 3e-3, rng)

    def hands_at(t: np.ndarray):  # type: ignore[no-untyped-def]
        return hand_states(mount, trajectory.evaluate(t))

    delta = 1e-5
    now, plus, minus = hands_at(times), hands_at(times + delta), hands_at(times - delta)
    velocity = (plus.positions_in_base - minus.positions_in_base) / (2 * delta)
    omega = np.array(
        [
            pin.log3(p @ m.T)
            for p, m in zip(plus.rotations_hand_to_base, minus.rotations_hand_to_base, strict=True)
        ]
    ) / (2 * delta)  # base axes: R(t+δ)·R(t−δ)ᵀ = exp([ω]·2δ) + O(δ³)
    assert np.max(np.abs(velocity - now.twists_in_base[:, :3])) < 1e-6
    assert np.max(np.abs(omega - now.twists_in_base[:, 3:])) < 1e-6
    acceleration = (plus.twists_in_base - minus.twists_in_base) / (2 * delta)
    assert np.max(np.abs(acceleration - now.accelerations_in_base)) < 1e-6

    wide = 2e-4
    wide_plus, wide_minus = hands_at(times + wide), hands_at(times - wide)
    second_difference = (
        wide_plus.positions_in_base - 2 * now.positions_in_base + wide_minus.positions_in_base
    ) / wide**2  # the ORDINARY acceleration of the hand origin, centripetal terms included
    assert np.max(np.abs(second_difference - now.accelerations_in_base[:, :3])) < 1e-4


@pytest.mark.parametrize("seed", SEEDS)
def test_two_hands_on_a_rigid_load_keep_their_relative_pose(seed: int) -> None:
    rng = np.random.default_rng(200 + seed)
    trajectory = random_trajectory(rng, 5, "screw")
    states = trajectory.evaluate(np.linspace(trajectory.start_s, trajectory.end_s, 57))
    a, b = random_mount(rng, "a"), random_mount(rng, "b")
    hands_a, hands_b = hand_states(a, states), hand_states(b, states)
    expected = a.transform_hand_to_load.actInv(b.transform_hand_to_load)
    for k in range(len(states)):
        hand_a = a.transform_base_to_task * hands_a.transform_hand_to_base(k)
        hand_b = b.transform_base_to_task * hands_b.transform_hand_to_base(k)
        relative = hand_a.actInv(hand_b)
        assert np.max(np.abs(relative.homogeneous - expected.homogeneous)) < 1e-12
    # Their origins' velocities differ by ω × (lever between them): a rigid-body field.
    va = np.array([a.transform_base_to_task.rotation @ v for v in hands_a.twists_in_base[:, :3]])
    vb = np.array([b.transform_base_to_task.rotation @ v for v in hands_b.twists_in_base[:, :3]])
    pa, _, _ = point_motion(states, a.transform_hand_to_load.translation)
    pb, _, _ = point_motion(states, b.transform_hand_to_load.translation)
    assert np.allclose(vb - va, np.cross(states.angular_velocities_in_task, pb - pa), atol=1e-12)


def test_constant_rate_rotation_gives_omega_cross_r_and_centripetal_acceleration() -> None:
    from allocsvc.motion.trajectory import states_from_samples

    omega = 2.0
    times = np.linspace(0.0, 1.0, 5)
    transforms = [pin.SE3(pin.exp3(np.array([0.0, 0.0, omega * t])), np.zeros(3)) for t in times]
    twist = np.array([0.0, 0.0, 0.0, 0.0, 0.0, omega])
    states = states_from_samples(
        times, transforms, [twist] * times.size, [np.zeros(6)] * times.size
    )
    mount = ArmMount("a", transform_grapple_to_load=pin.SE3(np.eye(3), np.array([1.0, 0.0, 0.0])))
    hands = hand_states(mount, states)
    r = hands.positions_in_base
    assert np.allclose(r, np.stack([np.cos(omega * times), np.sin(omega * times), 0 * times], 1))
    assert np.allclose(hands.twists_in_base[:, :3], np.cross([0.0, 0.0, omega], r), atol=1e-14)
    assert np.allclose(hands.accelerations_in_base[:, :3], -(omega**2) * r, atol=1e-14)


@pytest.mark.parametrize("seed", SEEDS)
def test_coordinates_round_trip_away_from_the_singularity(seed: int) -> None:
    rng = np.random.default_rng(300 + seed)
    for _ in range(50):
        x = np.concatenate(
            [
                rng.uniform(-2, 2, 3),
                [rng.uniform(-3.1, 3.1), rng.uniform(-1.47, 1.47), rng.uniform(-3.1, 3.1)],
            ]
        )
        transform = transform_from_coordinates(x)
        back, near_singular = coordinates_from_transform(transform)
        assert not near_singular
        assert np.allclose(back, x, atol=1e-10)
        # R = Rz(Φ)·Ry(Θ)·Rx(Ψ), built independently.
        roll, pitch, yaw = x[3:]
        cz, sz, cy, sy = np.cos(yaw), np.sin(yaw), np.cos(pitch), np.sin(pitch)
        cx, sx = np.cos(roll), np.sin(roll)
        rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
        ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
        rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
        assert np.allclose(transform.rotation, rz @ ry @ rx, atol=1e-14)
    for _ in range(20):  # pose → coordinates → pose for arbitrary poses
        transform = random_pose(rng)
        x, near_singular = coordinates_from_transform(transform)
        if not near_singular:
            assert np.allclose(transform_from_coordinates(x).homogeneous, transform.homogeneous)


def test_near_singular_flag_at_pitch_pi_over_2() -> None:
    _, flagged = coordinates_from_transform(
        pin.SE3(rotation_from_rpy([0.3, np.pi / 2, 0.2]), np.zeros(3))
    )
    assert flagged
    _, flagged = coordinates_from_transform(
        pin.SE3(rotation_from_rpy([0.3, 1.5, 0.2]), np.zeros(3))
    )
    assert not flagged


@pytest.mark.parametrize("seed", SEEDS)
def test_wrench_at_hand_equals_pinocchio_force_transport(seed: int) -> None:
    rng = np.random.default_rng(400 + seed)
    wrench = rng.normal(size=6)
    grapple = random_pose(rng)
    hand = random_pose(rng)
    # The wrench at the grapple origin in task axes is the force of a frame (I, g); carry it to
    # the task origin, then express it in the hand frame at the hand origin.
    at_origin = pin.SE3(np.eye(3), grapple.translation).act(pin.Force(wrench[:3], wrench[3:]))
    expected = hand.actInv(at_origin).vector
    assert np.allclose(wrench_at_hand(wrench, grapple.translation, hand), expected, atol=1e-12)


def test_quaternions_are_sign_continuous() -> None:
    angles = np.linspace(0, 4 * np.pi, 50)
    rotations = np.array([pin.exp3(np.array([0.0, 0.0, a])) for a in angles])
    quaternions = continuous_quaternions(rotations)
    assert quaternions[0, 3] >= 0
    assert np.all(np.sum(quaternions[1:] * quaternions[:-1], axis=1) >= 0)
    for q, r in zip(quaternions, rotations, strict=True):
        assert np.allclose(rotation_from_quaternion(q), r, atol=1e-12)


def test_the_motion_core_imports_neither_zenoh_nor_cli_libraries() -> None:
    import subprocess
    import sys

    code = (
        "import sys, allocsvc.motion.hands, allocsvc.motion.trajectory, allocsvc.motion.timelaw; "
        "print(sorted(m for m in ('zenoh', 'matplotlib', 'tqdm', 'orjson', 'fastjsonschema') "
        "if m in sys.modules))"
    )
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    )
    assert result.stdout.strip() == "[]"
