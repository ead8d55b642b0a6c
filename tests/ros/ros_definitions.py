"""Message definitions on disk for zenoh-ros2-sdk, which reads them from a local directory.

The package's own ``.msg``/``.srv`` files are copied; the standard ones they reference
(geometry_msgs, std_msgs, builtin_interfaces, service_msgs) are written from the definitions
rosbags ships, so the SDK never clones anything from the network.
"""

from __future__ import annotations

import shutil
from pathlib import Path

from rosbags.typesys import Stores, get_typestore

REPO = Path(__file__).resolve().parents[2]
INTERFACES = REPO / "ros" / "allocsvc_interfaces"

STANDARD_TYPES = (
    "builtin_interfaces/msg/Time",
    "std_msgs/msg/Header",
    "geometry_msgs/msg/Vector3",
    "geometry_msgs/msg/Point",
    "geometry_msgs/msg/Quaternion",
    "geometry_msgs/msg/Pose",
    "geometry_msgs/msg/Twist",
    "geometry_msgs/msg/Accel",
    "geometry_msgs/msg/Wrench",
    "geometry_msgs/msg/Inertia",
    "service_msgs/msg/ServiceEventInfo",
)


def _type_text(kind: int, detail: object) -> str:
    if kind == 1:  # base
        name, bound = detail  # type: ignore[misc]
        return f"string<={bound}" if name == "string" and bound else str(name)
    if kind == 2:  # nested: pkg/msg/Name -> pkg/Name
        package, _, name = str(detail).split("/")
        return f"{package}/{name}"
    (element_kind, element), count = detail  # type: ignore[misc]
    element_text = _type_text(element_kind, element)
    if kind == 3:
        return f"{element_text}[{count}]"
    return f"{element_text}[<={count}]" if count else f"{element_text}[]"


def standard_definition(type_name: str) -> str:
    """The .msg text of a standard type, from rosbags' field table."""
    constants, fields = get_typestore(Stores.ROS2_JAZZY).fielddefs[type_name]
    lines = [f"{typ} {name}={value}" for name, typ, value in constants]
    lines += [f"{_type_text(*description)} {name}" for name, description in fields]
    return "\n".join(lines) + "\n"


def write_definitions(directory: Path) -> Path:
    """Write every definition the SDK needs under `directory` (``<pkg>/msg|srv/<Name>``)."""
    for type_name in STANDARD_TYPES:
        package, kind, name = type_name.split("/")
        path = directory / package / kind / f"{name}.msg"
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(standard_definition(type_name))
    for kind in ("msg", "srv"):
        target = directory / "allocsvc_interfaces" / kind
        shutil.copytree(INTERFACES / kind, target, dirs_exist_ok=True)
    return directory
