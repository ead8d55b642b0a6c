"""The required wrench h (eq. 6) and a rigid-body step that checks it."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from allocsvc.core import RigidLoad, required_wrench, solve_closed_form
from allocsvc.core.grasp import grasp_blocks
from allocsvc.core.load import momentum_rate
from allocsvc.core.problem import AllocationProblem

from ..random_problems import random_rotation, random_spd


def random_load(rng: np.random.Generator) -> RigidLoad:
    return RigidLoad(
        mass=float(rng.uniform(1, 20)),
        inertia_in_load=random_spd(rng, 3, 0.3),
        com_in_load=rng.normal(size=3) * 0.1,
        transform_load_to_task=pin.SE3(random_rotation(rng), rng.normal(size=3)),
        com_velocity_in_task=rng.normal(size=3),
        angular_velocity_in_task=rng.normal(size=3),
        com_acceleration_in_task=rng.normal(size=3),
        angular_acceleration_in_task=rng.normal(size=3),
    )


def test_static_hold_needs_minus_m_g() -> None:
    load = RigidLoad(mass=10.0, inertia_in_load=np.eye(3))
    np.testing.assert_allclose(required_wrench(load), [0, 0, 98.1, 0, 0, 0], atol=1e-12)


@pytest.mark.parametrize("seed", range(10))
def test_momentum_rate_is_newton_euler_with_classical_acceleration(seed: int) -> None:
    """[m·a_c; I_w·ω̇ + ω×(I_w·ω)]: Pinocchio's spatial-acceleration offset is undone."""
    load = random_load(np.random.default_rng(seed))
    inertia_w = load.inertia_in_task
    omega = load.angular_velocity_in_task
    expected = np.concatenate(
        [
            load.mass * load.com_acceleration_in_task,
            inertia_w @ load.angular_acceleration_in_task + np.cross(omega, inertia_w @ omega),
        ]
    )
    np.testing.assert_allclose(momentum_rate(load), expected, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("seed", range(10))
def test_task_wrench_and_gravity_enter_with_their_signs(seed: int) -> None:
    """h = [m(a_c − g) + f_task; … + t_task]."""
    rng = np.random.default_rng(seed)
    load = random_load(rng)
    gravity = rng.normal(size=3)
    task = rng.normal(size=6)
    h = required_wrench(load, gravity, task)
    expected = momentum_rate(load) + task
    expected[:3] -= load.mass * gravity
    np.testing.assert_allclose(h, expected, atol=1e-12)


def test_inertia_is_rotated_into_task_axes() -> None:
    rotation = pin.utils.rotate("z", np.pi / 2)
    load = RigidLoad(
        mass=1.0,
        inertia_in_load=np.diag([0.1, 0.2, 0.3]),
        transform_load_to_task=pin.SE3(rotation, np.zeros(3)),
    )
    np.testing.assert_allclose(load.inertia_in_task, np.diag([0.2, 0.1, 0.3]), atol=1e-15)


@pytest.mark.parametrize("seed", range(8))
def test_rigid_body_step_accelerates_as_commanded(seed: int) -> None:
    """Apply the allocated φ, gravity and the environment's reaction to a free rigid body.

    Newton-Euler of the body under the *applied* wrenches (not via `required_wrench`) must give
    back the commanded CoM acceleration and angular acceleration.
    """
    rng = np.random.default_rng(seed)
    load = random_load(rng)
    gravity = np.array([0.0, 0.0, -9.81])
    task = rng.normal(size=6)
    positions = load.com_in_task + rng.normal(size=(3, 3)) * 0.5
    problem = AllocationProblem(
        grasp_blocks(positions, load.com_in_task),
        np.stack([random_spd(rng, 6) for _ in range(3)]),
        required_wrench(load, gravity, task),
        ("a", "b", "c"),
    )
    phi = solve_closed_form(problem).wrenches
    force = phi[:, :3].sum(axis=0) + load.mass * gravity - task[:3]
    torque = (
        sum(phi[i, 3:] + np.cross(positions[i] - load.com_in_task, phi[i, :3]) for i in range(3))
        - task[3:]
    )
    inertia_w = load.inertia_in_task
    omega = load.angular_velocity_in_task
    a_c = force / load.mass
    omega_dot = np.linalg.solve(inertia_w, torque - np.cross(omega, inertia_w @ omega))
    np.testing.assert_allclose(a_c, load.com_acceleration_in_task, atol=1e-10)
    np.testing.assert_allclose(omega_dot, load.angular_acceleration_in_task, atol=1e-9)
