"""ROS messages ↔ the JSON contract: every ROS request becomes the JSON request it stands for,
and the JSON reply fills the ROS response.

Nothing is solved here: the service answers the JSON request by the path every JSON request
takes, and the numbers are carried over unchanged (JSON's shortest round-trip form of a double
parses back to the same double), so a ROS reply holds the JSON reply's numbers to the last bit.

Where ROS and JSON differ, the mapping is:

- ROS fields are never absent: an empty bounded array (``T[<=1]``) is an omitted member; an
  empty string is the member's default; `SolveOptions` fields at zero are the defaults.
- ``geometry_msgs/Inertia`` carries mass, CoM and the six inertia entries; ``cost`` has 0, 1, 6
  or 36 numbers for identity, weight, diagonal and matrix.
- component bounds are 3 numbers and effort limits nv numbers, an infinity for "unbounded"
  (JSON's null); a NaN in an array is refused (JSON has none), and so is any other non-finite
  number (by the schema: it arrives as null).
- a reply's null (no cost when infeasible) is NaN; warnings are ``"code: message"`` strings.
- an error is ``error_code`` (the contract's code) and ``error_message`` (its message and the
  ROS field to blame).
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from ..errors import InvalidRequest

Message = Any
"""A rosbags message instance (a dataclass made from the definitions)."""

COST_FORMS = {1: "weight", 6: "diagonal", 36: "matrix"}
"""Length of an arm's ``cost`` → the JSON cost form (0: omitted, the identity)."""

CROSS_CHECK_CHOICES = {0: None, 1: True, 2: False}
"""`SolveOptions.cross_check` → ``options.cross_check``."""

_OPTIONAL_MEMBERS = ("limits", "friction", "robot")
"""JSON members that are ``T[<=1]`` arrays on the ROS side (a ``[0]`` in the ROS field path)."""

_JSON_TO_ROS_PREFIXES = (
    ("/load/mass", "/load/inertia/m"),
    ("/load/inertia", "/load/inertia/ixx..izz"),
    ("/load/com", "/load/inertia/com"),
    ("/required_wrench", "/required_wrench/0"),
)
"""Request members whose ROS field has another name (the first that matches applies)."""


def ros_field(path: str) -> str:
    """The ROS field a JSON Pointer of the translated request points at:
    ``/arms/1/limits/force_max/2`` → ``arms[1].limits[0].force_max[2]``."""
    for json_prefix, ros_prefix in _JSON_TO_ROS_PREFIXES:
        if path == json_prefix or path.startswith(json_prefix + "/"):
            path = ros_prefix + path[len(json_prefix) :]
            break
    path = re.sub(r"/patch/half_(length|width)", r"/patch_half_\1", path)
    for member in _OPTIONAL_MEMBERS:
        path = re.sub(rf"/{member}(?=/|$)", f"/{member}/0", path)
    text = re.sub(r"/(\d+)", r"[\1]", path)
    return text.replace("/", ".").lstrip(".") or "(the request)"


def _vector3(value: Message) -> list[float]:
    return [value.x, value.y, value.z]


def _pose(pose: Message) -> dict[str, list[float]]:
    q = pose.orientation
    return {"position": _vector3(pose.position), "orientation": [q.x, q.y, q.z, q.w]}


def _wrench(wrench: Message) -> dict[str, list[float]]:
    return {"force": _vector3(wrench.force), "torque": _vector3(wrench.torque)}


def _floats(values: Any, path: str) -> list[float]:
    """A float array (numpy, as rosbags decodes it) as JSON numbers; NaN refused. An infinity
    becomes JSON's null (orjson): "unbounded" where the contract allows null, refused by the
    schema elsewhere."""
    listed: list[float] = values.tolist() if isinstance(values, np.ndarray) else list(values)
    if listed and math.isnan(sum(listed)):  # one C call; inf - inf also lands here: look
        for index, value in enumerate(listed):
            if math.isnan(value):
                raise InvalidRequest("NaN is not a number the contract accepts", f"{path}/{index}")
    return listed


def _optional(values: Any, path: str) -> float:
    """The one number of a ``float64[<=1]`` that is not empty."""
    return _floats(values, path)[0]


def _bound3(values: Any, path: str) -> list[float | None]:
    """Component bounds: an infinite entry is unbounded (JSON null)."""
    return [None if v in (math.inf, -math.inf) else v for v in _floats(values, path)]


def _load(load: Message, dynamics: bool) -> dict[str, Any]:
    inertia = load.inertia
    out: dict[str, Any] = {"com": _vector3(inertia.com), "pose": _pose(load.pose)}
    if dynamics:
        out["mass"] = inertia.m
        out["inertia"] = [
            [inertia.ixx, inertia.ixy, inertia.ixz],
            [inertia.ixy, inertia.iyy, inertia.iyz],
            [inertia.ixz, inertia.iyz, inertia.izz],
        ]
        out["twist"] = {
            "linear": _vector3(load.twist.linear),
            "angular": _vector3(load.twist.angular),
        }
        out["acceleration"] = {
            "linear": _vector3(load.acceleration.linear),
            "angular": _vector3(load.acceleration.angular),
        }
    return out


def _cost(values: Any, path: str) -> dict[str, Any] | None:
    count = len(values)
    if count == 0:
        return None
    form = COST_FORMS.get(count)
    if form is None:
        raise InvalidRequest(
            f"cost has {count} numbers: 0 (identity), 1 (weight), 6 (diagonal) or 36 (matrix)",
            path,
        )
    flat = _floats(values, path)
    if form == "weight":
        return {"weight": flat[0]}
    if form == "diagonal":
        return {"diagonal": flat}
    return {"matrix": [flat[row * 6 : row * 6 + 6] for row in range(6)]}


def _friction(friction: Message, path: str) -> dict[str, Any]:
    out: dict[str, Any] = {"mu": friction.mu, "normal_min": friction.normal_min}
    if len(friction.normal_max):
        out["normal_max"] = _optional(friction.normal_max, f"{path}/normal_max")
    if friction.model:
        out["model"] = friction.model
    if friction.facets:
        out["facets"] = int(friction.facets)
    if len(friction.torsion_mu):
        out["torsion_mu"] = _optional(friction.torsion_mu, f"{path}/torsion_mu")
    if friction.model == "surface":
        out["patch"] = {
            "half_length": friction.patch_half_length,
            "half_width": friction.patch_half_width,
        }
    elif friction.patch_half_length or friction.patch_half_width:
        raise InvalidRequest("a patch is given only with model surface", f"{path}/patch")
    return out


def _limits(limits: Message, path: str) -> dict[str, Any]:
    out: dict[str, Any] = {}
    if limits.frame:
        out["frame"] = limits.frame
    for name in ("force_min", "force_max", "torque_min", "torque_max"):
        values = getattr(limits, name)
        if len(values):
            out[name] = _bound3(values, f"{path}/{name}")
    for name in ("force_norm_max", "torque_norm_max"):
        values = getattr(limits, name)
        if len(values):
            out[name] = _optional(values, f"{path}/{name}")
    if len(limits.friction):
        out["friction"] = _friction(limits.friction[0], f"{path}/friction")
    return out


def _robot(robot: Message, path: str) -> dict[str, Any]:
    out: dict[str, Any] = {}
    if robot.model:
        out["model"] = robot.model
    if robot.urdf:
        out["urdf"] = robot.urdf
    if robot.frame:
        out["frame"] = robot.frame
    out["frame_in_grapple"] = _pose(robot.frame_in_grapple)
    out["base"] = _pose(robot.base)
    out["q"] = _floats(robot.q, f"{path}/q")
    for name in ("dq", "ddq", "effort_limit"):  # effort_limit: +inf (null) is no limit
        values = getattr(robot, name)
        if len(values):
            out[name] = _floats(values, f"{path}/{name}")
    out["enforce_effort_limit"] = bool(robot.enforce_effort_limit)
    return out


def _arm(arm: Message, path: str, with_limits: bool) -> dict[str, Any]:
    out: dict[str, Any] = {"name": arm.name, "grapple": _pose(arm.grapple)}
    cost = _cost(arm.cost, f"{path}/cost")
    if cost is not None:
        out["cost"] = cost
    if arm.cost_frame:
        out["cost_frame"] = arm.cost_frame
    for member in ("limits", "robot"):
        given = getattr(arm, member)
        if not len(given):
            continue
        if not with_limits:
            raise InvalidRequest(f"decompose reads no {member}: leave it empty", f"{path}/{member}")
        if member == "limits":
            out["limits"] = _limits(given[0], f"{path}/limits")
        else:
            out["robot"] = _robot(given[0], f"{path}/robot")
    return out


def _options(options: Message) -> dict[str, Any]:
    out: dict[str, Any] = {}
    if options.method:
        out["method"] = options.method
    if options.solver:
        out["solver"] = options.solver
    if options.cross_check_solver:
        out["cross_check_solver"] = options.cross_check_solver
    if options.cross_check not in CROSS_CHECK_CHOICES:
        raise InvalidRequest(
            f"cross_check {options.cross_check} is none of 0 (default), 1 (on), 2 (off)",
            "/options/cross_check",
        )
    if CROSS_CHECK_CHOICES[options.cross_check] is not None:
        out["cross_check"] = CROSS_CHECK_CHOICES[options.cross_check]
    if options.strict:
        out["strict"] = True
    if options.return_distribution:
        out["return_distribution"] = True
    if options.on_infeasible:
        out["on_infeasible"] = options.on_infeasible
    if options.deadline_ms:
        out["deadline_ms"] = options.deadline_ms
    return out


def solve_request(message: Message, request_id: str | None) -> dict[str, Any]:
    """The JSON solve request of a ``Solve`` request or a ``LoadTask`` message.

    Raises
    ------
    InvalidRequest
        For what JSON cannot say (a NaN bound, a cost of another length), with the JSON
        Pointer of the field (`ros_field` names the ROS one).
    """
    given_h = len(message.required_wrench) > 0
    request: dict[str, Any] = {}
    if request_id:
        request["id"] = request_id
    request["load"] = _load(message.load, dynamics=not given_h)
    if given_h:
        request["required_wrench"] = _wrench(message.required_wrench[0])
    else:
        request["gravity"] = _vector3(message.gravity)
        request["task_wrench"] = _wrench(message.task_wrench)
    request["arms"] = [
        _arm(arm, f"/arms/{index}", with_limits=True) for index, arm in enumerate(message.arms)
    ]
    if len(message.internal_wrench):
        request["internal_wrench"] = _floats(message.internal_wrench, "/internal_wrench")
    options = _options(message.options)
    if options:
        request["options"] = options
    return request


def _named_wrenches(wrenches: Sequence[Message]) -> list[dict[str, Any]]:
    return [{"name": w.name, **_wrench(w.wrench)} for w in wrenches]


def decompose_request(message: Message) -> dict[str, Any]:
    """The JSON decompose request of a ``Decompose`` request (raises as `solve_request`)."""
    request: dict[str, Any] = {}
    if message.id:
        request["id"] = message.id
    request["load"] = _load(message.load, dynamics=False)
    request["arms"] = [
        _arm(arm, f"/arms/{index}", with_limits=False) for index, arm in enumerate(message.arms)
    ]
    request["measured"] = _named_wrenches(message.measured)
    if len(message.nominal):
        request["nominal"] = _named_wrenches(message.nominal)
    if message.split:
        request["split"] = message.split
    return request


NO_NUMBERS = np.zeros(0, dtype=np.float64)
NO_NUMBERS.setflags(write=False)
"""The empty float array of every reply field without numbers (one object, never written)."""


class ReplyBuilder:
    """Builds response messages from JSON replies with the classes of one type store.

    Parameters
    ----------
    message_class
        Type name → message class (`allocsvc.ros.interfaces.Interfaces.message_class`).
    """

    def __init__(self, message_class: Callable[[str], Any]) -> None:
        self._vector3 = message_class("geometry_msgs/msg/Vector3")
        self._wrench = message_class("geometry_msgs/msg/Wrench")
        self._arm_wrench = message_class("allocsvc_interfaces/msg/ArmWrench")
        self._arm_split = message_class("allocsvc_interfaces/msg/ArmSplit")
        self._cross_check = message_class("allocsvc_interfaces/msg/CrossCheck")

    def wrench(self, value: dict[str, Sequence[float]] | None) -> Message:
        """A ``geometry_msgs/Wrench`` of a JSON wrench (zero for None)."""
        force, torque = (value["force"], value["torque"]) if value else ((0.0,) * 3, (0.0,) * 3)
        return self._wrench(self._vector3(*force), self._vector3(*torque))

    def solve_fields(self, reply: dict[str, Any]) -> dict[str, Any]:
        """The fields a solve reply fills (of ``Solve`` responses and ``WrenchCommands``)."""
        active = {a["name"]: a["limits"] for a in reply.get("active_limits", ())}
        arms = [
            self._arm_wrench(
                name=arm["name"],
                wrench=self.wrench(arm),
                active_limits=list(active.get(arm["name"], ())),
                joint_torques=_array(arm.get("joint_torques")),
                effort_ratio=_number(arm.get("effort_ratio")),
            )
            for arm in reply["arms"]
        ]
        return {
            "status": reply["status"],
            "method": reply["method"],
            "arms": arms,
            "required_wrench": self.wrench(reply["required_wrench"]),
            "cost": _number(reply.get("cost")),
            "residual": _number(reply.get("residual")),
            "warnings": [f"{w['code']}: {w['message']}" for w in reply.get("warnings", ())],
            "error_code": "",
            "error_message": "",
        }

    def solve_extras(self, reply: dict[str, Any]) -> dict[str, Any]:
        """The fields only a ``Solve`` response has (cross-check, unallocated wrench, D)."""
        check = reply.get("cross_check")
        unallocated = reply.get("unallocated_wrench")
        distribution = reply.get("distribution")
        return {
            "cross_check": []
            if check is None
            else [
                self._cross_check(
                    solver=check["solver"],
                    max_abs_diff=_number(check.get("max_abs_diff")),
                    tolerance=_number(check.get("tolerance")),
                    agrees=bool(check["agrees"]),
                )
            ],
            "unallocated_wrench": [] if unallocated is None else [self.wrench(unallocated)],
            "distribution": _array(
                None if distribution is None else [x for row in distribution for x in row]
            ),
        }

    def empty_solve_fields(self, error: dict[str, Any]) -> dict[str, Any]:
        """The fields of a solve answer that carries only `error` (``{"code", "message",
        "path"?}``)."""
        return {
            "status": "",
            "method": "",
            "arms": [],
            "required_wrench": self.wrench(None),
            "cost": math.nan,
            "residual": math.nan,
            "warnings": [],
            **error_fields(error),
        }

    @staticmethod
    def empty_solve_extras() -> dict[str, Any]:
        """`solve_extras` of an answer without a reply."""
        return {
            "cross_check": [],
            "unallocated_wrench": [],
            "distribution": NO_NUMBERS,
        }

    def decompose_fields(
        self, reply: dict[str, Any] | None, error: dict[str, Any] | None
    ) -> dict[str, Any]:
        """The fields of a ``Decompose`` response, from its reply or its error."""
        if reply is None:
            return {
                "split": "",
                "arms": [],
                "net_wrench": self.wrench(None),
                "counteractive_norm": math.nan,
                "warnings": [],
                **error_fields(error or {}),
            }
        return {
            "split": reply["split"],
            "arms": [
                self._arm_split(
                    name=arm["name"],
                    coactive=self.wrench(arm["coactive"]),
                    counteractive=self.wrench(arm["counteractive"]),
                )
                for arm in reply["arms"]
            ],
            "net_wrench": self.wrench(reply["net_wrench"]),
            "counteractive_norm": float(reply["counteractive_norm"]),
            "warnings": [f"{w['code']}: {w['message']}" for w in reply.get("warnings", ())],
            "error_code": "",
            "error_message": "",
        }


def _array(values: list[float] | None) -> Any:
    return NO_NUMBERS if not values else np.array(values, dtype=np.float64)


def _number(value: float | None) -> float:
    return math.nan if value is None else float(value)


def error_fields(error: dict[str, Any]) -> dict[str, str]:
    """``error_code`` and ``error_message`` of a wire error (``{"code", "message", "path"?}``);
    the message names the ROS field to blame."""
    message = str(error.get("message", ""))
    path = error.get("path")
    if path is not None:
        message = f"{message} (field {ros_field(str(path))})"
    return {"error_code": str(error.get("code", "internal")), "error_message": message}
