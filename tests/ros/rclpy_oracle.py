"""ROS 2's own code on the messages the tests send: run by the venv's Python of ``ros/build.sh``
(``ros/build.sh run python tests/ros/rclpy_oracle.py``), never by the project's.

It reads one JSON document on stdin and writes one on stdout:

- ``encode``: ``[{"type", "values"}]`` → ``encoded``: the CDR (hex, encapsulation header
  included) that ``rclpy.serialization.serialize_message`` writes for a message of the colcon
  build's generated class with these values;
- ``decode``: ``[{"type", "payload"}]`` → ``decoded``: the values
  ``rclpy.serialization.deserialize_message`` reads from each payload;
- ``yaml``: ``{"type", "text"}`` → ``from_yaml``: the CDR of a request whose fields are set from
  the YAML text, as ``ros2 service call`` sets them (rosidl_runtime_py's ``set_message_fields``
  has no wheel; `set_fields` does what it does for the types this package uses);
- ``node``: Python source of a module (docs/ros.md's node) → ``node_requests``: the CDR of the
  ``Solve.Request`` and ``LoadTask`` its ``task`` method builds.

Values are plain JSON: a message is an object of its fields, a sequence or array a list, a
float ``{"f": float.hex(x)}`` so that every bit (and ±inf, NaN) survives the text.
No context is initialised and no node is made: serialisation needs the RMW's type support only,
so nothing touches the network.
"""

from __future__ import annotations

import importlib
import json
import sys
from typing import Any

import yaml
from rclpy.serialization import deserialize_message, serialize_message
from rosidl_parser.definition import AbstractNestedType, NamespacedType


def message_class(type_name: str) -> Any:
    """The generated class of ``pkg/msg/Name`` or ``pkg/srv/Name_Request|_Response``."""
    package, kind, stem = type_name.split("/")
    module = importlib.import_module(f"{package}.{kind}")
    if kind == "srv":
        service, part = stem.rsplit("_", 1)
        return getattr(getattr(module, service), part)
    return getattr(module, stem)


def _class_of(slot: NamespacedType) -> Any:
    *namespaces, name = slot.namespaced_name()
    return getattr(importlib.import_module(".".join(namespaces)), name)


def _value(slot: Any, value: Any) -> Any:
    if isinstance(slot, NamespacedType):
        return build(_class_of(slot), value)
    if isinstance(slot, AbstractNestedType):
        return [_value(slot.value_type, item) for item in value]
    if isinstance(value, dict):
        return float.fromhex(value["f"])
    return value


def build(cls: Any, values: dict[str, Any]) -> Any:
    """An instance of `cls` with `values` (plain JSON, as `plain` writes them)."""
    message = cls()
    slots = dict(zip(cls.get_fields_and_field_types(), cls.SLOT_TYPES, strict=True))
    for name, value in values.items():
        setattr(message, name, _value(slots[name], value))
    return message


def set_fields(message: Any, values: dict[str, Any]) -> Any:
    """`values` (parsed YAML) set on `message` as ``ros2 service call`` does: nested messages
    from mappings, sequences of messages from lists of mappings, ints where floats go."""
    slots = dict(zip(message.get_fields_and_field_types(), message.SLOT_TYPES, strict=True))
    for name, value in values.items():
        slot = slots[name]  # a KeyError names a field the type does not have
        if isinstance(slot, NamespacedType):
            set_fields(getattr(message, name), value)
        elif isinstance(slot, AbstractNestedType) and isinstance(slot.value_type, NamespacedType):
            element = _class_of(slot.value_type)
            setattr(message, name, [set_fields(element(), item) for item in value])
        elif isinstance(getattr(message, name), float) and isinstance(value, int):
            setattr(message, name, float(value))
        else:
            setattr(message, name, value)
    return message


def plain(value: Any) -> Any:
    """A message's values as plain JSON (floats as ``{"f": hex}``)."""
    if hasattr(value, "get_fields_and_field_types"):
        return {name: plain(getattr(value, name)) for name in value.get_fields_and_field_types()}
    if isinstance(value, float):
        return {"f": value.hex()}
    if isinstance(value, (str, bool, int)):
        return value
    return [plain(item.item() if hasattr(item, "item") else item) for item in value]


def node_requests(source: str) -> list[str]:
    """The requests docs/ros.md's node builds: ``task(Solve.Request())`` and
    ``task(LoadTask())`` with the stamp and frame its ``tick`` sets."""
    namespace: dict[str, Any] = {"__name__": "two_arm_lift"}
    exec(compile(source, "docs/ros.md", "exec"), namespace)  # the doc's own code
    node_class = namespace["TwoArmLift"]
    request = node_class.task(None, namespace["Solve"].Request())  # `task` reads no state
    task = node_class.task(None, namespace["LoadTask"]())
    task.header.stamp.sec, task.header.stamp.nanosec = 1, 2
    task.header.frame_id = "world"
    return [serialize_message(request).hex(), serialize_message(task).hex()]


def main() -> None:
    job = json.load(sys.stdin)
    out: dict[str, Any] = {
        "encoded": [
            serialize_message(build(message_class(item["type"]), item["values"])).hex()
            for item in job.get("encode", ())
        ],
        "decoded": [
            plain(deserialize_message(bytes.fromhex(item["payload"]), message_class(item["type"])))
            for item in job.get("decode", ())
        ],
    }
    if "yaml" in job:
        cls = message_class(job["yaml"]["type"])
        request = set_fields(cls(), yaml.safe_load(job["yaml"]["text"]))
        out["from_yaml"] = serialize_message(request).hex()
    if "node" in job:
        out["node_requests"] = node_requests(job["node"])
    json.dump(out, sys.stdout)


if __name__ == "__main__":
    main()
