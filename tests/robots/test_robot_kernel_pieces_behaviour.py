"""Pieces of the robot kernel that the arms of the other tests rarely reach, against oracles
written apart: the rotation's log near a half turn and at small angles (Pinocchio's ``log3``),
the IK's damped step when its Gram matrix is not numerically positive definite (the push-through
identity Jᵀ(JJᵀ + λ²I)⁻¹ = (JᵀJ + λ²I)⁻¹Jᵀ, well conditioned), and whether the states of a map
keep the same joints (the flag that lets a plan's effort rows be stacked).
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from allocsvc.kernels import robot_rows
from allocsvc.robots.arm_robot import placement_rows, robot_maps, torque_maps

from .test_torque_map_behaviour import GRAVITY, ur5


def _rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    return np.asarray(pin.exp3(angle * axis / np.linalg.norm(axis)))


@pytest.mark.parametrize(
    "angles",
    [
        # cos θ ≤ −0.99: the axis from R's diagonal, every axis component non-zero
        [math.pi - 0.14, math.pi - 0.05, math.pi - 1e-3, math.pi - 1e-6],
        # the general branch, down to small angles
        [2.0, 0.3, 1e-2, 1e-3],
    ],
    ids=["near_a_half_turn", "general"],
)
def test_the_rotation_log_is_pinocchio_s(angles: list[float]) -> None:
    rng = np.random.default_rng(41)
    out = np.empty(3)
    for angle in angles:
        for _ in range(6):
            axis = rng.normal(size=3)
            rotation = _rotation(axis, angle)
            theta = robot_rows.log3_into(rotation.reshape(-1).copy(), 0, out, 0)
            expected = np.asarray(pin.log3(rotation))
            assert theta == pytest.approx(np.linalg.norm(expected), rel=1e-12)
            np.testing.assert_allclose(out, expected, rtol=0, atol=1e-13 * angle)


def test_the_rotation_log_takes_the_skew_formula_wherever_it_is_the_accurate_one() -> None:
    """Angles of 0.14–0.2 rad, where cos θ > −0.99: θ·s / (2 sin θ) from the skew part is
    right to round-off (as Pinocchio's), while the axis from R's diagonal divides round-off
    by 1 − cos θ ≈ 0.01–0.02 and is some ten times further off."""
    rng = np.random.default_rng(43)
    out = np.empty(3)
    for angle in (0.1416, 0.145, 0.15, 0.2):
        for _ in range(30):
            rotation = _rotation(rng.normal(size=3), angle)
            robot_rows.log3_into(rotation.reshape(-1).copy(), 0, out, 0)
            np.testing.assert_allclose(out, np.asarray(pin.log3(rotation)), rtol=0, atol=5e-16)


def _definite_as_the_kernel_tests_it(gram: np.ndarray) -> bool:
    """The damped step's own test: a Cholesky pivot ≤ 0 (or NaN) means not definite."""
    factor = np.zeros((6, 6))
    for r in range(6):
        for c in range(r + 1):
            total = gram[r, c]
            for k in range(c):
                total -= factor[r, k] * factor[c, k]
            if r == c:
                if not total > 0.0:
                    return False
                factor[r, r] = math.sqrt(total)
            else:
                factor[r, c] = total / factor[c, c]
    return True


def test_the_damped_step_without_a_cholesky_factor_is_the_damped_least_squares_step() -> None:
    """Jacobians of 1–3 columns with a damping λ of 1e-8…1e-7: J Jᵀ + λ²I is then positive
    definite in exact arithmetic but not numerically (λ² ≈ round-off), so the step falls back
    to Gaussian elimination with partial pivoting; its answer is still (JᵀJ + λ²I)⁻¹Jᵀ e. A Gram
    whose elimination meets an exact zero pivot (singular to working precision) gives no
    finite step; such cases are counted apart and must stay the exception."""
    rng = np.random.default_rng(11)
    fallbacks, singular = 0, 0
    for case in range(60):
        nv = 1 + case % 3
        jacobian = rng.normal(size=(6, nv))
        damping = 10.0 ** rng.uniform(-8.0, -7.0)
        gram = jacobian @ jacobian.T + damping * damping * np.eye(6)
        if _definite_as_the_kernel_tests_it(gram):
            continue  # the Cholesky route
        error = jacobian @ rng.normal(size=nv)
        step = np.empty(nv)
        with np.errstate(divide="ignore", invalid="ignore"):
            robot_rows.damped_step(jacobian, error, damping, step)
        if not np.isfinite(step).all():
            singular += 1
            continue
        fallbacks += 1
        expected = np.linalg.solve(
            jacobian.T @ jacobian + damping * damping * np.eye(nv), jacobian.T @ error
        )
        np.testing.assert_allclose(step, expected, rtol=0, atol=1e-12 * np.abs(expected).max())
    assert fallbacks >= 8 and singular <= 1, (fallbacks, singular)


def test_a_map_says_whether_its_states_keep_the_same_joints() -> None:
    """A UR5 at three states with the same finite limits keeps every joint at each (uniform);
    one state with joint 3 unbounded keeps five there: not uniform, and that state's kept
    joints say which."""
    arm = ur5()
    count = 3
    q = arm.q + np.linspace(0.0, 0.2, count)[:, None]
    path = (q, np.zeros((count, 6)), np.zeros((count, 6)))
    grapples = np.tile([0.4, 0.1, 0.5], (count, 1))
    maps = torque_maps(arm, path, grapples, GRAVITY)
    assert maps.uniform is True
    assert maps.kept.all()
    limits = np.tile(arm.effort_limit, (count, 1))
    limits[1, 3] = math.inf
    state = np.concatenate(path, axis=1)
    grapple_rows = np.zeros((count, robot_rows.POSE_FIELDS))
    grapple_rows[:, 0:9:4] = 1.0
    grapple_rows[:, robot_rows.POSE_TRANSLATION :] = grapples
    placements = placement_rows([arm] * count, grapple_rows, GRAVITY)
    uneven = robot_maps(arm, state, placements, limits)
    assert uneven.uniform is False
    assert uneven.kept[[0, 2]].all()
    assert uneven.kept[1].tolist() == [True, True, True, False, True, True]
