"""Nominal command of the dynamic control level (fig. 1): hand motions plus per-arm wrenches.

No I/O here. For each load-frame state of a trajectory: the CoM motion by rigid-body transfer,
the required wrench h (eq. 6) with gravity and the task wrench, and the optimal distribution
through the same `allocate` as ``solve`` (the distribution is not re-implemented here).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from ..allocation import Allocation, SolveOptions, allocate
from ..core.cost import cost_in_task
from ..core.grasp import grasp_blocks
from ..core.load import STANDARD_GRAVITY_IN_TASK, RigidLoad, required_wrench
from ..core.problem import AllocationProblem
from ..errors import SolverFailed
from .hands import ArmMount, HandStates, hand_states, point_motion, wrench_at_hand
from .trajectory import LoadFrameStates

Array = NDArray[np.float64]

CostFrame = Literal["task", "load", "grapple"]


@dataclass(frozen=True)
class LoadBody:
    """Inertial parameters of the load (its motion comes from the trajectory).

    Attributes
    ----------
    mass
        m [kg], > 0.
    inertia_in_load
        Inertia about the CoM, load-frame axes [kg m²], SPD.
    com_in_load
        CoM in the load frame [m].
    """

    mass: float
    inertia_in_load: Array
    com_in_load: Array = field(default_factory=lambda: np.zeros(3))


@dataclass(frozen=True)
class PlanArm:
    """An arm of a plan: its mount and its cost.

    Attributes
    ----------
    mount
        Base, grapple and hand-in-grapple transforms.
    cost_in_frame
        C_i (6 × 6 SPD) in the axes of `cost_frame`.
    cost_frame
        ``task``, ``load`` or ``grapple``; turned into task axes per sample (§ IV.4 point 5).
    """

    mount: ArmMount
    cost_in_frame: Array = field(default_factory=lambda: np.eye(6))
    cost_frame: CostFrame = "task"


@dataclass(frozen=True)
class Plan:
    """The nominal plan at K samples for n arms.

    Attributes
    ----------
    load_states
        The load-frame states used.
    hands
        One `HandStates` per arm, in arm order.
    com_positions_in_task
        r_c [m], shape (K, 3).
    com_twists_in_task
        [v_c [m/s]; ω [rad/s]], task axes, shape (K, 6).
    com_accelerations_in_task
        [a_c (ordinary) [m/s²]; ω̇ [rad/s²]], task axes, shape (K, 6).
    allocations
        The `allocate` answer per sample (its required wrench is h at the CoM, task axes).
    wrenches_in_task
        φ_i per sample and arm: arm on load at the grapple origin, task axes, (K, n, 6).
    wrenches_at_hands
        The same wrenches at the hand origin in hand axes (still arm on load), (K, n, 6).
    """

    load_states: LoadFrameStates
    hands: tuple[HandStates, ...]
    com_positions_in_task: Array
    com_twists_in_task: Array
    com_accelerations_in_task: Array
    allocations: tuple[Allocation, ...]
    wrenches_in_task: Array
    wrenches_at_hands: Array


def rigid_load_at(
    body: LoadBody,
    states: LoadFrameStates,
    index: int,
    com_motion: tuple[Array, Array, Array] | None = None,
) -> RigidLoad:
    """The `RigidLoad` (CoM motion, task axes) of sample `index` of a load-frame trajectory.

    `com_motion` is ``point_motion(states, body.com_in_load)`` when already computed.
    """
    _, com_velocity, com_acceleration = com_motion or point_motion(
        states.select([index]), body.com_in_load
    )
    row = index if com_motion is not None else 0
    return RigidLoad(
        mass=body.mass,
        inertia_in_load=body.inertia_in_load,
        com_in_load=body.com_in_load,
        transform_load_to_task=states.transform_load_to_task(index),
        com_velocity_in_task=com_velocity[row],
        angular_velocity_in_task=states.angular_velocities_in_task[index],
        com_acceleration_in_task=com_acceleration[row],
        angular_acceleration_in_task=states.angular_accelerations_in_task[index],
    )


def allocation_problem_at(
    body: LoadBody,
    arms: tuple[PlanArm, ...],
    states: LoadFrameStates,
    index: int,
    gravity_in_task: Array = STANDARD_GRAVITY_IN_TASK,
    task_wrench_in_task: Array | None = None,
    com_motion: tuple[Array, Array, Array] | None = None,
) -> AllocationProblem:
    """The ``solve`` problem of sample `index`: the same B, C and h a solve request would give.

    `com_motion` as in `rigid_load_at`.
    """
    load = rigid_load_at(body, states, index, com_motion)
    transform_load = load.transform_load_to_task
    grapples = [transform_load * arm.mount.transform_grapple_to_load for arm in arms]
    costs = []
    for arm, grapple in zip(arms, grapples, strict=True):
        if arm.cost_frame == "load":
            costs.append(cost_in_task(arm.cost_in_frame, transform_load.rotation))
        elif arm.cost_frame == "grapple":
            costs.append(cost_in_task(arm.cost_in_frame, grapple.rotation))
        else:
            costs.append(np.asarray(arm.cost_in_frame, dtype=float))
    positions = np.array([g.translation for g in grapples], dtype=float).reshape(-1, 3)
    return AllocationProblem(
        grasp_blocks=grasp_blocks(positions, load.com_in_task),
        cost_blocks=np.stack(costs),
        required_wrench=required_wrench(load, gravity_in_task, task_wrench_in_task),
        arm_names=tuple(arm.mount.name for arm in arms),
    )


def plan_trajectory(
    body: LoadBody,
    arms: tuple[PlanArm, ...],
    states: LoadFrameStates,
    gravity_in_task: Array = STANDARD_GRAVITY_IN_TASK,
    task_wrench_in_task: Array | None = None,
    options: SolveOptions | None = None,
    allocate_sample: Callable[[int, AllocationProblem, SolveOptions | None], Allocation]
    | None = None,
    check_deadline: Callable[[str], None] | None = None,
) -> Plan:
    """Hand motions and nominal wrenches along `states` (fig. 1, dynamic control level).

    `allocate_sample(index, problem, options)` answers sample `index` instead of `allocate`
    (it may add limits that change along the trajectory, as a robot's effort limits do).
    `check_deadline(stage)`, if given, runs after every sample: it raises to cut a plan that
    overruns its time budget.

    Raises
    ------
    SolverFailed
        If a sample gets no wrenches (cannot happen without limits; kept as a guard).
    """
    mounts = [arm.mount for arm in arms]
    hands = tuple(hand_states(mount, states) for mount in mounts)
    com_motion = point_motion(states, body.com_in_load)
    com, com_velocity, com_acceleration = com_motion
    k, n = len(states), len(arms)
    allocations: list[Allocation] = []
    wrenches = np.zeros((k, n, 6))
    at_hands = np.zeros((k, n, 6))
    for index in range(k):
        problem = allocation_problem_at(
            body, arms, states, index, gravity_in_task, task_wrench_in_task, com_motion
        )
        if allocate_sample is None:
            allocation = allocate(problem, options)
        else:
            allocation = allocate_sample(index, problem, options)
        if allocation.wrenches is None:
            raise SolverFailed(f"no wrenches at sample {index} (status {allocation.status})")
        if check_deadline is not None:
            check_deadline(f"at sample {index} of {k}")
        allocations.append(allocation)
        wrenches[index] = allocation.wrenches
        transform_load = states.transform_load_to_task(index)
        for i, mount in enumerate(mounts):
            grapple = transform_load * mount.transform_grapple_to_load
            at_hands[index, i] = wrench_at_hand(
                allocation.wrenches[i],
                grapple.translation,
                transform_hand_to_task(mount, transform_load),
            )
    return Plan(
        load_states=states,
        hands=hands,
        com_positions_in_task=com,
        com_twists_in_task=np.concatenate([com_velocity, states.angular_velocities_in_task], 1),
        com_accelerations_in_task=np.concatenate(
            [com_acceleration, states.angular_accelerations_in_task], 1
        ),
        allocations=tuple(allocations),
        wrenches_in_task=wrenches,
        wrenches_at_hands=at_hands,
    )


def transform_hand_to_task(mount: ArmMount, transform_load_to_task: pin.SE3) -> pin.SE3:
    """L·G_i·R_i: the hand frame in the task frame (= Base_i·H_i by eq. 1)."""
    return transform_load_to_task * mount.transform_hand_to_load
