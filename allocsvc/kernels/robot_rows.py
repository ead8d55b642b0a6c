"""A robot's joint torques as an affine map of its hand's wrench, for many states in one pass.

For the arm's robot at a state (q, dq, ddq), with φ_i = [f_i; t_i] the wrench the arm applies
TO THE LOAD at the grapple origin r_i (task axes; the load applies −φ_i to the robot there):

    τ_i = RNEA(q, dq, ddq; g_base, f_ext = −φ_i at r_i) = τ₀ + A_i φ_i,
    τ₀ = RNEA(q, dq, ddq; g_base),        g_base = R_bᵀ g,
    A_i = J_iᵀ diag(R_bᵀ, R_bᵀ),  A_iᵀ = [R_b J_O,v − [d_i]× R_b J_O,ω;  R_b J_O,ω],

J_O the WORLD Jacobian (base axes, linear part at the base origin) of the joint that carries
the held frame F, d_i = r_i − p_base (task axes), (R_b, p_base) the base's pose in the task.
RNEA is Featherstone's recursive Newton–Euler algorithm, written as Pinocchio's ``rnea``
writes it (forward: joint placements, spatial velocities and accelerations with the base
accelerating at −g, body forces I a + v ×* I v; backward: τ_j = S_jᵀ f_j, each body's force
carried to its parent); its forward pass also places every joint in the base (oMi), which
gives J_O column by column (oMi acting on the joint's motion subspace S) and the pose of F,
base · oMi · placement_F, compared with where the grasp puts it (`OUT_POSE_ERROR`). The same
pass gives τ at the state's wrench and the effort rows on φ_i (`effort_rows_into`).

The tree is the model's packed arrays (`allocsvc.robots.tree`): per joint its parent, type,
index in q and in dq, placement in its parent, motion subspace and body inertia. The joints
are revolute (one angle), revolute unbounded (a (cos, sin) pair) and prismatic, about or
along any axis — what a URDF's revolute, continuous and prismatic joints become.

Like `allocsvc.kernels.request_rows`, plain Python written as scalar loops, compiled by
numba unchanged (`allocsvc.kernels.robot_kernels`) and run interpreted without it: one source,
the same operations in the same order, the same bits. Both arms of a two-robot request cost
one call, where Pinocchio called from Python costs several calls per arm, each with Python's
overhead (measured figures belong in docs/performance.md).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from .limit_rows import limit_slacks, limit_standing, scale_of_arrays  # noqa: F401 - HELPERS
from .request_rows import (
    ARM_OUT_GRAPPLE_ROTATION,
    ARM_OUT_WRENCH,
    ARM_POSITION,
    LOAD_POSITION,
    OUT_LOAD_ROTATION,
    OUT_REQUIRED_WRENCH,
)

Array = NDArray[np.float64]
IndexArray = NDArray[np.int64]

# Joint types (column JOINT_TYPE of the tree's integer rows).
REVOLUTE = 0  # q: the angle [rad]
REVOLUTE_UNBOUNDED = 1  # q: (cos, sin) of the angle
PRISMATIC = 2  # q: the displacement [m]

# The tree's integer rows, one per joint (row 0 the universe, unused).
JOINT_PARENT = 0
JOINT_TYPE = 1
JOINT_INDEX_Q = 2
JOINT_INDEX_V = 3
JOINT_FIELDS = 4

# The tree's real rows, one per joint.
BODY_ROTATION = 0  # the joint's placement in its parent: R (3 × 3, row-major) …
BODY_TRANSLATION = 9  # … and p [m]
BODY_SUBSPACE = 12  # S = [linear; angular] (6), in the joint's frame
BODY_MASS = 18  # m [kg]
BODY_LEVER = 19  # the body's centre of mass c in the joint's frame [m]
BODY_INERTIA = 22  # the rotational inertia about c, joint axes (3 × 3, row-major) [kg m²]
BODY_FIELDS = 31

# A pose: R (3 × 3, row-major) then p [m].
POSE_ROTATION = 0
POSE_TRANSLATION = 9
POSE_FIELDS = 12

# One state's placement row (`robot_maps`'s `placements`).
PLACEMENT_BASE = 0  # the robot's root frame in the task frame (a pose)
PLACEMENT_GRAPPLE = 12  # the grapple frame G_i in the task frame (a pose): φ acts at its origin
PLACEMENT_HELD = 24  # the held frame F in the grapple frame (a pose)
PLACEMENT_GRAVITY = 36  # g, task axes [m/s²]
PLACEMENT_WRENCH = 39  # φ_i, the arm's wrench on the load (task axes, at r_i) [N; N m]
PLACEMENT_FIELDS = 45

# One state's output row (`robot_terms`'s `out`), for nv velocity coordinates: offsets
# `out_layout(nv)` gives in this order.
OUT_BIAS = 0  # τ₀ (nv) [N m or N]
OUT_MATRIX = 1  # A (nv × 6, row-major) [m or 1]
OUT_TORQUES = 2  # τ₀ + A φ_i at the row's wrench (nv)
OUT_ROWS = 3  # the effort rows (2 nv × 6): the m kept joints' max rows, then their min rows
OUT_RHS = 4  # their right-hand sides (2 nv)
OUT_KEPT = 5  # 1.0 for each joint that has effort rows, else 0.0 (nv)
OUT_POSE_ERROR = 6  # ‖p_FK − p_grasp‖ [m], then the angle of R_FKᵀ R_grasp [rad] (2)
OUT_RATIO = 7  # the effort ratio at the row's wrench (`effort_ratio_of`; NO_RATIO if none) (1)
OUT_UNREACHABLE = 8  # how many joints exceed their limit whatever the wrench (`unreachable`) (1)
OUT_FIELDS = 9  # the row's length

NO_RATIO = -1.0
"""`effort_ratio_of` of a robot with no finite effort limit (a ratio is never negative)."""


def out_layout(nv: int) -> tuple[int, ...]:
    """The offsets of the `OUT_*` sections in a state's output row, then its length."""
    # Sizes in section order: nv, 6 nv, nv, 12 nv, 2 nv, nv, 2, 1, 1.
    return (0, nv, 7 * nv, 8 * nv, 20 * nv, 22 * nv, 23 * nv, 23 * nv + 2, 23 * nv + 3, 23 * nv + 4)


def compose(
    first: Array, a: int, second: Array, b: int, out: Array, o: int
) -> None:  # pragma: no cover - inlined
    """out[o:o+12] = first[a:a+12] · second[b:b+12] (poses: R₁R₂, p₁ + R₁p₂)."""
    for r in range(3):
        for c in range(3):
            out[o + 3 * r + c] = (
                first[a + 3 * r] * second[b + c]
                + first[a + 3 * r + 1] * second[b + 3 + c]
                + first[a + 3 * r + 2] * second[b + 6 + c]
            )
        out[o + 9 + r] = first[a + 9 + r] + (
            first[a + 3 * r] * second[b + 9]
            + first[a + 3 * r + 1] * second[b + 10]
            + first[a + 3 * r + 2] * second[b + 11]
        )


def joint_transform(
    kind: int, subspace: Array, q: Array, index_q: int, out: Array
) -> None:  # pragma: no cover - inlined
    """out[:12] = the joint's own motion M_j(q) as a pose: a rotation about S's angular part
    (Rodrigues' formula; the angle or its (cos, sin)), or a translation along S's linear part."""
    if kind == PRISMATIC:
        for k in range(9):
            out[k] = 0.0
        out[0] = out[4] = out[8] = 1.0
        displacement = q[index_q]
        out[9] = subspace[0] * displacement
        out[10] = subspace[1] * displacement
        out[11] = subspace[2] * displacement
        return
    if kind == REVOLUTE:
        cosine = math.cos(q[index_q])
        sine = math.sin(q[index_q])
    else:
        cosine = q[index_q]
        sine = q[index_q + 1]
    x, y, z = subspace[3], subspace[4], subspace[5]
    versine = 1.0 - cosine
    out[0] = cosine + versine * x * x
    out[1] = versine * x * y - sine * z
    out[2] = versine * x * z + sine * y
    out[3] = versine * y * x + sine * z
    out[4] = cosine + versine * y * y
    out[5] = versine * y * z - sine * x
    out[6] = versine * z * x - sine * y
    out[7] = versine * z * y + sine * x
    out[8] = cosine + versine * z * z
    out[9] = out[10] = out[11] = 0.0


def motion_act_inverse(
    pose: Array, p: int, motion: Array, m: int, out: Array, o: int
) -> None:  # pragma: no cover - inlined
    """out[o:o+6] = pose⁻¹ acting on the motion motion[m:m+6] ([v; ω] in the parent frame →
    the child's): ω' = Rᵀω, v' = Rᵀ(v − p × ω)."""
    wx, wy, wz = motion[m + 3], motion[m + 4], motion[m + 5]
    px, py, pz = pose[p + 9], pose[p + 10], pose[p + 11]
    vx = motion[m] - (py * wz - pz * wy)
    vy = motion[m + 1] - (pz * wx - px * wz)
    vz = motion[m + 2] - (px * wy - py * wx)
    for r in range(3):
        out[o + r] = pose[p + r] * vx + pose[p + 3 + r] * vy + pose[p + 6 + r] * vz
        out[o + 3 + r] = pose[p + r] * wx + pose[p + 3 + r] * wy + pose[p + 6 + r] * wz


def force_act_add(
    pose: Array, p: int, force: Array, f: int, out: Array, o: int
) -> None:  # pragma: no cover - inlined
    """out[o:o+6] += pose acting on the force force[f:f+6] ([f; n] in the child frame → the
    parent's): f' = R f, n' = R n + p × f'."""
    fx = pose[p] * force[f] + pose[p + 1] * force[f + 1] + pose[p + 2] * force[f + 2]
    fy = pose[p + 3] * force[f] + pose[p + 4] * force[f + 1] + pose[p + 5] * force[f + 2]
    fz = pose[p + 6] * force[f] + pose[p + 7] * force[f + 1] + pose[p + 8] * force[f + 2]
    nx = pose[p] * force[f + 3] + pose[p + 1] * force[f + 4] + pose[p + 2] * force[f + 5]
    ny = pose[p + 3] * force[f + 3] + pose[p + 4] * force[f + 4] + pose[p + 5] * force[f + 5]
    nz = pose[p + 6] * force[f + 3] + pose[p + 7] * force[f + 4] + pose[p + 8] * force[f + 5]
    px, py, pz = pose[p + 9], pose[p + 10], pose[p + 11]
    out[o] += fx
    out[o + 1] += fy
    out[o + 2] += fz
    out[o + 3] += nx + (py * fz - pz * fy)
    out[o + 4] += ny + (pz * fx - px * fz)
    out[o + 5] += nz + (px * fy - py * fx)


def inertia_times(
    body: Array, motion: Array, m: int, out: Array
) -> None:  # pragma: no cover - inlined
    """out[:6] = the body's spatial inertia times the motion motion[m:m+6] (as Pinocchio's
    ``Inertia * Motion``): f = m(v − c × ω), n = I_c ω + c × f."""
    mass = body[BODY_MASS]
    cx, cy, cz = body[BODY_LEVER], body[BODY_LEVER + 1], body[BODY_LEVER + 2]
    wx, wy, wz = motion[m + 3], motion[m + 4], motion[m + 5]
    fx = mass * (motion[m] - (cy * wz - cz * wy))
    fy = mass * (motion[m + 1] - (cz * wx - cx * wz))
    fz = mass * (motion[m + 2] - (cx * wy - cy * wx))
    i = BODY_INERTIA
    out[0] = fx
    out[1] = fy
    out[2] = fz
    out[3] = body[i] * wx + body[i + 1] * wy + body[i + 2] * wz + (cy * fz - cz * fy)
    out[4] = body[i + 3] * wx + body[i + 4] * wy + body[i + 5] * wz + (cz * fx - cx * fz)
    out[5] = body[i + 6] * wx + body[i + 7] * wy + body[i + 8] * wz + (cx * fy - cy * fx)


def robot_terms(
    joints: IndexArray,
    bodies: Array,
    held_joint: int,
    held_placement: Array,
    state: Array,
    placements: Array,
    limit: Array,
    out: Array,
) -> bool:
    """Everything a request needs of K states of one robot, in one pass: τ₀, A and the held
    frame's pose error (module docstring), τ at each state's wrench (`loaded_torques`) and the
    effort rows (`effort_rows_into`).

    Parameters
    ----------
    joints, bodies
        The tree (`JOINT_*` and `BODY_*` columns), one row per joint, row 0 the universe.
    held_joint
        The joint that carries the held frame F.
    held_placement
        F in that joint's frame (a pose, 12).
    state
        (K, nq + 2 nv): q, dq, ddq per state [rad, m; per s; per s²].
    placements
        (K, `PLACEMENT_FIELDS`): base, grapple and held frame poses, gravity and the arm's
        wrench per state.
    limit
        (K, nv) effort limits, +inf for an unbounded joint [N m or N].
    out
        (K, `out_layout(nv)[OUT_FIELDS]`): the `OUT_*` sections per state.

    Returns
    -------
    True when every state keeps the same joints in its effort rows.
    """
    nv = limit.shape[1]
    nq = state.shape[1] - 2 * nv
    layout = out_layout(nv)
    at_bias, at_matrix, at_torques = layout[OUT_BIAS], layout[OUT_MATRIX], layout[OUT_TORQUES]
    at_rows, at_rhs, at_kept = layout[OUT_ROWS], layout[OUT_RHS], layout[OUT_KEPT]
    at_pose = layout[OUT_POSE_ERROR]
    count = joints.shape[0]
    placed = np.empty((count, POSE_FIELDS))  # liMi: joint i in its parent
    world = np.empty((count, POSE_FIELDS))  # oMi: joint i in the base
    velocity = np.empty((count, 6))
    acceleration = np.empty((count, 6))
    force = np.empty((count, 6))
    motion = np.empty(POSE_FIELDS)
    scratch = np.empty(6)
    inertial = np.empty(6)
    hand = np.empty(POSE_FIELDS)
    hand_in_task = np.empty(POSE_FIELDS)
    expected = np.empty(POSE_FIELDS)
    supports = supporting_joints(joints, held_joint)
    uniform = True
    for k in range(state.shape[0]):
        row = placements[k]
        o = out[k]
        q = state[k]
        b = PLACEMENT_BASE
        gx, gy, gz = row[PLACEMENT_GRAVITY], row[PLACEMENT_GRAVITY + 1], row[PLACEMENT_GRAVITY + 2]
        # The base accelerates at −g (base axes, R_bᵀ g): the bodies' weight in the forces.
        for c in range(3):
            acceleration[0, c] = -(row[b + c] * gx + row[b + 3 + c] * gy + row[b + 6 + c] * gz)
            acceleration[0, 3 + c] = 0.0
            velocity[0, c] = velocity[0, 3 + c] = 0.0
        for c in range(POSE_FIELDS):
            world[0, c] = 0.0
        world[0, 0] = world[0, 4] = world[0, 8] = 1.0
        for i in range(1, count):
            parent = joints[i, JOINT_PARENT]
            body = bodies[i]
            subspace = body[BODY_SUBSPACE : BODY_SUBSPACE + 6]
            joint_transform(joints[i, JOINT_TYPE], subspace, q, joints[i, JOINT_INDEX_Q], motion)
            compose(body, BODY_ROTATION, motion, 0, placed[i], 0)
            compose(world[parent], 0, placed[i], 0, world[i], 0)
            rate = q[nq + joints[i, JOINT_INDEX_V]]
            second = q[nq + nv + joints[i, JOINT_INDEX_V]]
            motion_act_inverse(placed[i], 0, velocity[parent], 0, velocity[i], 0)
            motion_act_inverse(placed[i], 0, acceleration[parent], 0, acceleration[i], 0)
            for c in range(6):
                velocity[i, c] += subspace[c] * rate
                acceleration[i, c] += subspace[c] * second
            # + v × (S dq): the joint's rate seen from the moving body.
            sx, sy, sz = subspace[0] * rate, subspace[1] * rate, subspace[2] * rate
            tx, ty, tz = subspace[3] * rate, subspace[4] * rate, subspace[5] * rate
            vx, vy, vz = velocity[i, 0], velocity[i, 1], velocity[i, 2]
            wx, wy, wz = velocity[i, 3], velocity[i, 4], velocity[i, 5]
            acceleration[i, 0] += (wy * sz - wz * sy) + (vy * tz - vz * ty)
            acceleration[i, 1] += (wz * sx - wx * sz) + (vz * tx - vx * tz)
            acceleration[i, 2] += (wx * sy - wy * sx) + (vx * ty - vy * tx)
            acceleration[i, 3] += wy * tz - wz * ty
            acceleration[i, 4] += wz * tx - wx * tz
            acceleration[i, 5] += wx * ty - wy * tx
            # f = I a + v ×* (I v)
            inertia_times(body, acceleration[i], 0, force[i])
            inertia_times(body, velocity[i], 0, inertial)
            lx, ly, lz = inertial[0], inertial[1], inertial[2]
            ax, ay, az = inertial[3], inertial[4], inertial[5]
            force[i, 0] += wy * lz - wz * ly
            force[i, 1] += wz * lx - wx * lz
            force[i, 2] += wx * ly - wy * lx
            force[i, 3] += (wy * az - wz * ay) + (vy * lz - vz * ly)
            force[i, 4] += (wz * ax - wx * az) + (vz * lx - vx * lz)
            force[i, 5] += (wx * ay - wy * ax) + (vx * ly - vy * lx)
        for i in range(count - 1, 0, -1):
            subspace = bodies[i, BODY_SUBSPACE : BODY_SUBSPACE + 6]
            torque = 0.0
            for c in range(6):
                torque += subspace[c] * force[i, c]
            o[at_bias + joints[i, JOINT_INDEX_V]] = torque
            parent = joints[i, JOINT_PARENT]
            if parent > 0:
                force_act_add(placed[i], 0, force[i], 0, force[parent], 0)
        # A: row j is J_O's column j (oMj acting on S_j) turned to task axes and moved to r_i.
        dx = row[PLACEMENT_GRAPPLE + 9] - row[b + 9]
        dy = row[PLACEMENT_GRAPPLE + 10] - row[b + 10]
        dz = row[PLACEMENT_GRAPPLE + 11] - row[b + 11]
        for i in range(1, count):
            v = at_matrix + 6 * joints[i, JOINT_INDEX_V]
            if not supports[i]:
                for c in range(6):
                    o[v + c] = 0.0
                continue
            pose = world[i]
            subspace = bodies[i, BODY_SUBSPACE : BODY_SUBSPACE + 6]
            for r in range(3):
                scratch[3 + r] = (
                    pose[3 * r] * subspace[3]
                    + pose[3 * r + 1] * subspace[4]
                    + pose[3 * r + 2] * subspace[5]
                )
            px, py, pz = pose[9], pose[10], pose[11]
            ox, oy, oz = scratch[3], scratch[4], scratch[5]
            scratch[0] = pose[0] * subspace[0] + pose[1] * subspace[1] + pose[2] * subspace[2]
            scratch[0] += py * oz - pz * oy
            scratch[1] = pose[3] * subspace[0] + pose[4] * subspace[1] + pose[5] * subspace[2]
            scratch[1] += pz * ox - px * oz
            scratch[2] = pose[6] * subspace[0] + pose[7] * subspace[1] + pose[8] * subspace[2]
            scratch[2] += px * oy - py * ox
            for r in range(3):  # R_b · (J_v, J_ω)
                inertial[r] = (
                    row[b + 3 * r] * scratch[0]
                    + row[b + 3 * r + 1] * scratch[1]
                    + row[b + 3 * r + 2] * scratch[2]
                )
                inertial[3 + r] = (
                    row[b + 3 * r] * scratch[3]
                    + row[b + 3 * r + 1] * scratch[4]
                    + row[b + 3 * r + 2] * scratch[5]
                )
            ox, oy, oz = inertial[3], inertial[4], inertial[5]
            o[v + 0] = inertial[0] - (dy * oz - dz * oy)
            o[v + 1] = inertial[1] - (dz * ox - dx * oz)
            o[v + 2] = inertial[2] - (dx * oy - dy * ox)
            o[v + 3] = ox
            o[v + 4] = oy
            o[v + 5] = oz
        # The held frame: base · oMi · placement_F against grapple · frame_in_grapple.
        compose(world[held_joint], 0, held_placement, 0, hand, 0)
        compose(row, PLACEMENT_BASE, hand, 0, hand_in_task, 0)
        compose(row, PLACEMENT_GRAPPLE, row, PLACEMENT_HELD, expected, 0)
        ex = hand_in_task[9] - expected[9]
        ey = hand_in_task[10] - expected[10]
        ez = hand_in_task[11] - expected[11]
        o[at_pose] = math.sqrt(ex * ex + ey * ey + ez * ez)
        o[at_pose + 1] = rotation_angle(hand_in_task, expected)
        loaded_torques(o, at_bias, o, at_matrix, row, PLACEMENT_WRENCH, nv, o, at_torques)
        effort_rows_into(o, at_bias, o, at_matrix, limit[k], nv, o, at_rows, o, at_rhs, o, at_kept)
        o[layout[OUT_RATIO]] = effort_ratio_of(o, at_torques, limit[k], nv)
        o[layout[OUT_UNREACHABLE]] = unreachable(o, at_bias, o, at_matrix, limit[k], nv)
        for j in range(nv):
            if o[at_kept + j] != out[0, at_kept + j]:
                uniform = False
    return uniform


def loaded_torques(
    bias: Array,
    b: int,
    matrix: Array,
    m: int,
    wrench: Array,
    w: int,
    nv: int,
    torques: Array,
    t: int,
) -> None:  # pragma: no cover - inlined
    """torques[t:t+nv] = τ₀ + A φ: bias[b:b+nv], matrix[m:] (nv × 6, row-major), wrench
    φ = wrench[w:w+6]."""
    for j in range(nv):
        torque = bias[b + j]
        for c in range(6):
            torque += matrix[m + 6 * j + c] * wrench[w + c]
        torques[t + j] = torque


def effort_rows_into(
    bias: Array,
    b: int,
    matrix: Array,
    m: int,
    limit: Array,
    nv: int,
    rows: Array,
    r: int,
    rhs: Array,
    h: int,
    kept: Array,
    k: int,
) -> int:  # pragma: no cover - inlined
    """The normalised effort rows (`allocsvc.allocation.limits.effort`) of one state: for
    each joint j the hand's wrench moves (A_j ≠ 0) and that has a finite limit, the rows
    ±A_j / ‖A_j‖ (rows[r:], 2 nv × 6 row-major: the m kept joints' max rows, then their min
    rows) with right-hand sides (limit_j ∓ τ₀_j) / ‖A_j‖ (rhs[h:]); kept[k + j] 1.0 for a
    kept joint, else 0.0. Returns m."""
    kept_count = 0
    for j in range(nv):
        total = 0.0
        for c in range(6):
            total += matrix[m + 6 * j + c] * matrix[m + 6 * j + c]
        norm = math.sqrt(total)
        keep = limit[j] < math.inf and norm > 0.0
        kept[k + j] = 1.0 if keep else 0.0
        if keep:
            kept_count += 1
    t = 0
    for j in range(nv):
        if kept[k + j] == 0.0:
            continue
        total = 0.0
        for c in range(6):
            total += matrix[m + 6 * j + c] * matrix[m + 6 * j + c]
        scale = math.sqrt(total)
        for c in range(6):
            rows[r + 6 * t + c] = matrix[m + 6 * j + c] / scale
            rows[r + 6 * (kept_count + t) + c] = -matrix[m + 6 * j + c] / scale
        rhs[h + t] = (limit[j] - bias[b + j]) / scale
        rhs[h + kept_count + t] = (limit[j] + bias[b + j]) / scale
        t += 1
    return kept_count


def effort_ratio_of(torques: Array, t: int, limit: Array, nv: int) -> float:  # pragma: no cover
    """max_j |τ_j| / limit_j over the joints with a finite limit (torques[t:t+nv]); NO_RATIO
    when no joint has one. A NaN torque makes the ratio NaN (as numpy's max)."""
    ratio = NO_RATIO
    for j in range(nv):
        if limit[j] < math.inf:
            value = abs(torques[t + j]) / limit[j]
            if ratio == NO_RATIO or value > ratio or math.isnan(value):
                ratio = value
            if math.isnan(ratio):
                return ratio
    return ratio


def unreachable(
    bias: Array, b: int, matrix: Array, m: int, limit: Array, nv: int
) -> int:  # pragma: no cover - inlined
    """How many joints exceed their limit at τ₀ (|τ₀_j| > limit_j) and cannot be moved by the
    hand's wrench (A_j = 0): no allocation brings them within it."""
    count = 0
    for j in range(nv):
        if abs(bias[b + j]) > limit[j]:
            moved = False
            for c in range(6):
                if matrix[m + 6 * j + c] != 0.0:
                    moved = True
            if not moved:
                count += 1
    return count


def torques_at(out: Array, wrenches: Array, limit: Array, torques: Array, ratios: Array) -> None:
    """τ = τ₀ + A φ (`loaded_torques`) and the effort ratio (`effort_ratio_of`) at K states
    from their output rows: out (K, `out_layout(nv)[OUT_FIELDS]`, τ₀ and A read there),
    wrenches (K, 6), limit (K, nv) in; torques (K, nv) and ratios (K) out."""
    nv = limit.shape[1]
    layout = out_layout(nv)
    for k in range(out.shape[0]):
        loaded_torques(
            out[k], layout[OUT_BIAS], out[k], layout[OUT_MATRIX], wrenches[k], 0, nv, torques[k], 0
        )
        ratios[k] = effort_ratio_of(torques[k], 0, limit[k], nv)


def effort_ratios_of(torques: Array, limit: Array, ratios: Array) -> None:
    """`effort_ratio_of` of each row of torques (K, nv) against limit (K, nv): ratios (K) out."""
    for k in range(torques.shape[0]):
        ratios[k] = effort_ratio_of(torques[k], 0, limit[k], torques.shape[1])


def arm_terms(
    joints: IndexArray,
    bodies: Array,
    held_joint: int,
    held_placement: Array,
    state: Array,
    mount: Array,
    grapple: Array,
    gravity: Array,
    wrench: Array,
    limit: Array,
    out: Array,
) -> bool:
    """`robot_terms` of one arm at one state (`state` its row, nq + 2 nv; `limit` its nv
    effort limits): its placement row is its mount's (`mount`: base and held frame) with the
    grapple G_i in the task frame (`grapple`, 4 × 4 homogeneous), `gravity` and φ_i (`wrench`)
    filled in; out (1, `out_layout(nv)[OUT_FIELDS]`)."""
    placements = np.empty((1, PLACEMENT_FIELDS))
    for c in range(PLACEMENT_FIELDS):
        placements[0, c] = mount[c]
    for r in range(3):
        for c in range(3):
            placements[0, PLACEMENT_GRAPPLE + 3 * r + c] = grapple[r, c]
        placements[0, PLACEMENT_GRAPPLE + 9 + r] = grapple[r, 3]
        placements[0, PLACEMENT_GRAVITY + r] = gravity[r]
    for c in range(6):
        placements[0, PLACEMENT_WRENCH + c] = wrench[c]
    return robot_terms(
        joints, bodies, held_joint, held_placement, state.reshape((1, state.shape[0])),
        placements, limit.reshape((1, limit.shape[0])), out,
    )  # fmt: skip


def request_terms(
    joints: IndexArray,
    bodies: Array,
    held_joint: int,
    held_placement: Array,
    state: Array,
    mounts: Array,
    limit: Array,
    arm_of: IndexArray,
    arms: Array,
    arm_out: Array,
    load_row: Array,
    summary_row: Array,
    gravity: Array,
    tolerances: Array,
    placements: Array,
    out: Array,
    rows: Array,
    floats: Array,
    ints: IndexArray,
) -> tuple[bool, int, float, int]:
    """`robot_terms` of one request's arms whose robots are one model holding one frame, at
    the closed form φ, and the closed form's standing against their effort rows — the robot
    part of a solve in one call.

    State k is arm a = arm_of[k] of the request (a ≥ 0 enforces its effort limits, −1 − a
    does not). Its placement row is its mount's (`mounts`: base and held frame) with the
    grapple G_a in the task frame (R_G from the request kernel's ``ARM_OUT_GRAPPLE_ROTATION``,
    origin p_L + R_L p_G), `gravity` and φ_a (``ARM_OUT_WRENCH``) filled in (`placements`,
    out). The enforcing states' effort rows are stacked, state by state, into `rows` (m × 6),
    their right-hand sides and arms into floats[:size] and ints[:size] (size = K · 2 nv), and
    measured against φ by the limit kernel's `limit_standing` (tolerances = (fast path,
    active); slacks into floats[size:], active positions into ints[size:]).

    Parameters
    ----------
    arms, arm_out, load_row, summary_row
        The request's arm rows, their kernel outputs, its load row and its summary row
        (`allocsvc.kernels.request_rows`).

    Returns
    -------
    (True when every state keeps the same joints, m, s, active count or −1 when the closed
    form breaks an effort limit).
    """
    count = state.shape[0]
    size = rows.shape[0]
    for k in range(count):
        arm = arm_of[k] if arm_of[k] >= 0 else -1 - arm_of[k]
        for c in range(PLACEMENT_FIELDS):
            placements[k, c] = mounts[k, c]
        for c in range(9):
            placements[k, PLACEMENT_GRAPPLE + c] = arm_out[arm, ARM_OUT_GRAPPLE_ROTATION + c]
        for r in range(3):
            placements[k, PLACEMENT_GRAPPLE + 9 + r] = load_row[LOAD_POSITION + r] + (
                summary_row[OUT_LOAD_ROTATION + 3 * r] * arms[arm, ARM_POSITION]
                + summary_row[OUT_LOAD_ROTATION + 3 * r + 1] * arms[arm, ARM_POSITION + 1]
                + summary_row[OUT_LOAD_ROTATION + 3 * r + 2] * arms[arm, ARM_POSITION + 2]
            )
            placements[k, PLACEMENT_GRAVITY + r] = gravity[r]
        for c in range(6):
            placements[k, PLACEMENT_WRENCH + c] = arm_out[arm, ARM_OUT_WRENCH + c]
    uniform = robot_terms(
        joints, bodies, held_joint, held_placement, state, placements, limit, out
    )
    nv = limit.shape[1]
    layout = out_layout(nv)
    m = 0
    for k in range(count):
        if arm_of[k] < 0:
            continue
        kept = 0
        for j in range(nv):
            if out[k, layout[OUT_KEPT] + j] != 0.0:
                kept += 1
        for t in range(2 * kept):
            for c in range(6):
                rows[m, c] = out[k, layout[OUT_ROWS] + 6 * t + c]
            floats[m] = out[k, layout[OUT_RHS] + t]
            ints[m] = arm_of[k]
            m += 1
    n = arm_out.shape[0]
    phi = np.empty(6 * n)
    for arm in range(n):
        for c in range(6):
            phi[6 * arm + c] = arm_out[arm, ARM_OUT_WRENCH + c]
    unit, active = limit_standing(
        rows[:m], floats[:m], ints[:m], np.zeros((0, 3, 3)), np.zeros(0, dtype=np.int64),
        np.zeros((0, 3)), np.zeros(0), np.zeros(0, dtype=np.int64), phi,
        summary_row[OUT_REQUIRED_WRENCH : OUT_REQUIRED_WRENCH + 6], tolerances[0],
        tolerances[1], floats[size : size + m], ints[size : size + m],
    )  # fmt: skip
    return uniform, m, unit, active


def effort_rows(
    bias: Array, matrix: Array, limit: Array, rows: Array, rhs: Array, kept: Array
) -> bool:
    """`effort_rows_into` at K states: bias (K, nv), matrix (K, 6 nv), limit (K, nv) in;
    rows (K, 12 nv), rhs (K, 2 nv), kept (K, nv) out. True when every state keeps the same
    joints."""
    nv = bias.shape[1]
    uniform = True
    for k in range(bias.shape[0]):
        effort_rows_into(bias[k], 0, matrix[k], 0, limit[k], nv, rows[k], 0, rhs[k], 0, kept[k], 0)
        for j in range(nv):
            if kept[k, j] != kept[0, j]:
                uniform = False
    return uniform


def supporting_joints(joints: IndexArray, held_joint: int) -> NDArray[np.bool_]:  # pragma: no cover
    """True for each joint on the chain from the base to `held_joint` (the joints whose motion
    moves the held frame)."""
    supports = np.zeros(joints.shape[0], dtype=np.bool_)
    j = held_joint
    while j > 0:
        supports[j] = True
        j = joints[j, JOINT_PARENT]
    return supports


def forward_kinematics(
    joints: IndexArray, bodies: Array, q: Array, motion: Array, placed: Array, world: Array
) -> None:  # pragma: no cover - inlined
    """world[i] = oMi, every joint's pose in the base (placed[i] = liMi; motion: scratch 12),
    as `robot_terms`' forward pass places them."""
    for c in range(POSE_FIELDS):
        world[0, c] = 0.0
    world[0, 0] = world[0, 4] = world[0, 8] = 1.0
    for i in range(1, joints.shape[0]):
        subspace = bodies[i, BODY_SUBSPACE : BODY_SUBSPACE + 6]
        joint_transform(joints[i, JOINT_TYPE], subspace, q, joints[i, JOINT_INDEX_Q], motion)
        compose(bodies[i], BODY_ROTATION, motion, 0, placed[i], 0)
        compose(world[joints[i, JOINT_PARENT]], 0, placed[i], 0, world[i], 0)


def log3_into(rotation: Array, r: int, out: Array, o: int) -> float:  # pragma: no cover
    """out[o:o+3] = log3(R) of the rotation rotation[r:r+9] (row-major): the rotation vector
    θ·axis; returns θ [rad]. θ = atan2(sin, cos) as `rotation_angle`; near π the axis comes
    from R's diagonal (the skew part vanishes there)."""
    sx = rotation[r + 7] - rotation[r + 5]
    sy = rotation[r + 2] - rotation[r + 6]
    sz = rotation[r + 3] - rotation[r + 1]
    sine = 0.5 * math.sqrt(sx * sx + sy * sy + sz * sz)
    cosine = 0.5 * (rotation[r] + rotation[r + 4] + rotation[r + 8] - 1.0)
    theta = math.atan2(sine, cosine)
    if cosine > -0.99:
        # θ / (2 sin θ), → 1/2 + θ²/12 as θ → 0
        factor = 0.5 + theta * theta / 12.0 if sine < 1e-8 else 0.5 * theta / sine
        out[o] = factor * sx
        out[o + 1] = factor * sy
        out[o + 2] = factor * sz
        return theta
    # Near π: R ≈ 2 a aᵀ − I, the axis from the largest diagonal term, its sign from the skew.
    best = 0
    for c in range(1, 3):
        if rotation[r + 4 * c] > rotation[r + 4 * best]:
            best = c
    a = np.empty(3)
    a[best] = math.sqrt(max(0.0, (rotation[r + 4 * best] - cosine) / (1.0 - cosine)))
    for c in range(3):
        if c != best:
            a[c] = (rotation[r + 3 * best + c] + rotation[r + 3 * c + best]) / (
                2.0 * (1.0 - cosine) * a[best]
            )
    skew = sx if best == 0 else (sy if best == 1 else sz)
    sign = -1.0 if skew < 0.0 else 1.0
    norm = math.sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2])
    for c in range(3):
        out[o + c] = sign * theta * a[c] / norm
    return theta


def log6_into(pose: Array, out: Array) -> None:  # pragma: no cover - inlined
    """out[:6] = log6 of the pose pose[:12] ([v; ω], as ``pin.log6``): ω = log3(R),
    v = V(ω)⁻¹ p with V⁻¹ = I − ½[ω]× + (1/θ²)(1 − θ sin θ / (2(1 − cos θ)))[ω]×²."""
    theta = log3_into(pose, 0, out, 3)
    wx, wy, wz = out[3], out[4], out[5]
    px, py, pz = pose[9], pose[10], pose[11]
    if theta < 1e-4:
        beta = 1.0 / 12.0 + theta * theta / 720.0
    else:
        beta = (1.0 - theta * math.sin(theta) / (2.0 * (1.0 - math.cos(theta)))) / (theta * theta)
    cx = wy * pz - wz * py  # ω × p
    cy = wz * px - wx * pz
    cz = wx * py - wy * px
    ccx = wy * cz - wz * cy  # ω × (ω × p)
    ccy = wz * cx - wx * cz
    ccz = wx * cy - wy * cx
    out[0] = px - 0.5 * cx + beta * ccx
    out[1] = py - 0.5 * cy + beta * ccy
    out[2] = pz - 0.5 * cz + beta * ccz


def integrate_into(
    joints: IndexArray, q: Array, step: Array, scale: float, out: Array
) -> None:  # pragma: no cover - inlined
    """out = q ⊕ scale·step (``pin.integrate``): angles and displacements add; a (cos, sin)
    pair turns by its angle and is brought back to unit norm to first order."""
    for i in range(1, joints.shape[0]):
        a = joints[i, JOINT_INDEX_Q]
        v = scale * step[joints[i, JOINT_INDEX_V]]
        if joints[i, JOINT_TYPE] == REVOLUTE_UNBOUNDED:
            cosine, sine = math.cos(v), math.sin(v)
            c = cosine * q[a] - sine * q[a + 1]
            s = sine * q[a] + cosine * q[a + 1]
            shrink = (3.0 - (c * c + s * s)) * 0.5
            out[a] = c * shrink
            out[a + 1] = s * shrink
        else:
            out[a] = q[a] + v


def frame_jacobian_into(
    joints: IndexArray,
    bodies: Array,
    world: Array,
    supports: NDArray[np.bool_],
    frame: Array,
    local: bool,
    jacobian: Array,
) -> None:  # pragma: no cover - inlined
    """jacobian (6 × nv) of the frame `frame` (its pose in the base, 12): column j is joint j's
    motion oMj·S_j seen in the frame (LOCAL: frame⁻¹ acting on it) or at the frame's origin
    in base axes (LOCAL_WORLD_ALIGNED), zero for a joint that does not carry the frame."""
    column = np.empty(6)
    for i in range(1, joints.shape[0]):
        j = joints[i, JOINT_INDEX_V]
        if not supports[i]:
            for r in range(6):
                jacobian[r, j] = 0.0
            continue
        pose = world[i]
        subspace = bodies[i, BODY_SUBSPACE : BODY_SUBSPACE + 6]
        for r in range(3):
            column[3 + r] = (
                pose[3 * r] * subspace[3] + pose[3 * r + 1] * subspace[4]
                + pose[3 * r + 2] * subspace[5]
            )  # fmt: skip
            column[r] = (
                pose[3 * r] * subspace[0] + pose[3 * r + 1] * subspace[1]
                + pose[3 * r + 2] * subspace[2]
            )  # fmt: skip
        px, py, pz = pose[9], pose[10], pose[11]
        ox, oy, oz = column[3], column[4], column[5]
        column[0] += py * oz - pz * oy  # the linear part at the base origin: v + p × ω
        column[1] += pz * ox - px * oz
        column[2] += px * oy - py * ox
        if local:
            motion_act_inverse(frame, 0, column, 0, jacobian[:, j], 0)
        else:
            fx, fy, fz = frame[9], frame[10], frame[11]
            jacobian[0, j] = column[0] - (fy * oz - fz * oy)
            jacobian[1, j] = column[1] - (fz * ox - fx * oz)
            jacobian[2, j] = column[2] - (fx * oy - fy * ox)
            jacobian[3, j] = ox
            jacobian[4, j] = oy
            jacobian[5, j] = oz


def damped_step(
    jacobian: Array, rhs: Array, damping: float, out: Array
) -> None:  # pragma: no cover - inlined
    """out = Jᵀ (J Jᵀ + λ² I)⁻¹ rhs (damped least squares; J 6 × nv): the Gram matrix's
    Cholesky factor solves it; one that is not numerically positive definite falls back to
    Gaussian elimination with partial pivoting."""
    gram = np.empty((6, 6))
    for r in range(6):
        for c in range(6):
            total = 0.0
            for j in range(jacobian.shape[1]):
                total += jacobian[r, j] * jacobian[c, j]
            gram[r, c] = total
        gram[r, r] += damping * damping
    solution = np.empty(6)
    factor = np.zeros((6, 6))
    definite = True
    for r in range(6):
        for c in range(r + 1):
            total = gram[r, c]
            for k in range(c):
                total -= factor[r, k] * factor[c, k]
            if r == c:
                if total <= 0.0 or math.isnan(total):
                    definite = False
                    break
                factor[r, r] = math.sqrt(total)
            else:
                factor[r, c] = total / factor[c, c]
        if not definite:
            break
    if definite:
        for r in range(6):  # L y = rhs, then Lᵀ x = y
            total = rhs[r]
            for k in range(r):
                total -= factor[r, k] * solution[k]
            solution[r] = total / factor[r, r]
        for r in range(5, -1, -1):
            total = solution[r]
            for k in range(r + 1, 6):
                total -= factor[k, r] * solution[k]
            solution[r] = total / factor[r, r]
    else:
        a = gram.copy()
        b = rhs[:6].copy()
        for c in range(6):
            pivot = c
            for r in range(c + 1, 6):
                if abs(a[r, c]) > abs(a[pivot, c]):
                    pivot = r
            for k in range(6):
                a[c, k], a[pivot, k] = a[pivot, k], a[c, k]
            b[c], b[pivot] = b[pivot], b[c]
            for r in range(c + 1, 6):
                ratio = a[r, c] / a[c, c]
                for k in range(c, 6):
                    a[r, k] -= ratio * a[c, k]
                b[r] -= ratio * b[c]
        for r in range(5, -1, -1):
            total = b[r]
            for k in range(r + 1, 6):
                total -= a[r, k] * solution[k]
            solution[r] = total / a[r, r]
    for j in range(jacobian.shape[1]):
        total = 0.0
        for r in range(6):
            total += jacobian[r, j] * solution[r]
        out[j] = total


def follow_frame_path(
    joints: IndexArray,
    bodies: Array,
    held_joint: int,
    held_placement: Array,
    start: Array,
    targets: Array,
    twists: Array,
    times: Array,
    settings: Array,
    qs: Array,
    dqs: Array,
    errors: Array,
) -> None:
    """Differential IK along K target poses of the held frame (`allocsvc.robots.ik`'s
    docstring): qs (K, nq), dqs (K, nv) and the pose errors (K, 2: position [m], angle [rad])
    out.

    Parameters
    ----------
    start
        The seed configuration (nq).
    targets
        T_k, the held frame's pose in the robot's base per sample (K, 12 pose rows).
    twists
        V_k, the held frame origin's velocity and angular velocity, base axes (K, 6).
    times
        Sample times (K) [s].
    settings
        (convergence tolerance, iterations at most, damping λ).
    """
    tolerance, iterations, damping = settings[0], int(settings[1]), settings[2]
    count = joints.shape[0]
    nq, nv = qs.shape[1], dqs.shape[1]
    placed = np.empty((count, POSE_FIELDS))
    world = np.empty((count, POSE_FIELDS))
    motion = np.empty(POSE_FIELDS)
    frame = np.empty(POSE_FIELDS)
    inverse = np.empty(POSE_FIELDS)
    relative = np.empty(POSE_FIELDS)
    error = np.empty(6)
    step = np.empty(nv)
    jacobian = np.empty((6, nv))
    q = start.copy()
    moved = np.empty(nq)
    supports = supporting_joints(joints, held_joint)
    for k in range(targets.shape[0]):
        if k > 0:  # the predictor: q_{k-1} moved along dq_{k-1} for the step
            integrate_into(joints, q, dqs[k - 1], times[k] - times[k - 1], moved)
            for c in range(nq):
                q[c] = moved[c]
        for iteration in range(iterations + 1):
            forward_kinematics(joints, bodies, q, motion, placed, world)
            compose(world[held_joint], 0, held_placement, 0, frame, 0)
            for r in range(3):  # frame⁻¹ = (Rᵀ, −Rᵀ p)
                for c in range(3):
                    inverse[3 * r + c] = frame[3 * c + r]
            for r in range(3):
                inverse[9 + r] = -(
                    inverse[3 * r] * frame[9] + inverse[3 * r + 1] * frame[10]
                    + inverse[3 * r + 2] * frame[11]
                )  # fmt: skip
            compose(inverse, 0, targets[k], 0, relative, 0)
            log6_into(relative, error)
            size = 0.0
            for c in range(6):
                size += error[c] * error[c]
            if math.sqrt(size) <= tolerance or iteration == iterations:
                break
            frame_jacobian_into(joints, bodies, world, supports, frame, True, jacobian)
            damped_step(jacobian, error, damping, step)
            integrate_into(joints, q, step, 1.0, moved)
            for c in range(nq):
                q[c] = moved[c]
        ex = frame[9] - targets[k, 9]
        ey = frame[10] - targets[k, 10]
        ez = frame[11] - targets[k, 11]
        errors[k, 0] = math.sqrt(ex * ex + ey * ey + ez * ez)
        errors[k, 1] = rotation_angle(frame, targets[k])
        for c in range(nq):
            qs[k, c] = q[c]
        frame_jacobian_into(joints, bodies, world, supports, frame, False, jacobian)
        damped_step(jacobian, twists[k], damping, dqs[k])


def rotation_angle(first: Array, second: Array) -> float:  # pragma: no cover - inlined
    """The angle of R₁ᵀR₂ [rad] as atan2(sin, cos) (accurate near 0 and π, where acos and
    asin lose digits): sin from its skew part, cos from its trace."""
    e = np.empty(9)
    for r in range(3):
        for c in range(3):
            e[3 * r + c] = (
                first[r] * second[c] + first[3 + r] * second[3 + c] + first[6 + r] * second[6 + c]
            )
    sx = e[7] - e[5]
    sy = e[2] - e[6]
    sz = e[3] - e[1]
    sine = 0.5 * math.sqrt(sx * sx + sy * sy + sz * sz)
    cosine = 0.5 * (e[0] + e[4] + e[8] - 1.0)
    return math.atan2(sine, cosine)


ENTRIES = (
    "robot_terms",
    "arm_terms",
    "request_terms",
    "torques_at",
    "effort_ratios_of",
    "effort_rows",
    "follow_frame_path",
)
"""The functions `allocsvc.kernels.robot_kernels` compiles, each with `HELPERS` inline."""

HELPERS = (
    "out_layout",
    "robot_terms",
    "limit_standing",
    "limit_slacks",
    "scale_of_arrays",
    "effort_ratio_of",
    "unreachable",
    "loaded_torques",
    "effort_rows_into",
    "compose",
    "joint_transform",
    "motion_act_inverse",
    "force_act_add",
    "inertia_times",
    "rotation_angle",
    "supporting_joints",
    "forward_kinematics",
    "log3_into",
    "log6_into",
    "integrate_into",
    "frame_jacobian_into",
    "damped_step",
)
