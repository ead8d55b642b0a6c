"""Stiff 6-D grasp springs between the hands and the grapple frames, and the wrist sensors.

Each grasp i is a spring-damper between the hand frame H_i and the (true) grapple frame G_i of
the load; when unstretched they coincide (the grasp transform R_i of eq. 1 is the identity). With
the hand pose and velocity (task frame) and the grapple's, the wrench the hand applies *to the
load*, at the grapple origin, task axes, is

    f_i = k_t (p_H − p_G) + c_t (v_H − v_G)
    t_i = k_r log(R_H R_Gᵀ) + c_r (ω_H − ω_G)

(isotropic stiffness and damping, so the result does not depend on the axes they are stated in).
The wrist sensor of hand i reads the reaction — the load's wrench on the hand — at the hand
origin, in hand axes: ``(R_Hᵀ (−f_i), R_Hᵀ (−t_i + e_i × f_i))`` with e_i = p_H − p_G.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .spatial import FloatArray, cross_rows, rotvec_from_rotation


@dataclass(frozen=True)
class GraspStiffness:
    """Stiffness and damping of every grasp spring (isotropic per force/torque block).

    Attributes
    ----------
    translational_n_per_m
        k_t [N/m].
    rotational_nm_per_rad
        k_r [N m/rad].
    translational_damping_ns_per_m
        c_t [N s/m].
    rotational_damping_nms_per_rad
        c_r [N m s/rad].
    """

    translational_n_per_m: float = 1.0e5
    rotational_nm_per_rad: float = 2.0e3
    translational_damping_ns_per_m: float = 300.0
    rotational_damping_nms_per_rad: float = 6.0

    def stiffness_diagonal(self) -> FloatArray:
        """W_i = diag(k_t, k_t, k_t, k_r, k_r, k_r) [N/m, N m/rad]."""
        k_t, k_r = self.translational_n_per_m, self.rotational_nm_per_rad
        return np.array([k_t, k_t, k_t, k_r, k_r, k_r])


@dataclass(frozen=True)
class GraspWrenches:
    """The grasp wrenches of one instant for all n arms.

    Attributes
    ----------
    on_load_in_task
        (n, 6) wrench each hand applies to the load at its true grapple origin, task axes
        [N, N m] — solve's convention, ground truth.
    sensor_in_hand
        (n, 6) wrist-sensor readings: the load's wrench on the hand at the hand origin, hand axes.
    grapple_positions_in_task
        (n, 3) true grapple origins [m].
    """

    on_load_in_task: FloatArray
    sensor_in_hand: FloatArray
    grapple_positions_in_task: FloatArray


def grasp_wrenches(
    stiffness: GraspStiffness,
    hand_positions_in_task: FloatArray,
    hand_rotations_task_hand: FloatArray,
    hand_velocities_in_task: FloatArray,
    grapple_positions_in_task: FloatArray,
    grapple_rotations_task_grapple: FloatArray,
    grapple_velocities_in_task: FloatArray,
) -> GraspWrenches:
    """Evaluate every grasp spring (arrays stacked over the n arms).

    Parameters
    ----------
    stiffness
        Spring and damper constants.
    hand_positions_in_task, grapple_positions_in_task
        (n, 3) origins [m].
    hand_rotations_task_hand, grapple_rotations_task_grapple
        (n, 3, 3) orientations.
    hand_velocities_in_task, grapple_velocities_in_task
        (n, 6) twists [linear of the frame origin; angular], task axes [m/s, rad/s].
    """
    e_pos = hand_positions_in_task - grapple_positions_in_task
    e_rot = rotvec_from_rotation(
        hand_rotations_task_hand @ np.swapaxes(grapple_rotations_task_grapple, 1, 2)
    )
    e_vel = hand_velocities_in_task - grapple_velocities_in_task
    force = (
        stiffness.translational_n_per_m * e_pos
        + stiffness.translational_damping_ns_per_m * e_vel[:, :3]
    )
    torque = (
        stiffness.rotational_nm_per_rad * e_rot
        + stiffness.rotational_damping_nms_per_rad * e_vel[:, 3:]
    )
    on_hand_force = -force
    on_hand_torque_at_hand = -torque + cross_rows(e_pos, force)
    rt = np.swapaxes(hand_rotations_task_hand, 1, 2)
    sensor = np.concatenate(
        [
            np.einsum("nij,nj->ni", rt, on_hand_force),
            np.einsum("nij,nj->ni", rt, on_hand_torque_at_hand),
        ],
        axis=1,
    )
    return GraspWrenches(
        on_load_in_task=np.concatenate([force, torque], axis=1),
        sensor_in_hand=sensor,
        grapple_positions_in_task=grapple_positions_in_task,
    )


def net_wrench_at_com(
    wrenches_on_load_in_task: FloatArray,
    points_in_task: FloatArray,
    com_in_task: FloatArray,
) -> tuple[FloatArray, FloatArray]:
    """Σ f_i and Σ [t_i + (r_i − c) × f_i]: the net force [N] and torque about the CoM [N m]."""
    force = wrenches_on_load_in_task[:, :3]
    torque = wrenches_on_load_in_task[:, 3:] + cross_rows(points_in_task - com_in_task, force)
    return force.sum(axis=0), torque.sum(axis=0)
