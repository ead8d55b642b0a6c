"""ROS messages written from JSON requests, and ROS replies read back as JSON-like values.

The tests' own mapping, in the direction opposite to `allocsvc.ros.translate`'s: a case is
written once in the contract's JSON, sent as JSON to ``allocsvc/solve`` and, rewritten here
into ROS messages, to ``/allocsvc/solve``; the two answers must then agree to the last bit.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

GRAVITY = [0.0, 0.0, -9.81]
IDENTITY = {"position": [0.0, 0.0, 0.0], "orientation": [0.0, 0.0, 0.0, 1.0]}
ZERO3 = [0.0, 0.0, 0.0]


class Messages:
    """Message classes from a rosbags type store (the SDK's, built from local definitions)."""

    def __init__(self, store: Any) -> None:
        self.types = store.types

    def __getattr__(self, name: str) -> Any:
        for package in ("allocsvc_interfaces", "geometry_msgs", "std_msgs", "builtin_interfaces"):
            found = self.types.get(f"{package}/msg/{name}")
            if found is not None:
                return found
        raise AttributeError(name)

    def vector3(self, values: list[float]) -> Any:
        return self.Vector3(*map(float, values))

    def pose(self, pose: dict[str, Any] | None) -> Any:
        pose = {**IDENTITY, **(pose or {})}
        return self.Pose(
            position=self.Point(*map(float, pose["position"])),
            orientation=self.Quaternion(*map(float, pose["orientation"])),
        )

    def wrench(self, wrench: dict[str, Any] | None) -> Any:
        wrench = wrench or {}
        return self.Wrench(
            force=self.vector3(wrench.get("force", ZERO3)),
            torque=self.vector3(wrench.get("torque", ZERO3)),
        )

    def load(self, load: dict[str, Any]) -> Any:
        inertia = load.get("inertia", [[0.0] * 3] * 3)
        twist = load.get("twist", {})
        acceleration = load.get("acceleration", {})
        return self.LoadState(
            inertia=self.Inertia(
                m=float(load.get("mass", 0.0)),
                com=self.vector3(load.get("com", ZERO3)),
                ixx=inertia[0][0],
                ixy=inertia[0][1],
                ixz=inertia[0][2],
                iyy=inertia[1][1],
                iyz=inertia[1][2],
                izz=inertia[2][2],
            ),
            pose=self.pose(load.get("pose")),
            twist=self.Twist(
                linear=self.vector3(twist.get("linear", ZERO3)),
                angular=self.vector3(twist.get("angular", ZERO3)),
            ),
            acceleration=self.Accel(
                linear=self.vector3(acceleration.get("linear", ZERO3)),
                angular=self.vector3(acceleration.get("angular", ZERO3)),
            ),
        )

    def friction(self, friction: dict[str, Any]) -> Any:
        patch = friction.get("patch", {})
        return self.Friction(
            mu=float(friction["mu"]),
            normal_min=float(friction.get("normal_min", 0.0)),
            normal_max=_optional(friction.get("normal_max")),
            model=friction.get("model", ""),
            facets=int(friction.get("facets", 0)),
            torsion_mu=_optional(friction.get("torsion_mu")),
            patch_half_length=float(patch.get("half_length", 0.0)),
            patch_half_width=float(patch.get("half_width", 0.0)),
        )

    def limits(self, limits: dict[str, Any]) -> Any:
        def bounds(name: str, unbounded: float) -> np.ndarray:
            values = limits.get(name)
            if values is None:
                return np.zeros(0)
            return np.array([unbounded if v is None else v for v in values], dtype=np.float64)

        return self.ArmLimits(
            frame=limits.get("frame", ""),
            force_min=bounds("force_min", -math.inf),
            force_max=bounds("force_max", math.inf),
            torque_min=bounds("torque_min", -math.inf),
            torque_max=bounds("torque_max", math.inf),
            force_norm_max=_optional(limits.get("force_norm_max")),
            torque_norm_max=_optional(limits.get("torque_norm_max")),
            friction=[self.friction(limits["friction"])] if "friction" in limits else [],
        )

    def robot(self, robot: dict[str, Any]) -> Any:
        limit = robot.get("effort_limit")
        return self.RobotModel(
            model=robot.get("model", ""),
            urdf=robot.get("urdf", ""),
            frame=robot.get("frame", ""),
            frame_in_grapple=self.pose(robot.get("frame_in_grapple")),
            base=self.pose(robot.get("base")),
            q=np.array(robot["q"], dtype=np.float64),
            dq=np.array(robot.get("dq", []), dtype=np.float64),
            ddq=np.array(robot.get("ddq", []), dtype=np.float64),
            effort_limit=np.array(
                [] if limit is None else [math.inf if v is None else v for v in limit],
                dtype=np.float64,
            ),
            enforce_effort_limit=bool(robot.get("enforce_effort_limit", True)),
        )

    def arm(self, arm: dict[str, Any]) -> Any:
        cost = arm.get("cost", {})
        if "weight" in cost:
            values = [cost["weight"]]
        elif "diagonal" in cost:
            values = cost["diagonal"]
        elif "matrix" in cost:
            values = [x for row in cost["matrix"] for x in row]
        else:
            values = []
        return self.Arm(
            name=arm["name"],
            grapple=self.pose(arm["grapple"]),
            cost=np.array(values, dtype=np.float64),
            cost_frame=arm.get("cost_frame", ""),
            limits=[self.limits(arm["limits"])] if "limits" in arm else [],
            robot=[self.robot(arm["robot"])] if "robot" in arm else [],
        )

    def options(self, options: dict[str, Any]) -> Any:
        cross_check = {None: 0, True: 1, False: 2}[options.get("cross_check")]
        return self.SolveOptions(
            method=options.get("method", ""),
            solver=options.get("solver") or "",
            cross_check_solver=options.get("cross_check_solver") or "",
            cross_check=cross_check,
            strict=bool(options.get("strict", False)),
            return_distribution=bool(options.get("return_distribution", False)),
            on_infeasible=options.get("on_infeasible", ""),
            deadline_ms=float(options.get("deadline_ms") or 0.0),
        )

    def solve_fields(self, request: dict[str, Any]) -> dict[str, Any]:
        """The fields of a ``Solve`` request (or, with a header, a ``LoadTask``)."""
        given = request.get("required_wrench")
        return {
            "load": self.load(request["load"]),
            "gravity": self.vector3(request.get("gravity", GRAVITY)),
            "task_wrench": self.wrench(request.get("task_wrench")),
            "required_wrench": [] if given is None else [self.wrench(given)],
            "arms": [self.arm(arm) for arm in request["arms"]],
            "internal_wrench": np.array(request.get("internal_wrench") or [], dtype=np.float64),
            "options": self.options(request.get("options", {})),
        }

    def header(self, sec: int, nanosec: int, frame_id: str = "task") -> Any:
        return self.Header(stamp=self.Time(sec=sec, nanosec=nanosec), frame_id=frame_id)


def _optional(value: float | None) -> np.ndarray:
    return np.zeros(0) if value is None else np.array([float(value)])


def _vector(value: Any) -> list[float]:
    return [value.x, value.y, value.z]


def wrench_of(value: Any) -> dict[str, list[float]]:
    """A ``geometry_msgs/Wrench`` as ``{"force", "torque"}``."""
    return {"force": _vector(value.force), "torque": _vector(value.torque)}


def solve_answer(response: Any) -> dict[str, Any]:
    """The JSON-comparable part of a ``Solve`` response or ``WrenchCommands`` message."""
    return {
        "status": response.status,
        "method": response.method,
        "arms": [
            {
                "name": arm.name,
                **wrench_of(arm.wrench),
                "joint_torques": arm.joint_torques.tolist(),
                "effort_ratio": None if math.isnan(arm.effort_ratio) else arm.effort_ratio,
            }
            for arm in response.arms
        ],
        "required_wrench": wrench_of(response.required_wrench),
        "cost": None if math.isnan(response.cost) else response.cost,
        "residual": None if math.isnan(response.residual) else response.residual,
        "warnings": list(response.warnings),
    }


def expected_answer(reply: dict[str, Any]) -> dict[str, Any]:
    """The same part of a JSON solve reply."""
    return {
        "status": reply["status"],
        "method": reply["method"],
        "arms": [
            {
                "name": arm["name"],
                "force": arm["force"],
                "torque": arm["torque"],
                "joint_torques": arm.get("joint_torques", []),
                "effort_ratio": arm.get("effort_ratio"),
            }
            for arm in reply["arms"]
        ],
        "required_wrench": reply["required_wrench"],
        "cost": reply["cost"],
        "residual": reply["residual"],
        "warnings": [f"{w['code']}: {w['message']}" for w in reply["warnings"]],
    }
