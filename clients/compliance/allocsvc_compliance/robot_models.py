"""Real arm models from the example-robot-data URDFs, for MuJoCo and for the arm controllers.

One URDF text per arm feeds both sides, so the simulated arm and the controller's model are the
same robot: MuJoCo imports it (its own parser, its own dynamics), Pinocchio builds the
controller's model from it (gravity g(q), the hand Jacobian J(q), forward kinematics). Before
either sees it the text is prepared once:

- ``<visual>`` and ``<collision>`` elements go: their ``package://`` mesh paths do not load in
  MuJoCo, and the arms' links need no contacts here (only the hands touch the load);
  `mujoco_scene` draws the links as capsules instead;
- joints listed in `RobotSpec.locked_joints` (the Panda's two finger joints) become ``fixed``:
  the fingers stay closed, their mass stays on the hand.
"""

from __future__ import annotations

import importlib.metadata
import re
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np

from .spatial import FloatArray, Pose

ERD_DISTRIBUTION = "example-robot-data"
"""The PyPI distribution holding the URDFs."""


class RobotModelUnavailable(RuntimeError):
    """MuJoCo, the URDFs (example-robot-data) or Pinocchio are not installed, or a grasp pose
    is out of an arm's reach."""


@dataclass(frozen=True)
class RobotSpec:
    """Where one arm's URDF is and how it holds the load.

    Attributes
    ----------
    name
        Short name (``--robots``).
    urdf
        Path below example-robot-data's ``robots/`` directory.
    flange_link
        The last moving link: the MuJoCo body the hand (tool frame, wrist sensor) is fixed to.
    tool_frame
        The frame held rigidly at the grapple (the hand frame H of eq. 1).
    locked_joints
        Joints made fixed before loading (fingers).
    home_q
        Seeds of the inverse kinematics [rad], in model joint order; the first is the arm's
        natural posture for a horizontal tool pointing forward, x up.
    reach_m, rise_m
        Where the arm stands: its base this far behind the grapple [m] (horizontally) and this
        far below it [m] — a comfortable, elbow-up posture for that hand pose.
    """

    name: str
    urdf: str
    flange_link: str
    tool_frame: str
    locked_joints: tuple[str, ...] = ()
    home_q: tuple[tuple[float, ...], ...] = ()
    reach_m: float = 0.45
    rise_m: float = 0.25


ROBOTS: dict[str, RobotSpec] = {
    "ur5": RobotSpec(
        name="ur5",
        urdf="ur_description/urdf/ur5_robot.urdf",
        flange_link="wrist_3_link",
        tool_frame="tool0",
        home_q=(
            (0.0, -1.9, 2.0, -1.7, -1.57, 0.0),
            (0.0, -1.2, 1.6, -0.4, 1.57, 0.0),
            (0.0, -1.0, -1.6, 2.6, 1.57, 0.0),
        ),
    ),
    "panda": RobotSpec(
        name="panda",
        urdf="panda_description/urdf/panda.urdf",
        flange_link="panda_link7",
        tool_frame="panda_hand_tcp",
        locked_joints=("panda_finger_joint1", "panda_finger_joint2"),
        home_q=((0.0, -0.3, 0.0, -2.2, 0.0, 3.47, 0.785),),
        reach_m=0.55,
        rise_m=0.62,
    ),
}


def robots_directory() -> Path:
    """example-robot-data's ``robots/`` directory in the installed distribution."""
    try:
        distribution = importlib.metadata.distribution(ERD_DISTRIBUTION)
    except importlib.metadata.PackageNotFoundError:
        raise RobotModelUnavailable(
            "the MuJoCo world needs the arm models: pip install 'allocsvc-compliance[mujoco]'"
        ) from None
    path = Path(str(distribution.locate_file("cmeel.prefix/share/example-robot-data/robots")))
    if not path.is_dir():
        raise RobotModelUnavailable(f"{ERD_DISTRIBUTION} is installed but {path} is missing")
    return path


def robot_spec(name: str) -> RobotSpec:
    """The spec of a known robot (raises ValueError naming the known ones)."""
    try:
        return ROBOTS[name]
    except KeyError:
        raise ValueError(
            f"unknown robot {name!r}; choose from {', '.join(sorted(ROBOTS))}"
        ) from None


@cache
def prepared_urdf(name: str) -> str:
    """The URDF text of `name`, prepared for both MuJoCo and Pinocchio (module docstring)."""
    spec = robot_spec(name)
    text = (robots_directory() / spec.urdf).read_text(encoding="utf-8")
    text = re.sub(r"<visual\b.*?</visual>", "", text, flags=re.S)
    text = re.sub(r"<collision\b.*?</collision>", "", text, flags=re.S)
    for joint in spec.locked_joints:
        text, count = re.subn(
            rf'(<joint\s+name="{re.escape(joint)}"\s+type=")\w+(")', r"\1fixed\2", text
        )
        if count != 1:
            raise RobotModelUnavailable(f"{spec.urdf}: joint {joint!r} not found")
    return text


def _pinocchio() -> Any:
    try:
        import pinocchio
    except ImportError:
        raise RobotModelUnavailable(
            "the arm controllers need Pinocchio: pip install 'allocsvc-compliance[mujoco]'"
        ) from None
    return pinocchio


class ArmModel:
    """The controller's model of one arm (Pinocchio), all in the arm's base frame.

    Parameters
    ----------
    name
        A key of `ROBOTS`.

    Attributes
    ----------
    nq
        Joint count (revolute joints only: nq = nv).
    effort_limit
        |τ_j| limits from the URDF [N m].
    joint_names
        Model joint order.
    lower, upper
        Joint position limits [rad].
    """

    def __init__(self, name: str) -> None:
        pin = _pinocchio()
        self.spec = robot_spec(name)
        self._pin = pin
        self.model = pin.buildModelFromXML(prepared_urdf(name))
        self.data = self.model.createData()
        if self.model.nq != self.model.nv:
            raise RobotModelUnavailable(f"{name}: only revolute joints are supported")
        self.nq = int(self.model.nq)
        self.frame_id = int(self.model.getFrameId(self.spec.tool_frame))
        if self.frame_id >= self.model.nframes:
            raise RobotModelUnavailable(f"{name}: no frame {self.spec.tool_frame!r}")
        self.effort_limit = np.asarray(self.model.effortLimit, dtype=float).copy()
        self.lower = np.asarray(self.model.lowerPositionLimit, dtype=float).copy()
        self.upper = np.asarray(self.model.upperPositionLimit, dtype=float).copy()
        self.joint_names = tuple(str(n) for n in list(self.model.names)[1:])
        self._world_aligned = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        self._zero_acceleration = np.zeros(self.nq)

    def tool_in_flange(self) -> Pose:
        """The tool frame in the flange link's frame (constant)."""
        pin = self._pin
        q = np.zeros(self.nq)
        pin.framesForwardKinematics(self.model, self.data, q)
        flange = self.data.oMf[self.model.getFrameId(self.spec.flange_link)]
        tool = self.data.oMf[self.frame_id]
        relative = flange.actInv(tool)
        return Pose(np.array(relative.translation), np.array(relative.rotation))

    def kinematics(self, q: FloatArray) -> tuple[Pose, FloatArray]:
        """Tool frame in the base frame and its Jacobian (6 × nq, [linear; angular], base axes).

        The linear rows are those of the tool-frame origin (``LOCAL_WORLD_ALIGNED``).
        """
        self._pin.computeJointJacobians(self.model, self.data, q)
        return self._tool_pose_and_jacobian()

    def _tool_pose_and_jacobian(self) -> tuple[Pose, FloatArray]:
        """The tool frame and its Jacobian from the joint placements and Jacobians in `data`."""
        pin = self._pin
        pin.updateFramePlacements(self.model, self.data)
        placement = self.data.oMf[self.frame_id]
        jacobian = pin.getFrameJacobian(self.model, self.data, self.frame_id, self._world_aligned)
        return Pose(np.array(placement.translation), np.array(placement.rotation)), np.array(
            jacobian
        )

    def motion(self, q: FloatArray, dq: FloatArray) -> tuple[Pose, FloatArray, FloatArray]:
        """`kinematics` and the hand's bias acceleration J̇ q̇ at (q, q̇), from one forward pass.

        J̇ q̇ is the hand's classical acceleration at q̈ = 0, base axes [m/s², rad/s²].
        """
        pin = self._pin
        pin.forwardKinematics(self.model, self.data, q, dq, self._zero_acceleration)
        pin.computeJointJacobians(self.model, self.data)  # at the pass's joint placements
        pose, jacobian = self._tool_pose_and_jacobian()
        acceleration = pin.getFrameClassicalAcceleration(
            self.model, self.data, self.frame_id, self._world_aligned
        )
        return pose, jacobian, np.asarray(acceleration.vector, dtype=float)

    def inverse_dynamics(
        self, q: FloatArray, dq: FloatArray, ddq: FloatArray, gravity_in_base: FloatArray
    ) -> FloatArray:
        """τ = M(q) q̈ + C(q, q̇) q̇ + g(q) (RNEA) [N m]."""
        self.model.gravity.linear = np.asarray(gravity_in_base, dtype=float)
        return np.array(self._pin.rnea(self.model, self.data, q, dq, ddq))

    def gravity_torque(self, q: FloatArray, gravity_in_base: FloatArray) -> FloatArray:
        """g(q): the joint torques that hold the arm against gravity [N m]."""
        self.model.gravity.linear = np.asarray(gravity_in_base, dtype=float)
        return np.array(self._pin.computeGeneralizedGravity(self.model, self.data, q))

    def inverse_kinematics(self, target_in_base: Pose) -> FloatArray:
        """q with the tool frame at `target_in_base`: damped Newton steps kept inside the joint
        limits, from the spec's seeds and seeded random ones; of the solutions found, the one
        nearest the first seed (the arm's natural posture, elbow up).

        Raises
        ------
        RobotModelUnavailable
            If no seed converges within the joint limits (the target is out of reach).
        """
        from .spatial import rotvec_from_rotation

        rng = np.random.default_rng(0)
        margin = 0.05 * (self.upper - self.lower)
        seeds = [np.array(s, dtype=float) for s in self.spec.home_q] + [
            rng.uniform(self.lower + margin, self.upper - margin) for _ in range(40)
        ]
        solutions: list[FloatArray] = []
        for seed in seeds:
            if len(solutions) >= 6:
                break
            q = np.clip(seed, self.lower, self.upper)
            for _ in range(100):
                pose, jacobian = self.kinematics(q)
                error = np.concatenate(
                    [
                        target_in_base.position - pose.position,
                        rotvec_from_rotation(target_in_base.rotation @ pose.rotation.T),
                    ]
                )
                if np.max(np.abs(error)) < 1e-10:
                    solutions.append(q)
                    break
                step = jacobian.T @ np.linalg.solve(jacobian @ jacobian.T + 1e-6 * np.eye(6), error)
                q = np.clip(q + step, self.lower, self.upper)
        if solutions:
            return min(solutions, key=lambda q: float(np.linalg.norm(q - seeds[0])))
        raise RobotModelUnavailable(
            f"{self.spec.name}: the grasp pose is out of reach from its base "
            f"(tool at {np.round(target_in_base.position, 3).tolist()} m in the base frame)"
        )
