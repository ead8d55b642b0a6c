"""The robot path's tolerances, pinned from both sides (the pattern of
tests/properties/test_tolerances.py).

Each test puts an input a factor 3 inside and a factor 3 outside the documented value (the
numbers are written here, not read from the module), so it passes at the value and fails if the
value moves by 10× either way.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from allocsvc.codec.robot import decode_robot
from allocsvc.motion.robot_plan import arm_following
from allocsvc.robots import ArmRobot
from allocsvc.robots.ik import JointPath, follow_frame
from allocsvc.robots.models import named_model

from .scenes import frame_in_base, two_ur5_box

INSIDE, OUTSIDE = 1.0 / 3.0, 3.0
"""Where the two cases sit, as factors of the documented value."""

DOCUMENTED_IK_CONVERGENCE = 1e-10
"""[m or rad] ‖log6(FK⁻¹ T)‖ at which the IK stops (allocsvc/tolerances.py)."""

DOCUMENTED_EFFORT_RATIO = 1e-6
"""[-] How far past 1 a plan's |value| / limit may go before it is a violation."""


def _ur5_arm() -> ArmRobot:
    request = two_ur5_box()
    return decode_robot(request["arms"][0]["robot"], "/arms/0/robot")


def test_ik_stops_within_1e_10_and_steps_beyond() -> None:
    """A target whose pose error from the seed is ν (‖ν‖ known): inside the tolerance the IK
    takes no step (q is the seed, bit for bit), outside it moves q towards the target."""
    arm = _ur5_arm()
    reached = frame_in_base("ur5", arm.q)
    direction = np.array([1.0, -2.0, 0.5, 0.3, 0.2, -1.0])
    direction /= np.linalg.norm(direction)
    for factor, steps in ((INSIDE, False), (OUTSIDE, True)):
        error = direction * DOCUMENTED_IK_CONVERGENCE * factor
        target = reached * pin.exp6(error)
        path = follow_frame(arm, [target], np.zeros((1, 6)), np.array([0.0]))
        moved = not np.array_equal(path.q[0], arm.q)
        assert moved == steps, (factor, path.q[0] - arm.q)


def _path(arm: ArmRobot, dq: np.ndarray) -> JointPath:
    return JointPath(
        q=np.asarray(arm.q, dtype=float)[None, :],
        dq=dq[None, :],
        ddq=np.zeros((1, arm.robot.nv)),
        position_error=np.zeros(1),
        angle_error=np.zeros(1),
    )


def test_a_plan_counts_a_joint_beyond_its_limit_past_1_plus_1e_6() -> None:
    """Joint 2's torque and velocity at limit · (1 + 1e-6 · factor): within the tolerance no
    violation, beyond it the joint and kind of the first violation."""
    arm = _ur5_arm()
    ur5 = named_model("ur5")
    for kind in ("effort", "velocity"):
        for factor, violated in ((INSIDE, False), (OUTSIDE, True)):
            over = 1.0 + DOCUMENTED_EFFORT_RATIO * factor
            torques = 0.5 * arm.effort_limit
            dq = 0.5 * ur5.velocity_limit
            if kind == "effort":
                torques[2] = -arm.effort_limit[2] * over
            else:
                dq[2] = ur5.velocity_limit[2] * over
            following = arm_following("left", arm, _path(arm, dq), np.array([0.0]), torques[None])
            violation = following.first_violation
            if not violated:
                assert violation is None, (kind, factor, violation)
                continue
            assert violation is not None, (kind, factor)
            assert (violation.kind, violation.joint) == (kind, ur5.joint_names[2])
