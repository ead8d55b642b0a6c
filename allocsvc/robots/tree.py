"""A Pinocchio model's kinematic tree as the packed arrays the robot kernel reads.

`allocsvc.kernels.robot_rows` computes joint torques and their map from the hand's wrench
from two arrays per model, built once when the model is loaded: per joint its parent, type and
indices in q and dq (integers), and its placement in the parent, motion subspace S and body
inertia (reals). The joints a URDF's revolute, continuous and prismatic joints become are
packed; a model with another kind (a ``floating`` or ``planar`` URDF joint) is refused when
it is parsed (`unsupported_joint`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from ..kernels import robot_rows as rows

Array = NDArray[np.float64]

_KINDS = {
    "JointModelRX": rows.REVOLUTE,
    "JointModelRY": rows.REVOLUTE,
    "JointModelRZ": rows.REVOLUTE,
    "JointModelRevoluteUnaligned": rows.REVOLUTE,
    "JointModelRUBX": rows.REVOLUTE_UNBOUNDED,
    "JointModelRUBY": rows.REVOLUTE_UNBOUNDED,
    "JointModelRUBZ": rows.REVOLUTE_UNBOUNDED,
    "JointModelRevoluteUnboundedUnaligned": rows.REVOLUTE_UNBOUNDED,
    "JointModelPX": rows.PRISMATIC,
    "JointModelPY": rows.PRISMATIC,
    "JointModelPZ": rows.PRISMATIC,
    "JointModelPrismaticUnaligned": rows.PRISMATIC,
}
"""Pinocchio's joint kinds the kernel computes, by ``shortname()``."""


@dataclass(frozen=True)
class KinematicTree:
    """The packed tree (`allocsvc.kernels.robot_rows`'s ``JOINT_*`` and ``BODY_*`` columns).

    Attributes
    ----------
    joints
        (njoints, JOINT_FIELDS) int64: parent, type, index in q, index in dq; row 0 the
        universe.
    bodies
        (njoints, BODY_FIELDS) float64: placement in the parent, S, mass, centre of mass and
        rotational inertia about it [kg, m, kg m²].
    """

    joints: NDArray[np.int64]
    bodies: Array


def unsupported_joint(model: pin.Model) -> tuple[str, str] | None:
    """(name, Pinocchio's kind) of the model's first joint the kernel does not compute, or
    None."""
    for joint_id in range(1, model.njoints):
        kind = model.joints[joint_id].shortname()
        if kind not in _KINDS:
            return str(model.names[joint_id]), kind
    return None


def kinematic_tree(model: pin.Model) -> KinematicTree:
    """The packed tree of `model` (every joint of a kind `unsupported_joint` accepts).

    S is read from Pinocchio itself (the joint's LOCAL Jacobian column at the neutral
    configuration), so an unaligned axis, or one pointing along −z, is packed as the model
    has it.
    """
    joints = np.zeros((model.njoints, rows.JOINT_FIELDS), dtype=np.int64)
    bodies = np.zeros((model.njoints, rows.BODY_FIELDS))
    data = model.createData()
    pin.computeJointJacobians(model, data, pin.neutral(model))
    for joint_id in range(1, model.njoints):
        joint = model.joints[joint_id]
        joints[joint_id] = (
            model.parents[joint_id],
            _KINDS[joint.shortname()],
            joint.idx_q,
            joint.idx_v,
        )
        placement = model.jointPlacements[joint_id]
        body = bodies[joint_id]
        body[rows.BODY_ROTATION : rows.BODY_ROTATION + 9] = placement.rotation.reshape(-1)
        body[rows.BODY_TRANSLATION : rows.BODY_TRANSLATION + 3] = placement.translation
        jacobian = np.asarray(
            pin.getJointJacobian(model, data, joint_id, pin.LOCAL), dtype=float
        ).reshape(6, -1)
        body[rows.BODY_SUBSPACE : rows.BODY_SUBSPACE + 6] = jacobian[:, joint.idx_v]
        inertia = model.inertias[joint_id]
        body[rows.BODY_MASS] = inertia.mass
        body[rows.BODY_LEVER : rows.BODY_LEVER + 3] = inertia.lever
        body[rows.BODY_INERTIA : rows.BODY_INERTIA + 9] = np.asarray(inertia.inertia).reshape(-1)
    joints.setflags(write=False)
    bodies.setflags(write=False)
    return KinematicTree(joints, bodies)


def pose_row(rotation: Array, translation: Array) -> Array:
    """A pose as the kernel's 12 numbers: R row-major, then p."""
    return np.concatenate((np.asarray(rotation, dtype=float).reshape(-1), translation))
