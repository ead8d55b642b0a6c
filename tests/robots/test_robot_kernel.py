"""The robot kernel (`allocsvc.kernels.robot_rows.robot_maps`) against Pinocchio.

- τ₀ + A φ against ``pin.rnea`` called with the external force directly (the oracle of
  `scenes.rnea_with_fext`'s kind, built here for any model: registry arms and URDFs with
  continuous, prismatic and unaligned joints), at random states, bases and gravity;
- A's rows against the definition: Aᵀ dq is the velocity of the grapple point and the angular
  velocity, task axes, from Pinocchio's frame Jacobian of a frame placed at that point;
- the pose errors against Pinocchio's forward kinematics and ``log3``;
- the effort rows against their formula in numpy;
- the compiled kernels against the interpreted ones, bit for bit;
- URDF joints the kernel does not compute are refused, naming the joint.
"""

from __future__ import annotations

import importlib.util

import numpy as np
import pinocchio as pin
import pytest
from numpy.typing import NDArray

from allocsvc.errors import AllocError
from allocsvc.kernels import robot_kernels
from allocsvc.kernels import robot_rows as rows
from allocsvc.robots import RobotModel, TorqueMaps, named_model, registry_models, urdf_model

Array = NDArray[np.float64]

_LINK = (
    '<link name="{name}"><inertial><origin xyz="{com}" rpy="0.1 -0.2 0.3"/><mass value="{m}"/>'
    '<inertia ixx="0.03" iyy="0.02" izz="0.01" ixy="0.001" ixz="-0.002" iyz="0.003"/>'
    "</inertial></link>"
)
_JOINT = (
    '<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
    '<origin xyz="{xyz}" rpy="{rpy}"/><axis xyz="{axis}"/>'
    '<limit effort="50" velocity="2" lower="-2" upper="2"/></joint>'
)
MIXED_URDF = (
    '<robot name="mixed"><link name="l0"/>'
    + _LINK.format(name="l1", com="0.1 0 0.05", m=3)
    + _LINK.format(name="l2", com="0 0.2 0", m=2)
    + _LINK.format(name="l3", com="0.05 0.05 0.1", m=1.5)
    + _LINK.format(name="l4", com="0 0 0.02", m=0.5)
    + '<link name="tool"/>'
    + _JOINT.format(name="j1", kind="continuous", parent="l0", child="l1", xyz="0 0 0.3",
                    rpy="0 0 0", axis="0 0 1")
    + _JOINT.format(name="j2", kind="revolute", parent="l1", child="l2", xyz="0.1 0 0.2",
                    rpy="0.3 0 0", axis="0.6 0 -0.8")
    + _JOINT.format(name="j3", kind="prismatic", parent="l2", child="l3", xyz="0 0.4 0",
                    rpy="0 0.2 0.1", axis="0 1 0")
    + _JOINT.format(name="j4", kind="prismatic", parent="l3", child="l4", xyz="0 0 0.1",
                    rpy="0 0 0", axis="0.36 0.48 0.8")
    + '<joint name="flange" type="fixed"><parent link="l4"/><child link="tool"/>'
    '<origin xyz="0 0 0.08" rpy="0 1.0 0"/></joint></robot>'
)  # fmt: skip
"""A continuous joint, a revolute one about an unaligned axis, prismatic ones along an
aligned and an unaligned axis, and a fixed flange frame."""


def _models() -> list[tuple[RobotModel, str]]:
    return [(robot, str(robot.default_frame)) for robot in registry_models()] + [
        (urdf_model(MIXED_URDF), "tool")
    ]


def _states(robot: RobotModel, rng: np.random.Generator, count: int) -> tuple[Array, Array, Array]:
    model = robot.model
    q = np.array(
        [
            pin.randomConfiguration(model, -np.ones(model.nq), np.ones(model.nq))
            for _ in range(count)
        ]
    )
    return q, rng.normal(size=(count, model.nv)), rng.normal(size=(count, model.nv))


def _placements(rng: np.random.Generator, count: int) -> tuple[Array, list[pin.SE3], ...]:
    poses = [[pin.SE3.Random() for _ in range(3)] for _ in range(count)]
    placements = np.empty((count, rows.PLACEMENT_FIELDS))
    for k, (base, grapple, held) in enumerate(poses):
        for start, pose in zip((0, 12, 24), (base, grapple, held), strict=True):
            placements[k, start : start + 9] = pose.rotation.reshape(-1)
            placements[k, start + 9 : start + 12] = pose.translation
        placements[k, rows.PLACEMENT_GRAVITY : rows.PLACEMENT_WRENCH] = rng.normal(size=3) * [
            1,
            1,
            9.81,
        ]
        placements[k, rows.PLACEMENT_WRENCH :] = rng.normal(size=6) * [40, 40, 40, 4, 4, 4]
    return placements, poses


def _run(
    robot: RobotModel, frame: str, q: Array, dq: Array, ddq: Array, placements: Array,
    compiled: bool,
) -> tuple[Array, Array, Array, Array]:  # fmt: skip
    """(τ₀, A, τ at the placements' wrenches, pose errors) from `robot_terms`, and its whole
    output row."""
    count, nv = dq.shape
    out = np.zeros((count, rows.out_layout(nv)[rows.OUT_FIELDS]))
    joint, held = robot.held_frame(robot.frame_id(frame))
    limit = np.broadcast_to(robot.effort_limit, (count, nv)).copy()
    uniform = robot_kernels.kernel("robot_terms", compiled=compiled)(
        robot.tree.joints, robot.tree.bodies, joint, held, np.concatenate((q, dq, ddq), axis=1),
        placements, limit, out,
    )  # fmt: skip
    maps = TorqueMaps(out, nv, bool(uniform), limit)
    return maps.bias, maps.matrix, maps.loaded, maps.pose_errors, out


def _oracle_torques(
    model: pin.Model, frame_id: int, q: Array, dq: Array, ddq: Array, base: pin.SE3,
    gravity: Array, point: Array, wrench_on_load: Array,
) -> Array:  # fmt: skip
    """pin.rnea with the load's wrench −φ at `point` (task axes) on the held frame's joint."""
    model = pin.Model(model)
    data = model.createData()
    model.gravity = pin.Motion(base.rotation.T @ gravity, np.zeros(3))
    pin.forwardKinematics(model, data, q)
    joint = model.frames[frame_id].parentJoint
    force, torque = -wrench_on_load[:3], -wrench_on_load[3:]
    in_base = base.actInv(pin.Force(force, torque + np.cross(point, force)))
    fext = [pin.Force.Zero() for _ in range(model.njoints)]
    fext[joint] = data.oMi[joint].actInv(in_base)
    return np.asarray(pin.rnea(model, data, q, dq, ddq, fext), dtype=float).copy()


@pytest.mark.parametrize("index", range(6))
def test_the_kernels_torques_equal_rnea_with_the_external_force(index: int) -> None:
    robot, frame = _models()[index]
    rng = np.random.default_rng(100 + index)
    count = 4
    q, dq, ddq = _states(robot, rng, count)
    placements, poses = _placements(rng, count)
    bias, matrix, loaded, _, out = _run(robot, frame, q, dq, ddq, placements, compiled=False)
    frame_id = robot.frame_id(frame)
    for k, (base, grapple, _) in enumerate(poses):
        gravity = placements[k, rows.PLACEMENT_GRAVITY : rows.PLACEMENT_WRENCH]
        wrench = placements[k, rows.PLACEMENT_WRENCH :]
        expected = _oracle_torques(
            robot.model, frame_id, q[k], dq[k], ddq[k], base, gravity, grapple.translation, wrench
        )
        unloaded = _oracle_torques(
            robot.model, frame_id, q[k], dq[k], ddq[k], base, gravity, grapple.translation,
            np.zeros(6),
        )  # fmt: skip
        scale = max(1.0, np.abs(expected).max())
        np.testing.assert_allclose(bias[k], unloaded, rtol=0, atol=1e-12 * scale)
        np.testing.assert_allclose(
            bias[k] + matrix[k] @ wrench, expected, rtol=0, atol=1e-12 * scale
        )
        np.testing.assert_allclose(loaded[k], expected, rtol=0, atol=1e-12 * scale)
        again, _ = _torques_at(out[k : k + 1], wrench[None], compiled=False)
        np.testing.assert_allclose(again[0], expected, rtol=0, atol=1e-12 * scale)


@pytest.mark.parametrize("index", range(6))
def test_the_map_is_the_grapple_points_jacobian_and_the_pose_error_is_fk(index: int) -> None:
    """Aᵀ dq = [ṙ_i; ω] in task axes (Pinocchio's LOCAL_WORLD_ALIGNED Jacobian of a frame
    added at the grapple point), and the pose errors are base · FK(q) · F against
    grapple · frame_in_grapple."""
    robot, frame = _models()[index]
    rng = np.random.default_rng(200 + index)
    count = 3
    q, dq, ddq = _states(robot, rng, count)
    placements, poses = _placements(rng, count)
    _, matrix, _, errors, _ = _run(robot, frame, q, dq, ddq, placements, compiled=False)
    frame_id = robot.frame_id(frame)
    joint = robot.model.frames[frame_id].parentJoint
    for k, (base, grapple, held) in enumerate(poses):
        model = pin.Model(robot.model)
        data = model.createData()
        pin.framesForwardKinematics(model, data, q[k])
        hand = base * data.oMf[frame_id]
        point_in_joint = data.oMi[joint].actInv(base.actInv(grapple.translation))
        point = model.addFrame(
            pin.Frame("grapple_point", joint, pin.SE3(np.eye(3), point_in_joint), pin.OP_FRAME)
        )
        data = model.createData()
        jacobian = pin.computeFrameJacobian(model, data, q[k], point, pin.LOCAL_WORLD_ALIGNED)
        twist_in_base = np.asarray(jacobian).reshape(6, -1) @ dq[k]
        expected = np.concatenate(
            (base.rotation @ twist_in_base[:3], base.rotation @ twist_in_base[3:])
        )
        np.testing.assert_allclose(
            matrix[k].T @ dq[k], expected, rtol=0, atol=1e-12 * max(1.0, np.abs(expected).max())
        )
        wanted = grapple * held
        np.testing.assert_allclose(
            errors[k, 0],
            np.linalg.norm(hand.translation - wanted.translation),
            rtol=1e-12,
        )
        angle = np.linalg.norm(pin.log3(hand.rotation.T @ wanted.rotation))
        np.testing.assert_allclose(errors[k, 1], angle, rtol=1e-9, atol=1e-15)


def test_a_held_frame_at_its_grasp_has_no_pose_error() -> None:
    robot = named_model("ur5")
    frame_id = robot.frame_id("tool0")
    q = np.array([[0.1, -1.2, 1.5, -1.8, -1.57, 0.3]])
    model = pin.Model(robot.model)
    data = model.createData()
    pin.framesForwardKinematics(model, data, q[0])
    base = pin.SE3.Random()
    held = pin.SE3.Random()
    grapple = base * data.oMf[frame_id] * held.inverse()
    placements = np.zeros((1, rows.PLACEMENT_FIELDS))
    for start, pose in zip((0, 12, 24), (base, grapple, held), strict=True):
        placements[0, start : start + 9] = pose.rotation.reshape(-1)
        placements[0, start + 9 : start + 12] = pose.translation
    zero = np.zeros((1, 6))
    _, _, _, errors, _ = _run(robot, "tool0", q, zero, zero, placements, compiled=False)
    assert errors[0, 0] < 1e-14
    assert errors[0, 1] < 1e-14


@pytest.mark.parametrize("index", range(6))
def test_the_compiled_kernel_gives_the_interpreted_kernels_bits(index: int) -> None:
    pytest.importorskip("numba")
    robot, frame = _models()[index]
    rng = np.random.default_rng(300 + index)
    q, dq, ddq = _states(robot, rng, 5)
    placements, _ = _placements(rng, 5)
    interpreted = _run(robot, frame, q, dq, ddq, placements, compiled=False)[-1]
    compiled = _run(robot, frame, q, dq, ddq, placements, compiled=True)[-1]
    np.testing.assert_array_equal(interpreted, compiled)
    limit = np.broadcast_to(robot.effort_limit, dq.shape).copy()
    maps = TorqueMaps(interpreted, dq.shape[1], True, limit)
    wrenches = rng.normal(size=(5, 6))
    torques = [_torques_at(maps.out, wrenches, compiled, limit) for compiled in (False, True)]
    np.testing.assert_array_equal(torques[0][0], torques[1][0])
    np.testing.assert_array_equal(torques[0][1], torques[1][1])


def _torques_at(
    out: Array, wrenches: Array, compiled: bool, limit: Array | None = None
) -> tuple[Array, Array]:
    """(τ, effort ratios) from `torques_at` on the kernel's output rows (limits +inf when not
    given)."""
    count = out.shape[0]
    nv = next(n for n in range(1, 64) if rows.out_layout(n)[rows.OUT_FIELDS] == out.shape[1])
    torques = np.empty((count, nv))
    ratios = np.empty(count)
    limits = np.full((count, nv), np.inf) if limit is None else limit
    robot_kernels.kernel("torques_at", compiled=compiled)(
        np.ascontiguousarray(out), wrenches, limits, torques, ratios
    )
    return torques, ratios


@pytest.mark.parametrize(("joint", "kind"), [("float", "floating"), ("slide", "planar")])
def test_joints_the_kernel_does_not_compute_are_refused_by_name(joint: str, kind: str) -> None:
    urdf = MIXED_URDF.replace(
        '<joint name="j3" type="prismatic"', f'<joint name="{joint}" type="{kind}"'
    )
    with pytest.raises(AllocError) as caught:
        urdf_model(urdf)
    assert caught.value.code == "invalid_request"
    assert caught.value.path == "/urdf"
    assert repr(joint) in str(caught.value) and "revolute, continuous or prismatic" in str(
        caught.value
    )


def _effort_rows(
    bias: Array, matrix: Array, limit: Array, compiled: bool
) -> tuple[bool, Array, Array, Array]:
    count, nv = bias.shape
    rows_out, rhs_out = np.zeros((count, 12 * nv)), np.zeros((count, 2 * nv))
    kept = np.zeros((count, nv))
    same = robot_kernels.kernel("effort_rows", compiled=compiled)(
        bias, matrix.reshape(count, 6 * nv), limit, rows_out, rhs_out, kept
    )
    return bool(same), rows_out.reshape(count, 2 * nv, 6), rhs_out, kept != 0.0


def test_the_effort_rows_are_the_normalised_bounds_and_compile_to_the_same_bits() -> None:
    """±A_j/‖A_j‖ φ ≤ (limit_j ∓ τ₀_j)/‖A_j‖ for the joints with a finite limit that the
    wrench moves, written here with numpy as the oracle."""
    rng = np.random.default_rng(17)
    count, nv = 4, 5
    bias = rng.normal(size=(count, nv)) * 10
    matrix = rng.normal(size=(count, nv, 6))
    matrix[:, 1] = 0.0  # a joint the hand's wrench does not move
    limit = np.tile([30.0, 20.0, np.inf, 12.0, 8.0], (count, 1))
    same, rows_out, rhs_out, kept = _effort_rows(bias, matrix, limit, compiled=False)
    assert same
    np.testing.assert_array_equal(kept, np.tile([True, False, False, True, True], (count, 1)))
    keep = [0, 3, 4]
    norms = np.linalg.norm(matrix[:, keep], axis=2)
    expected_rows = (
        np.concatenate((matrix[:, keep], -matrix[:, keep]), axis=1)
        / np.concatenate((norms, norms), axis=1)[:, :, None]
    )
    expected_rhs = np.concatenate(
        (limit[:, keep] - bias[:, keep], limit[:, keep] + bias[:, keep]), axis=1
    ) / np.concatenate((norms, norms), axis=1)
    np.testing.assert_allclose(rows_out[:, :6], expected_rows, rtol=1e-15, atol=0)
    np.testing.assert_allclose(rhs_out[:, :6], expected_rhs, rtol=1e-15, atol=0)
    matrix[2, 3] = 0.0  # state 2 keeps one joint less: the blocks differ
    assert not _effort_rows(bias, matrix, limit, compiled=False)[0]
    if importlib.util.find_spec("numba") is not None:
        interpreted = _effort_rows(bias, matrix, limit, compiled=False)
        compiled = _effort_rows(bias, matrix, limit, compiled=True)
        assert interpreted[0] == compiled[0]
        for mine, theirs in zip(interpreted[1:], compiled[1:], strict=True):
            np.testing.assert_array_equal(mine, theirs)
