"""The ideal effector (paper § I) behind one virtual robot interface.

An ideal effector "can ideally execute force/torque or motion commands, or exhibit a specified
compliance behaviour in all six spatial directions". Here it is a massless Cartesian impedance
(an admittance, really: it moves its hand) whose hand pose is the commanded reference plus an
offset δ, per direction j of the robot's base axes:

- ``motion``:      δ_j = 0 — the reference pose and twist are executed exactly;
- ``force``:       d_j · δ̇_j = w_cmd,j − w_j — a generalized damper (rate-servoed force
                   control) that moves until the wrench the hand applies equals the command;
- ``compliance``:  d_j · δ̇_j = w_cmd,j − w_j − k_j δ_j — a generalized spring k_j with damper d_j
                   around the reference (Mason's generalized spring, with a finite servo rate).

w is the wrench the hand applies to the load at the hand origin, base axes, i.e. the negated
wrist-sensor reading rotated with the hand orientation the robot knows exactly (encoders). The
robot knows nothing of the task frame: commands and states are in its own base frame. Every
robot — in process or a Zenoh node (`allocsvc_compliance.effector_node`) — is driven through
`VirtualRobot`, with the messages of ``schemas/robot.command.schema.json`` and
``schemas/robot.state.schema.json``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from .spatial import FloatArray, Pose, rotation_from_rotvec

MODES: tuple[str, ...] = ("motion", "force", "compliance")

DEFAULT_DAMPING = np.array([2000.0, 2000.0, 2000.0, 40.0, 40.0, 40.0])
"""Default generalized damper of force/compliance directions [N s/m ×3, N m s/rad ×3]."""


class MessageError(ValueError):
    """A command, state or step message does not have the required shape."""


def _vec(data: Any, length: int, where: str) -> FloatArray:
    try:
        array = np.asarray(data, dtype=float)
    except (TypeError, ValueError):
        raise MessageError(f"{where}: expected {length} numbers") from None
    if array.shape != (length,) or not np.all(np.isfinite(array)):
        raise MessageError(f"{where}: expected {length} finite numbers")
    return array


def wrench_to_message(wrench: FloatArray) -> dict[str, list[float]]:
    """A 6-vector [force; torque] as ``{"force": [...], "torque": [...]}``."""
    return {"force": [float(v) for v in wrench[:3]], "torque": [float(v) for v in wrench[3:]]}


def twist_to_message(twist: FloatArray) -> dict[str, list[float]]:
    """A 6-vector [linear; angular] as ``{"linear": [...], "angular": [...]}``."""
    return {"linear": [float(v) for v in twist[:3]], "angular": [float(v) for v in twist[3:]]}


def wrench_from_message(data: Any, where: str) -> FloatArray:
    """``{"force", "torque"}`` → 6-vector."""
    if not isinstance(data, dict):
        raise MessageError(f"{where}: expected an object with force and torque")
    return np.concatenate(
        [
            _vec(data.get("force"), 3, f"{where}/force"),
            _vec(data.get("torque"), 3, f"{where}/torque"),
        ]
    )


def _pose_from_message(data: Any, where: str) -> Pose:
    if not isinstance(data, dict):
        raise MessageError(f"{where}: expected a pose object")
    quat = _vec(data.get("orientation"), 4, f"{where}/orientation")
    if abs(np.linalg.norm(quat) - 1.0) > 1e-6:
        raise MessageError(f"{where}/orientation: not a unit quaternion")
    _vec(data.get("position"), 3, f"{where}/position")
    return Pose.from_wire(data)


def _modes(data: Any, where: str) -> tuple[str, ...]:
    if not isinstance(data, list | tuple) or len(data) != 6 or any(m not in MODES for m in data):
        raise MessageError(f"{where}: expected 6 of {MODES}")
    return tuple(str(m) for m in data)


@dataclass(frozen=True)
class EffectorCommand:
    """One command to one robot, in its base frame (see robot.command.schema.json).

    Attributes
    ----------
    robot
        Name of the robot.
    seq
        Sequence number.
    time_s
        Time the reference pose is for [s].
    modes
        Six of ``motion``, ``force``, ``compliance`` (base axes x, y, z, rx, ry, rz).
    hand_in_base
        Reference pose of the hand frame in the base frame.
    twist_in_base
        Reference twist of the hand origin, base axes [m/s, rad/s].
    acceleration_in_base
        Reference acceleration of the hand origin, base axes [m/s², rad/s²] (classical).
    wrench_in_base
        Wrench the hand should apply to the load at the hand origin, base axes [N, N m].
    stiffness
        Generalized spring per direction [N/m ×3, N m/rad ×3].
    damping
        Generalized damper per direction [N s/m ×3, N m s/rad ×3].
    """

    robot: str
    seq: int
    time_s: float
    modes: tuple[str, ...]
    hand_in_base: Pose
    twist_in_base: FloatArray = field(default_factory=lambda: np.zeros(6))
    acceleration_in_base: FloatArray = field(default_factory=lambda: np.zeros(6))
    wrench_in_base: FloatArray = field(default_factory=lambda: np.zeros(6))
    stiffness: FloatArray = field(default_factory=lambda: np.zeros(6))
    damping: FloatArray = field(default_factory=DEFAULT_DAMPING.copy)

    def to_message(self) -> dict[str, Any]:
        """The JSON object of robot.command.schema.json."""
        return {
            "robot": self.robot,
            "seq": int(self.seq),
            "time": float(self.time_s),
            "modes": list(self.modes),
            "pose": self.hand_in_base.to_wire(),
            "twist": twist_to_message(self.twist_in_base),
            "acceleration": twist_to_message(self.acceleration_in_base),
            "wrench": wrench_to_message(self.wrench_in_base),
            "stiffness": [float(v) for v in self.stiffness],
            "damping": [float(v) for v in self.damping],
        }

    @staticmethod
    def from_message(data: Any) -> EffectorCommand:
        """Parse a robot.command message.

        Raises
        ------
        MessageError
            If a required member is missing or malformed.
        """
        if not isinstance(data, dict):
            raise MessageError("command: expected an object")
        twist = data.get("twist", {"linear": [0, 0, 0], "angular": [0, 0, 0]})
        acceleration = data.get("acceleration", {"linear": [0, 0, 0], "angular": [0, 0, 0]})
        if not isinstance(twist, dict) or not isinstance(acceleration, dict):
            raise MessageError("command/twist and command/acceleration: expected objects")
        damping = _vec(data.get("damping", DEFAULT_DAMPING), 6, "command/damping")
        stiffness = _vec(data.get("stiffness", np.zeros(6)), 6, "command/stiffness")
        if np.any(damping <= 0.0) or np.any(stiffness < 0.0):
            raise MessageError("command: damping must be > 0 and stiffness >= 0")
        if not isinstance(data.get("robot"), str) or not isinstance(data.get("seq"), int):
            raise MessageError("command: robot (string) and seq (integer) are required")
        return EffectorCommand(
            robot=data["robot"],
            seq=data["seq"],
            time_s=float(_vec([data.get("time")], 1, "command/time")[0]),
            modes=_modes(data.get("modes"), "command/modes"),
            hand_in_base=_pose_from_message(data.get("pose"), "command/pose"),
            twist_in_base=np.concatenate(
                [
                    _vec(twist.get("linear"), 3, "command/twist/linear"),
                    _vec(twist.get("angular"), 3, "command/twist/angular"),
                ]
            ),
            acceleration_in_base=np.concatenate(
                [
                    _vec(acceleration.get("linear"), 3, "command/acceleration/linear"),
                    _vec(acceleration.get("angular"), 3, "command/acceleration/angular"),
                ]
            ),
            wrench_in_base=wrench_from_message(
                data.get("wrench", {"force": [0, 0, 0], "torque": [0, 0, 0]}), "command/wrench"
            ),
            stiffness=stiffness,
            damping=damping,
        )


@dataclass(frozen=True)
class EffectorState:
    """What a robot reports (see robot.state.schema.json).

    Attributes
    ----------
    robot, seq, time_s, modes
        Name, last applied command's seq, time [s], modes in effect.
    hand_in_base
        Hand frame in the base frame.
    twist_in_base
        Twist of the hand origin, base axes [m/s, rad/s].
    sensor_in_hand
        Wrist-sensor reading: the load's wrench on the hand at the hand origin, hand axes.
    offset_in_base
        Force/compliance displacement δ from the reference, base axes [m, rad].
    """

    robot: str
    seq: int
    time_s: float
    modes: tuple[str, ...]
    hand_in_base: Pose
    twist_in_base: FloatArray
    sensor_in_hand: FloatArray
    offset_in_base: FloatArray

    def to_message(self) -> dict[str, Any]:
        """The JSON object of robot.state.schema.json."""
        return {
            "robot": self.robot,
            "seq": int(self.seq),
            "time": float(self.time_s),
            "modes": list(self.modes),
            "pose": self.hand_in_base.to_wire(),
            "twist": twist_to_message(self.twist_in_base),
            "wrench": wrench_to_message(self.sensor_in_hand),
            "offset": [float(v) for v in self.offset_in_base],
        }

    @staticmethod
    def from_message(data: Any) -> EffectorState:
        """Parse a robot.state message (raises `MessageError`)."""
        if not isinstance(data, dict) or not isinstance(data.get("twist"), dict):
            raise MessageError("state: expected an object with a twist")
        twist = data["twist"]
        return EffectorState(
            robot=str(data.get("robot")),
            seq=int(data.get("seq", -1)),
            time_s=float(_vec([data.get("time")], 1, "state/time")[0]),
            modes=_modes(data.get("modes"), "state/modes"),
            hand_in_base=_pose_from_message(data.get("pose"), "state/pose"),
            twist_in_base=np.concatenate(
                [
                    _vec(twist.get("linear"), 3, "state/twist/linear"),
                    _vec(twist.get("angular"), 3, "state/twist/angular"),
                ]
            ),
            sensor_in_hand=wrench_from_message(data.get("wrench"), "state/wrench"),
            offset_in_base=_vec(data.get("offset"), 6, "state/offset"),
        )


class VirtualRobot(Protocol):
    """The one interface every robot is driven through, in process or over Zenoh."""

    name: str

    def step(
        self, dt_s: float, sensor_in_hand: FloatArray, command: EffectorCommand | None
    ) -> EffectorState:
        """Advance by `dt_s` [s] with the sensor reading of the step's start; apply `command`.

        ``dt_s == 0`` with a command resets the hand onto the command's reference.
        """
        ...

    def close(self) -> None:
        """Release what the robot holds (a Zenoh session, a process)."""
        ...


class IdealEffector:
    """An ideal effector: the law of the module docstring, stepped by the simulation.

    Parameters
    ----------
    name
        Robot name (the command's ``robot`` must match).
    """

    def __init__(self, name: str) -> None:
        self.name = name
        self._command: EffectorCommand | None = None
        self._reference = Pose.identity()
        self._time_s = 0.0
        self._offset = np.zeros(6)
        self._offset_rate = np.zeros(6)
        self._sensor = np.zeros(6)

    def _apply(self, command: EffectorCommand) -> None:
        if command.robot != self.name:
            raise MessageError(f"command for robot {command.robot!r} sent to {self.name!r}")
        self._command = command
        self._reference = command.hand_in_base
        self._time_s = command.time_s

    def _hand(self) -> Pose:
        return Pose(
            self._reference.position + self._offset[:3],
            rotation_from_rotvec(self._offset[3:]) @ self._reference.rotation,
        )

    def state(self) -> EffectorState:
        """The current state message content."""
        command = self._command
        twist = (command.twist_in_base if command else np.zeros(6)) + self._offset_rate
        return EffectorState(
            robot=self.name,
            seq=command.seq if command else -1,
            time_s=self._time_s,
            modes=command.modes if command else ("motion",) * 6,
            hand_in_base=self._hand(),
            twist_in_base=twist,
            sensor_in_hand=self._sensor.copy(),
            offset_in_base=self._offset.copy(),
        )

    def step(
        self, dt_s: float, sensor_in_hand: FloatArray, command: EffectorCommand | None
    ) -> EffectorState:
        """Advance by `dt_s` [s]; see `VirtualRobot.step`."""
        sensor = np.asarray(sensor_in_hand, dtype=float)
        self._sensor = sensor
        previous = self._command
        if previous is not None:
            # The wrench the hand applies to the load, base axes: the sensor reads its negative.
            rotation = self._hand().rotation
            applied = -np.concatenate([rotation @ sensor[:3], rotation @ sensor[3:]])
            active = np.array([mode != "motion" for mode in previous.modes])
            stiffness = np.where(
                np.array([mode == "compliance" for mode in previous.modes]), previous.stiffness, 0.0
            )
            rate = (previous.wrench_in_base - applied - stiffness * self._offset) / previous.damping
            self._offset_rate = np.where(active, rate, 0.0)
            self._offset = np.where(active, self._offset + dt_s * self._offset_rate, 0.0)
            if command is None:  # advance the reference along its twist
                twist = previous.twist_in_base
                self._reference = Pose(
                    self._reference.position + dt_s * twist[:3],
                    rotation_from_rotvec(dt_s * twist[3:]) @ self._reference.rotation,
                )
                self._time_s += dt_s
        if command is not None:
            self._apply(command)
            if previous is None or dt_s == 0.0:
                self._offset = np.zeros(6)
                self._offset_rate = np.zeros(6)
        elif previous is None:
            raise MessageError(f"robot {self.name!r} stepped before its first command")
        return self.state()

    def close(self) -> None:
        """Nothing to release in process."""
