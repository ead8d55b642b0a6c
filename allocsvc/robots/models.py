"""Robot models: the named registry (example-robot-data's URDFs) and URDF text from a request.

A model is Pinocchio's kinematic and dynamic tree only — no geometry: the URDF's meshes are
never opened. Named models come from the ``example-robot-data`` package installed beside
allocsvc; a request's ``urdf`` text is parsed from the string itself (`pin.buildModelFromXML`,
which reads no file), capped in size and kept in a bounded cache keyed by the text's SHA-256,
so a control loop that sends the same URDF every tick parses it once.
"""

from __future__ import annotations

import hashlib
import importlib.metadata
import math
import re
import threading
from collections import OrderedDict
from dataclasses import dataclass, field
from pathlib import Path
from xml.etree import ElementTree

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from ..errors import InvalidRequest, TooLarge
from .tree import KinematicTree, kinematic_tree, unsupported_joint

Array = NDArray[np.float64]

MAX_URDF_BYTES = 1 << 20
"""Largest URDF text a request may carry [bytes] (the registry's largest arm is ≈ 15 kB)."""

MAX_ROBOT_JOINTS = 128
"""Most velocity coordinates (nv) a request's robot may have. A URDF within `MAX_URDF_BYTES`
can hold thousands of joints, and making Pinocchio's data for a model costs about nv³ (seconds
at a few hundred joints, all memory at a few thousand); the largest model in
example-robot-data (TIAGo dual) has nv = 101."""

MAX_URDF_ELEMENTS = 1024
"""Most ``<link`` and ``<joint`` tags a URDF text may hold, counted before it is parsed: the
parse grows faster than linearly with them (seconds for a few thousand)."""

URDF_CACHE_CAPACITY = 32
"""Parsed URDF texts kept (least recently used out first)."""


@dataclass(frozen=True)
class RegistryEntry:
    """Where a named model's URDF lives in example-robot-data, and the frame a hand holds."""

    urdf: str
    default_frame: str


REGISTRY: dict[str, RegistryEntry] = {
    "ur3": RegistryEntry("ur_description/urdf/ur3_robot.urdf", "tool0"),
    "ur5": RegistryEntry("ur_description/urdf/ur5_robot.urdf", "tool0"),
    "ur10": RegistryEntry("ur_description/urdf/ur10_robot.urdf", "tool0"),
    "panda": RegistryEntry("panda_description/urdf/panda.urdf", "panda_hand_tcp"),
    "kinova": RegistryEntry("kinova_description/robots/kinova.urdf", "j2s6s200_end_effector"),
}
"""The named models. example-robot-data 6.0.0 ships no KUKA iiwa, so there is none here."""


@dataclass(frozen=True, eq=False)
class RobotModel:
    """One robot's kinematic and dynamic model, with the limits its URDF states.

    Attributes
    ----------
    name
        The registry name, or ``urdf:<first 12 hex digits of the text's SHA-256>``.
    model
        Pinocchio's model (shared: never mutate it; the robot kernel computes from its packed
        `tree`, and a caller that needs Pinocchio's own algorithms copies it first).
    default_frame
        The frame a hand holds when a request names none (None for URDF text: then the request
        must name one).
    joint_names
        One name per velocity coordinate (nv), in the model's order: a joint with several
        velocity coordinates repeats its name with ``.0``, ``.1``… suffixes.
    effort_limit
        |τ_j| bound per velocity coordinate [N m or N]; +inf where the URDF states none (≤ 0).
    velocity_limit
        |dq_j| bound per velocity coordinate [rad/s or m/s]; +inf where none.
    position_lower, position_upper
        Bounds on the configuration of one-coordinate joints (nq entries, ±inf where none or
        where the joint is unbounded, such as a continuous joint in cos/sin form) [rad or m].
    key
        Identifies the model in caches (the registry name or the text's full hash).
    """

    name: str
    model: pin.Model
    default_frame: str | None
    joint_names: tuple[str, ...]
    effort_limit: Array
    velocity_limit: Array
    position_lower: Array
    position_upper: Array
    key: str
    _frame_ids: dict[str, int] = field(default_factory=dict, repr=False)
    _frame_joints: dict[int, tuple[int, Array]] = field(default_factory=dict, repr=False)
    _kernel_frames: dict[int, tuple[NDArray[np.int64], Array, int, Array]] = field(
        default_factory=dict, repr=False
    )
    nq: int = field(init=False)
    """Size of a configuration q (read once from the model: every request asks)."""
    nv: int = field(init=False)
    """Size of a velocity dq (and of τ)."""
    has_effort_limit: bool = field(init=False)
    """True if some joint has a finite effort limit (read once: every arm asks)."""
    tree: KinematicTree = field(init=False, repr=False)
    """The model packed for the robot kernel (`allocsvc.robots.tree`)."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "nq", int(self.model.nq))
        object.__setattr__(self, "nv", int(self.model.nv))
        object.__setattr__(self, "has_effort_limit", bool(np.isfinite(self.effort_limit).any()))
        object.__setattr__(self, "tree", kinematic_tree(self.model))

    def frame_id(self, frame: str) -> int:
        """Pinocchio's index of `frame`.

        Raises
        ------
        InvalidRequest
            The model has no such frame (path ``/frame``).
        """
        index = self._frame_ids.get(frame)
        if index is None:
            if not self.model.existFrame(frame):
                raise InvalidRequest(f"model {self.name!r} has no frame {quoted(frame)}", "/frame")
            index = int(self.model.getFrameId(frame))
            self._frame_ids[frame] = index
        return index

    def joint_of_frame(self, frame_id: int) -> int:
        """Pinocchio's index of the joint that carries frame `frame_id` (kept per frame)."""
        return self.held_frame(frame_id)[0]

    def held_frame(self, frame_id: int) -> tuple[int, Array]:
        """(the joint that carries frame `frame_id`, the frame's placement in that joint as
        the robot kernel's pose row: R row-major, then p), kept per frame."""
        held = self._frame_joints.get(frame_id)
        if held is None:
            frame = self.model.frames[frame_id]
            placement = np.concatenate(
                (frame.placement.rotation.reshape(-1), frame.placement.translation)
            )
            placement.setflags(write=False)
            held = (int(frame.parentJoint), placement)
            self._frame_joints[frame_id] = held
        return held

    def kernel_frame(self, frame_id: int) -> tuple[NDArray[np.int64], Array, int, Array]:
        """The robot kernel's first arguments for an arm holding frame `frame_id`: the tree's
        joints and bodies, then `held_frame` (kept per frame: a request's arms ask for them
        every time)."""
        found = self._kernel_frames.get(frame_id)
        if found is None:
            found = (self.tree.joints, self.tree.bodies, *self.held_frame(frame_id))
            self._kernel_frames[frame_id] = found
        return found

    def describe(self) -> dict[str, object]:
        """What ``info`` lists of this model (limits ±inf as null)."""
        return {
            "name": self.name,
            "nq": self.nq,
            "nv": self.nv,
            "joint_names": list(self.joint_names),
            "default_frame": self.default_frame,
            "effort_limit": [_finite_or_none(v) for v in self.effort_limit],
            "velocity_limit": [_finite_or_none(v) for v in self.velocity_limit],
        }


QUOTED_NAME_CHARS = 80
"""Longest request-given name an error message repeats (a longer one is cut, with "…")."""


def quoted(name: str) -> str:
    """`name` quoted for an error message, cut to `QUOTED_NAME_CHARS`: a request's names are
    only bounded by the payload cap, and an error need not echo megabytes."""
    if len(name) <= QUOTED_NAME_CHARS:
        return repr(name)
    return repr(name[: QUOTED_NAME_CHARS - 1]) + "…"


def _finite_or_none(value: float) -> float | None:
    return float(value) if math.isfinite(value) else None


def _limits(values: Array, size: int) -> Array:
    """A URDF limit vector with +inf where it states none (Pinocchio reads none as 0 or huge)."""
    array = np.array(values, dtype=float).reshape(size)
    unbounded = ~np.isfinite(array) | (array <= 0.0) | (array >= 1e300)
    array[unbounded] = math.inf
    return array


def robot_model(model: pin.Model, name: str, default_frame: str | None, key: str) -> RobotModel:
    """Wrap a Pinocchio model: joint names per velocity coordinate and the URDF's limits."""
    joint_names: list[str] = []
    lower = np.full(model.nq, -math.inf)
    upper = np.full(model.nq, math.inf)
    for joint_id in range(1, model.njoints):
        joint = model.joints[joint_id]
        joint_name = str(model.names[joint_id])
        if joint.nv == 1:
            joint_names.append(joint_name)
        else:
            joint_names.extend(f"{joint_name}.{k}" for k in range(joint.nv))
        if joint.nq == joint.nv == 1:  # cos/sin joints and free flyers have no scalar range
            lower[joint.idx_q] = model.lowerPositionLimit[joint.idx_q]
            upper[joint.idx_q] = model.upperPositionLimit[joint.idx_q]
    lower[~np.isfinite(lower) | (lower <= -1e300)] = -math.inf
    upper[~np.isfinite(upper) | (upper >= 1e300)] = math.inf
    return RobotModel(
        name=name,
        model=model,
        default_frame=default_frame,
        joint_names=tuple(joint_names),
        effort_limit=_limits(model.effortLimit, model.nv),
        velocity_limit=_limits(model.velocityLimit, model.nv),
        position_lower=lower,
        position_upper=upper,
        key=key,
    )


def robots_directory() -> Path:
    """example-robot-data's ``robots`` folder in the installed package."""
    distribution = importlib.metadata.distribution("example-robot-data")
    return Path(str(distribution.locate_file("cmeel.prefix/share/example-robot-data/robots")))


_LOCK = threading.Lock()
_NAMED: dict[str, RobotModel] = {}
_URDF_CACHE: OrderedDict[str, RobotModel] = OrderedDict()
_URDF_BY_TEXT: dict[str, RobotModel] = {}
"""The models of the texts `urdf_model` parsed or found lately, by the text itself."""


def named_model(name: str) -> RobotModel:
    """The registry's model `name`, loaded once per process.

    Raises
    ------
    InvalidRequest
        No model of that name (path ``/model``), or example-robot-data is not installed.
    """
    cached = _NAMED.get(name)
    if cached is not None:
        return cached
    entry = REGISTRY.get(name)
    if entry is None:
        raise InvalidRequest(
            f"unknown robot model {quoted(name)}; known: {', '.join(sorted(REGISTRY))}", "/model"
        )
    try:
        path = robots_directory() / entry.urdf
    except importlib.metadata.PackageNotFoundError:
        raise InvalidRequest(
            "named robot models need the example-robot-data package", "/model"
        ) from None
    # Read the text and parse it from the string: the same route as a request's URDF.
    model = _parse(path.read_text(encoding="utf-8"), "/model")
    robot = robot_model(model, name, entry.default_frame, key=name)
    with _LOCK:
        return _NAMED.setdefault(name, robot)


def loaded_model(name: str) -> RobotModel | None:
    """The registry's model `name` if this process has loaded it already, else None (a lookup
    that reads no file and raises nothing: `named_model` loads and reports)."""
    return _NAMED.get(name)


def urdf_model(text: str) -> RobotModel:
    """The model of URDF `text` (kinematics and dynamics), cached by the text's SHA-256.

    Raises
    ------
    TooLarge
        The text exceeds `MAX_URDF_BYTES` or `MAX_URDF_ELEMENTS`, or the model has more than
        `MAX_ROBOT_JOINTS` velocity coordinates (path ``/urdf``).
    InvalidRequest
        The text does not parse as a URDF (path ``/urdf``).
    """
    data = text.encode("utf-8")
    if len(data) > MAX_URDF_BYTES:
        raise TooLarge(f"urdf of {len(data)} bytes exceeds the cap of {MAX_URDF_BYTES}", "/urdf")
    elements = text.count("<link") + text.count("<joint")
    if elements > MAX_URDF_ELEMENTS:
        raise TooLarge(
            f"urdf with {elements} link and joint tags exceeds the cap of {MAX_URDF_ELEMENTS}",
            "/urdf",
        )
    digest = hashlib.sha256(data).hexdigest()
    with _LOCK:
        cached = _URDF_CACHE.get(digest)
        if cached is not None:
            _URDF_CACHE.move_to_end(digest)
            _keep_text(text, cached)
            return cached
    model = _parse(text, "/urdf")
    if model.nv > MAX_ROBOT_JOINTS:
        raise TooLarge(
            f"urdf with {model.nv} joint coordinates exceeds the cap of {MAX_ROBOT_JOINTS}",
            "/urdf",
        )
    robot = robot_model(model, f"urdf:{digest[:12]}", None, key=digest)
    with _LOCK:
        _URDF_CACHE[digest] = robot
        while len(_URDF_CACHE) > URDF_CACHE_CAPACITY:
            _URDF_CACHE.popitem(last=False)
        _keep_text(text, robot)
    return robot


def parsed_urdf_model(text: object) -> RobotModel | None:
    """The model of URDF `text` if `urdf_model` has parsed that very text lately, else None (a
    lookup by the text itself: no encoding, no SHA-256, nothing raised; `urdf_model` parses,
    checks and reports)."""
    return _URDF_BY_TEXT.get(text) if isinstance(text, str) else None


def _keep_text(text: str, robot: RobotModel) -> None:
    """Remember `robot` under its text for `parsed_urdf_model` (called holding `_LOCK`; bounded
    as the digest cache, the oldest text out first)."""
    _URDF_BY_TEXT[text] = robot
    while len(_URDF_BY_TEXT) > URDF_CACHE_CAPACITY:
        del _URDF_BY_TEXT[next(iter(_URDF_BY_TEXT))]


def _parse(text: str, path: str) -> pin.Model:
    """Pinocchio's model of URDF text (no file, no mesh is opened); a fixed base."""
    try:
        model = pin.buildModelFromXML(text)
    except (RuntimeError, ValueError) as error:
        first_line = str(error).strip().splitlines()[0] if str(error).strip() else "no detail"
        raise InvalidRequest(f"urdf does not parse: {first_line}", path) from None
    if model.nv == 0:
        raise InvalidRequest("urdf has no movable joint", path)
    unsupported = unsupported_joint(model)
    if unsupported is not None:
        raise InvalidRequest(
            f"urdf joint {quoted(unsupported[0])} ({unsupported[1]}) is not supported: an "
            "arm's joints must be revolute, continuous or prismatic",
            path,
        )
    _check_inertials(text, path)
    for joint_id, inertia in enumerate(model.inertias):
        if not (inertia.mass >= 0.0 and np.isfinite(inertia.inertia).all()):
            raise InvalidRequest(
                f"urdf: the body of joint {model.names[joint_id]!r} has a negative or "
                "non-finite mass or inertia",
                path,
            )
    return model


URDF_NUMBER = re.compile(r"[+-]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d+)?")
"""A decimal number as urdfdom reads one (no ``nan``, ``inf`` or digit separators, which
Python's float would take). No run of digits matches two ways (digits, an optional point and
more digits could split one anywhere), so a long word that fails is refused in one pass, not
after trying every split."""

INERTIA_ATTRIBUTES = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")


def _check_inertials(text: str, path: str) -> None:
    """Refuse a link's ``<inertial>`` that does not parse: urdfdom reports it on stderr and
    drops the link's mass and inertia, and the robot would then weigh less than it does.

    Raises
    ------
    InvalidRequest
        Naming the link and the element or attribute (path `path`).
    """
    try:
        root = ElementTree.fromstring(text)
    except ElementTree.ParseError as error:
        raise InvalidRequest(f"urdf does not parse: {error}", path) from None
    for link in root.iter("link"):
        for inertial in link.iter("inertial"):
            where = f"urdf link {quoted(link.get('name', ''))}: inertial"
            mass = inertial.find("mass")
            inertia = inertial.find("inertia")
            if mass is None or inertia is None:
                missing = "mass" if mass is None else "inertia"
                raise InvalidRequest(f"{where} has no <{missing}> element", path)
            _finite_numbers(mass.get("value"), 1, f"{where}/mass/@value", path)
            for attribute in INERTIA_ATTRIBUTES:
                _finite_numbers(inertia.get(attribute), 1, f"{where}/inertia/@{attribute}", path)
            origin = inertial.find("origin")
            if origin is not None:
                for attribute in ("xyz", "rpy"):
                    if origin.get(attribute) is not None:
                        _finite_numbers(
                            origin.get(attribute), 3, f"{where}/origin/@{attribute}", path
                        )


def _finite_numbers(value: str | None, count: int, field_name: str, path: str) -> None:
    """`value` is `count` finite numbers separated by blanks, or InvalidRequest naming
    `field_name`."""
    if value is None:
        raise InvalidRequest(f"{field_name} is missing", path)
    words = value.split()
    if len(words) != count or not all(
        URDF_NUMBER.fullmatch(word) and math.isfinite(float(word)) for word in words
    ):
        unit = "a finite number" if count == 1 else f"{count} finite numbers"
        raise InvalidRequest(f"{field_name} must be {unit}, not {quoted(value)}", path)


def registry_models() -> list[RobotModel]:
    """Every model of the registry that loads (all of them when example-robot-data is
    installed), in name order."""
    models = []
    for name in sorted(REGISTRY):
        try:
            models.append(named_model(name))
        except InvalidRequest:
            continue
    return models
