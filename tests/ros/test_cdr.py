"""The compiled CDR codec against rosbags' serialiser, on every type of the package."""

from __future__ import annotations

import struct
from typing import Any

import numpy as np
import pytest

from allocsvc.ros.interfaces import Interfaces, load_interfaces
from allocsvc.ros.messages import message_from

from .ros_messages import Messages
from .test_ros_service import CASES


def _types() -> list[str]:
    interfaces = load_interfaces()
    names = [t.name for t in interfaces.messages.values()]
    return names + [
        Interfaces.store_name(s, p) for s in ("Solve", "Decompose") for p in ("Request", "Response")
    ]


def _filled(store: Any, type_name: str, seed: int) -> dict[str, Any]:
    """A message with every field set, sequences of 0, 1 and 2 items, odd-length strings."""
    rng = np.random.default_rng(seed)
    values: dict[str, Any] = {}
    for name, (kind, detail) in store.fielddefs[type_name][1]:
        if kind == 1:
            primitive = detail[0]
            if primitive == "string":
                values[name] = "é" * int(rng.integers(0, 4)) + name[: int(rng.integers(0, 5))]
            elif primitive == "bool":
                values[name] = bool(rng.integers(0, 2))
            elif primitive.startswith("float"):
                values[name] = float(rng.normal())
            else:
                values[name] = int(rng.integers(0, 100))
        elif kind == 2:
            values[name] = _filled(store, detail, seed + 1)
        else:
            (element_kind, element), count = detail
            size = count if kind == 3 else int(rng.integers(0, 3))
            size = min(size, count) if kind == 4 and count else size
            if element_kind == 2:
                values[name] = [_filled(store, element, seed + 2 + k) for k in range(size)]
            elif element[0] == "string":
                values[name] = ["x" * k for k in range(size)]
            else:
                values[name] = rng.normal(size=size).tolist()
    return values


@pytest.mark.parametrize("type_name", _types())
@pytest.mark.parametrize("seed", range(6))
def test_the_compiled_codec_writes_and_reads_what_rosbags_does(type_name: str, seed: int) -> None:
    interfaces = load_interfaces()
    store = interfaces.store
    message = message_from(store, type_name, _filled(store, type_name, seed))
    theirs = bytes(store.serialize_cdr(message, type_name))
    ours = interfaces.encode(message, type_name)
    assert ours == theirs
    assert repr(interfaces.decode(theirs, type_name)) == repr(
        store.deserialize_cdr(theirs, type_name)
    )


@pytest.mark.parametrize("case", list(CASES))
def test_every_case_request_is_read_as_rosbags_reads_it(case: str) -> None:
    interfaces = load_interfaces()
    name = Interfaces.store_name("Solve", "Request")
    messages = Messages(interfaces.store)
    message = interfaces.message_class(name)(id="x", **messages.solve_fields(CASES[case]))
    payload = bytes(interfaces.store.serialize_cdr(message, name))
    assert repr(interfaces.decode(payload, name)) == repr(
        interfaces.store.deserialize_cdr(payload, name)
    )


def test_a_truncated_payload_is_refused() -> None:
    interfaces = load_interfaces()
    name = Interfaces.store_name("Solve", "Request")
    messages = Messages(interfaces.store)
    message = interfaces.message_class(name)(id="x", **messages.solve_fields(CASES["box"]))
    payload = interfaces.encode(message, name)
    for cut in (5, len(payload) // 2, len(payload) - 3):
        with pytest.raises((struct.error, ValueError)):
            interfaces.decode(payload[:cut], name)
