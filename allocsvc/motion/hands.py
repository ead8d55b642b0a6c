"""Coordinated nominal motion of the hands (eq. 1–5) and the rigid-body transfers it needs.

Grasping condition (eq. 1): L(t)·G_i·R_i = Base_i·H_i(t), hence (eq. 2)
H_i(t) = Base_i⁻¹·L(t)·G_i·R_i. Generalized coordinates (eq. 3) x_i = (p, Ψ, Θ, Φ) with
R = Rz(Φ)·Ry(Θ)·Rx(Ψ) (docs/design.md §3).

Reference points and axes (docs/design.md §3): a hand's twist is the velocity of the hand-frame
origin and ω in its base frame's axes; its acceleration is the ordinary one (centripetal terms
included). The load state comes in at the load-frame origin in task axes (`trajectory`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from ..core.spatial import quaternion_from_rotation, rotation_from_rpy, rpy_from_rotation, skew
from .trajectory import LoadFrameStates

Array = NDArray[np.float64]


@dataclass(frozen=True)
class ArmMount:
    """Where an arm stands and how it holds the load (constant transforms of fig. 2).

    Attributes
    ----------
    name
        Unique arm name.
    transform_base_to_task
        Base_i: the arm's base frame in the task frame.
    transform_grapple_to_load
        G_i: the grapple frame in the load frame.
    transform_hand_to_grapple
        R_i: the hand frame in the grapple frame, as it was when the hand closed.
    """

    name: str
    transform_base_to_task: pin.SE3 = field(default_factory=pin.SE3.Identity)
    transform_grapple_to_load: pin.SE3 = field(default_factory=pin.SE3.Identity)
    transform_hand_to_grapple: pin.SE3 = field(default_factory=pin.SE3.Identity)

    @property
    def transform_hand_to_load(self) -> pin.SE3:
        """G_i·R_i: the hand frame in the load frame (constant while grasped)."""
        return self.transform_grapple_to_load * self.transform_hand_to_grapple


def transform_hand_to_base(arm: ArmMount, transform_load_to_task: pin.SE3) -> pin.SE3:
    """H_i = Base_i⁻¹·L·G_i·R_i (eq. 2) for one load pose."""
    return arm.transform_base_to_task.actInv(transform_load_to_task * arm.transform_hand_to_load)


@dataclass(frozen=True)
class HandStates:
    """One arm's nominal hand motion at K times, base-frame axes, shapes (K, …).

    Attributes
    ----------
    times_s
        t [s], shape (K,).
    rotations_hand_to_base
        Rotation of H_i, shape (K, 3, 3).
    positions_in_base
        Hand origin in the base frame [m], shape (K, 3).
    twists_in_base
        [velocity of the hand origin [m/s]; ω [rad/s]], base axes, shape (K, 6).
    accelerations_in_base
        [ordinary acceleration of the hand origin [m/s²]; ω̇ [rad/s²]], base axes, (K, 6).
    """

    times_s: Array
    rotations_hand_to_base: Array
    positions_in_base: Array
    twists_in_base: Array
    accelerations_in_base: Array

    def __len__(self) -> int:
        return int(self.times_s.size)

    def transform_hand_to_base(self, index: int) -> pin.SE3:
        """H_i(t_index) as a pin.SE3."""
        return pin.SE3(self.rotations_hand_to_base[index], self.positions_in_base[index])


def point_motion(states: LoadFrameStates, point_in_load: ArrayLike) -> tuple[Array, Array, Array]:
    """Position, velocity, ordinary acceleration of a point fixed in the load, task axes.

    r = R_L·p_L, then p = o + r, v = v_o + ω × r, a = a_o + ω̇ × r + ω × (ω × r) — the rigid
    body transfer from the load-frame origin o.

    Returns
    -------
    positions [m], velocities [m/s], accelerations [m/s²], each shape (K, 3), task axes.
    """
    lever = np.einsum("kij,j->ki", states.rotations_load_to_task, np.asarray(point_in_load, float))
    omega = states.angular_velocities_in_task
    positions = states.positions_in_task + lever
    velocities = states.velocities_in_task + np.cross(omega, lever)
    accelerations = (
        states.accelerations_in_task
        + np.cross(states.angular_accelerations_in_task, lever)
        + np.cross(omega, np.cross(omega, lever))
    )
    return positions, velocities, accelerations


def hand_states(arm: ArmMount, states: LoadFrameStates) -> HandStates:
    """The nominal hand motion of `arm` along the load-frame states (eq. 2, differentiated).

    The hand is rigidly attached to the load, so its origin moves like a load point and its ω
    is the load's; both are then re-expressed in the base axes (Base_i is inertially fixed).
    """
    hand_in_load = arm.transform_hand_to_load
    base = arm.transform_base_to_task
    rotation_base_t = base.rotation.T
    positions, velocities, accelerations = point_motion(states, hand_in_load.translation)
    rotations = np.einsum(
        "ij,kjl,lm->kim", rotation_base_t, states.rotations_load_to_task, hand_in_load.rotation
    )
    twists = np.concatenate(
        [velocities @ rotation_base_t.T, states.angular_velocities_in_task @ rotation_base_t.T],
        axis=1,
    )
    hand_accelerations = np.concatenate(
        [
            accelerations @ rotation_base_t.T,
            states.angular_accelerations_in_task @ rotation_base_t.T,
        ],
        axis=1,
    )
    return HandStates(
        times_s=states.times_s,
        rotations_hand_to_base=rotations,
        positions_in_base=(positions - base.translation) @ rotation_base_t.T,
        twists_in_base=twists,
        accelerations_in_base=hand_accelerations,
    )


def coordinates_from_transform(transform: pin.SE3) -> tuple[Array, bool]:
    """Generalized coordinates x = (p1, p2, p3, Ψ, Θ, Φ) of eq. 3 [m, rad] and the flag.

    The angles are roll, pitch, yaw with R = Rz(Φ)·Ry(Θ)·Rx(Ψ), pitch in [−π/2, π/2]; the flag
    is True when |cos Θ| < 1e-3 (near the roll-yaw singularity, where the angles are not unique).
    """
    rpy, near_singular = rpy_from_rotation(transform.rotation)
    return np.concatenate([np.asarray(transform.translation, dtype=float), rpy]), near_singular


def transform_from_coordinates(coordinates: ArrayLike) -> pin.SE3:
    """The pose of generalized coordinates x = (p1, p2, p3, Ψ, Θ, Φ) [m, rad] (eq. 3)."""
    x = np.asarray(coordinates, dtype=float)
    return pin.SE3(rotation_from_rpy(x[3:]), x[:3])


def continuous_quaternions(rotations: Array) -> Array:
    """Unit quaternions [x, y, z, w] of (K, 3, 3) rotations, sign-continuous along K.

    The first has w ≥ 0; each next one is the sign with a non-negative dot product with its
    predecessor, so a client interpolating consecutive samples never takes the long way.
    """
    quaternions = np.array([quaternion_from_rotation(r) for r in rotations]).reshape(-1, 4)
    for k in range(1, quaternions.shape[0]):
        if quaternions[k] @ quaternions[k - 1] < 0.0:
            quaternions[k] = -quaternions[k]
    return quaternions


def wrench_at_hand(
    wrench_at_grapple_in_task: ArrayLike,
    grapple_position_in_task: ArrayLike,
    transform_hand_to_task: pin.SE3,
) -> Array:
    """The same wrench reduced to the hand origin, in hand axes [N], [N m].

    The force is unchanged; the torque about the hand origin h is t + (g − h) × f; then both
    are rotated into hand axes. Direction is kept: an arm's wrench on the load stays the arm's
    wrench on the load (the load's wrench on the hand is its negative).

    Parameters
    ----------
    wrench_at_grapple_in_task
        [force; torque about the grapple origin], task axes (solve's convention), shape (6,).
    grapple_position_in_task
        Grapple origin g in the task frame [m].
    transform_hand_to_task
        The hand frame in the task frame (Base_i·H_i = L·G_i·R_i).
    """
    w = np.asarray(wrench_at_grapple_in_task, dtype=float)
    lever = np.asarray(grapple_position_in_task, dtype=float) - transform_hand_to_task.translation
    torque = w[3:] + skew(lever) @ w[:3]  # (g − h) × f; np.cross costs 10× more on 3-vectors
    rotation_t = transform_hand_to_task.rotation.T
    return np.concatenate([rotation_t @ w[:3], rotation_t @ torque])
