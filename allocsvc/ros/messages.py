"""Messages from plain values: what ``ros2 service call`` does with its YAML, for Python code
without rclpy (the benchmarks, the tests, a script on a machine without ROS).

A message starts with every field at its default — zero, empty, false, or the default its
definition states — and the given values are set on it, nested mappings into nested messages.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

STATED_DEFAULTS: dict[tuple[str, str], Any] = {
    ("geometry_msgs/msg/Quaternion", "w"): 1.0,
    ("allocsvc_interfaces/msg/RobotModel", "enforce_effort_limit"): True,
}
"""The default values the definitions state (the identity quaternion; effort limits on); every
other field of the types allocsvc uses defaults to zero, empty or false."""

_BASE, _NAME, _ARRAY = 1, 2, 3
_NUMBERS = {"float32", "float64", "int8", "uint8", "int16", "uint16", "int32", "uint32", "int64"}


def default_message(store: Any, type_name: str) -> Any:
    """A message of `type_name` (a name in the rosbags `store`) with every field at its default."""
    fields: dict[str, Any] = {}
    for name, (kind, detail) in store.fielddefs[type_name][1]:
        stated = STATED_DEFAULTS.get((type_name, name))
        if kind == _BASE:
            primitive = detail[0]
            zero: Any = {"string": "", "bool": False}.get(primitive, 0)
            fields[name] = (
                (0.0 if primitive.startswith("float") else zero) if stated is None else (stated)
            )
        elif kind == _NAME:
            fields[name] = default_message(store, detail)
        else:
            (element_kind, element), count = detail
            numeric = element_kind == _BASE and element[0] in _NUMBERS
            size = count if kind == _ARRAY else 0
            fields[name] = np.zeros(size) if numeric else [""] * size
    return store.types[type_name](**fields)


def set_fields(store: Any, message: Any, values: Mapping[str, Any]) -> Any:
    """`message` with the fields in `values` set (nested mappings into nested messages, lists of
    mappings into sequences of messages, numbers into float arrays); returns `message`.

    Raises
    ------
    KeyError
        For a field the message does not have.
    """
    table = dict(store.fielddefs[message.__msgtype__][1])
    for name, value in values.items():
        kind, detail = table[name]
        if kind == _NAME:
            set_fields(store, getattr(message, name), value)
        elif kind != _BASE and detail[0][0] == _NAME:
            element = detail[0][1]
            built = [set_fields(store, default_message(store, element), v) for v in value]
            setattr(message, name, built)
        elif kind != _BASE and detail[0][1][0] in _NUMBERS:
            setattr(message, name, np.array(value, dtype=np.float64))
        else:
            setattr(message, name, value)
    return message


def message_from(store: Any, type_name: str, values: Mapping[str, Any]) -> Any:
    """A message of `type_name` with the fields in `values` set on its defaults."""
    return set_fields(store, default_message(store, type_name), values)
