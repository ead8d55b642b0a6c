"""RIHS01 type hashes (REP-2011): SHA-256 over the canonical JSON of a type's description.

rmw_zenoh puts the hash in every key expression and liveliness token, so a server and a client
meet only when their definitions agree field for field. The description is built here from
parsed definitions (rosbags' field tables: the package's own ``.msg``/``.srv`` text and the
standard definitions rosbags ships), never fetched: no network at run time.

What is hashed, as rosidl's type-description generator does: the type's name and fields (name,
type id, array capacity, string capacity, nested type name), every type it references, directly
or not, sorted by name; constants, default values and comments are not part of it. A service
``pkg/srv/Name`` is described as a type with the fields ``request_message``,
``response_message`` and ``event_message``, where ``Name_Event`` holds a
``service_msgs/msg/ServiceEventInfo info`` and at most one request and one response.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping
from typing import Any

FieldTable = Mapping[str, tuple[list[Any], list[tuple[str, Any]]]]
"""Type name → (constants, fields), the layout of rosbags' ``Typestore.fielddefs``: a field is
``(name, (node type, detail))``; node types 1 base, 2 named (nested), 3 array, 4 sequence."""

RIHS01_PREFIX = "RIHS01_"

_BASE, _NAME, _ARRAY, _SEQUENCE = 1, 2, 3, 4

PRIMITIVE_TYPE_IDS: dict[str, int] = {
    "int8": 2,
    "uint8": 3,
    "int16": 4,
    "uint16": 5,
    "int32": 6,
    "uint32": 7,
    "int64": 8,
    "uint64": 9,
    "float32": 10,
    "float64": 11,
    "float128": 12,
    "char": 3,  # a .msg ``char`` is rosidl's uint8 (checked: AddTwoInts' event has char[16])
    "wchar": 14,
    "bool": 15,
    "byte": 16,
    "octet": 16,
    "string": 17,
    "wstring": 18,
}
"""rosidl's ``FieldType`` ids of the primitive types (type_description_interfaces). ``char``
maps to UINT8 as in rosidl's .msg adapter; with CHAR (13) the published hash of
``example_interfaces/srv/AddTwoInts`` is not reproduced."""

NESTED_TYPE_ID = 1
BOUNDED_STRING_TYPE_ID = 21
ARRAY_OFFSET, BOUNDED_SEQUENCE_OFFSET, UNBOUNDED_SEQUENCE_OFFSET = 48, 96, 144
"""Added to an element's type id for ``T[N]``, ``T[<=N]`` and ``T[]``."""

EMPTY_STRUCT_FIELD = ("structure_needs_at_least_one_member", (_BASE, ("uint8", 0)))
"""The placeholder member rosidl gives a message without fields."""

SERVICE_EVENT_INFO = "service_msgs/msg/ServiceEventInfo"


def _field(name: str, description: tuple[int, Any]) -> tuple[dict[str, Any], str]:
    """One field's hashed description and the name of the type it nests ('' for none)."""
    kind, detail = description
    offset = capacity = 0
    if kind == _ARRAY:
        (kind, detail), capacity = detail
        offset = ARRAY_OFFSET
    elif kind == _SEQUENCE:
        (kind, detail), capacity = detail
        offset = BOUNDED_SEQUENCE_OFFSET if capacity else UNBOUNDED_SEQUENCE_OFFSET
    nested, string_capacity = "", 0
    if kind == _NAME:
        type_id, nested = NESTED_TYPE_ID, str(detail)
    else:
        primitive, bound = detail
        if primitive == "string" and bound:
            type_id, string_capacity = BOUNDED_STRING_TYPE_ID, int(bound)
        else:
            type_id = PRIMITIVE_TYPE_IDS[primitive]
    return {
        "name": name,
        "type": {
            "type_id": offset + type_id,
            "capacity": capacity,
            "string_capacity": string_capacity,
            "nested_type_name": nested,
        },
    }, nested


def type_description(type_name: str, fields: FieldTable) -> dict[str, Any]:
    """The hashable description of `type_name`: its own fields and every referenced type's.

    Raises
    ------
    KeyError
        If `type_name` or a type it references is not in `fields`.
    """
    described: dict[str, dict[str, Any]] = {}
    pending = [type_name]
    while pending:
        name = pending.pop()
        if name in described:
            continue
        members = fields[name][1] or [EMPTY_STRUCT_FIELD]
        entries = []
        for member, description in members:
            entry, nested = _field(member, description)
            entries.append(entry)
            if nested:
                pending.append(nested)
        described[name] = {"type_name": name, "fields": entries}
    return {
        "type_description": described[type_name],
        "referenced_type_descriptions": [
            described[name] for name in sorted(described) if name != type_name
        ],
    }


def rihs01(description: Mapping[str, Any]) -> str:
    """``RIHS01_<sha256 hex>`` of a description (`type_description`): rosidl's JSON form, keys
    in their order, ``", "`` and ``": "`` separators, ASCII only."""
    text = json.dumps(description, ensure_ascii=True, separators=(", ", ": "), sort_keys=False)
    return RIHS01_PREFIX + hashlib.sha256(text.encode()).hexdigest()


def message_hash(type_name: str, fields: FieldTable) -> str:
    """RIHS01 of the message `type_name` (``pkg/msg/Name``)."""
    return rihs01(type_description(type_name, fields))


def service_fields(service_name: str) -> dict[str, tuple[list[Any], list[tuple[str, Any]]]]:
    """The two synthetic types that describe the service `service_name` (``pkg/srv/Name``): the
    service itself and its ``Name_Event`` (which needs `SERVICE_EVENT_INFO` in the table)."""
    request, response, event = (
        f"{service_name}_{part}" for part in ("Request", "Response", "Event")
    )
    return {
        service_name: (
            [],
            [
                ("request_message", (_NAME, request)),
                ("response_message", (_NAME, response)),
                ("event_message", (_NAME, event)),
            ],
        ),
        event: (
            [],
            [
                ("info", (_NAME, SERVICE_EVENT_INFO)),
                ("request", (_SEQUENCE, ((_NAME, request), 1))),
                ("response", (_SEQUENCE, ((_NAME, response), 1))),
            ],
        ),
    }


def service_hash(service_name: str, fields: FieldTable) -> str:
    """RIHS01 of the service `service_name`; `fields` holds its ``_Request`` and ``_Response``
    (under these names) and the standard types they and the event reference."""
    table = {**fields, **service_fields(service_name)}
    return rihs01(type_description(service_name, table))
