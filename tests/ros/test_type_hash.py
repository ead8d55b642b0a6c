"""RIHS01 hashes: published values of standard types, and the package's own types against a
second implementation (rosbags' message hash, with services composed as rosidl does)."""

from __future__ import annotations

from typing import Any

import pytest
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from allocsvc.ros.interfaces import Interfaces, dds_type_name, interface_directory, load_interfaces
from allocsvc.ros.type_hash import message_hash, service_hash

PUBLISHED = {
    # rmw_zenoh's design document (key expressions of demo_nodes_cpp's talker and add_two_ints)
    "std_msgs/msg/String": (
        "RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18"
    ),
    "example_interfaces/srv/AddTwoInts": (
        "RIHS01_e118de6bf5eeb66a2491b5bda11202e7b68f198d6f67922cf30364858239c81a"
    ),
    # turtlesim's and every teleop's /cmd_vel
    "geometry_msgs/msg/Twist": (
        "RIHS01_9c45bf16fe0983d80e3cfe750d6835843d265a9a6c46bd2e609fcddde6fb8d2a"
    ),
}
ADD_TWO_INTS = ("int64 a\nint64 b\n", "int64 sum\n")
"""example_interfaces/srv/AddTwoInts.srv, request and response."""


def _table_with_add_two_ints() -> dict[str, Any]:
    table: dict[str, Any] = dict(get_typestore(Stores.ROS2_JAZZY).fielddefs)
    for part, text in zip(("Request", "Response"), ADD_TWO_INTS, strict=True):
        (fields,) = get_types_from_msg(text, f"example_interfaces/msg/{part}").values()
        table[f"example_interfaces/srv/AddTwoInts_{part}"] = fields
    return table


@pytest.mark.parametrize("type_name", ["std_msgs/msg/String", "geometry_msgs/msg/Twist"])
def test_published_message_hashes(type_name: str) -> None:
    assert message_hash(type_name, _table_with_add_two_ints()) == PUBLISHED[type_name]


def test_the_published_service_hash_of_add_two_ints() -> None:
    name = "example_interfaces/srv/AddTwoInts"
    assert service_hash(name, _table_with_add_two_ints()) == PUBLISHED[name]


def test_a_changed_field_changes_the_hash() -> None:
    table = _table_with_add_two_ints()
    (fields,) = get_types_from_msg("int64 a\nint32 b\n", "example_interfaces/msg/R").values()
    table["example_interfaces/srv/AddTwoInts_Request"] = fields
    assert (
        service_hash("example_interfaces/srv/AddTwoInts", table)
        != PUBLISHED["example_interfaces/srv/AddTwoInts"]
    )


def _oracle_store(extra: dict[str, Any]) -> Any:
    """rosbags' store with `extra` types; ServiceEventInfo's ``char[16]`` as uint8[16], which
    is what rosidl makes of a .msg ``char`` (rosbags 0.11.9 hashes it as CHAR)."""
    store = get_typestore(Stores.ROS2_JAZZY)
    store.fielddefs.pop("service_msgs/msg/ServiceEventInfo")
    store.register(
        get_types_from_msg(
            "uint8 event_type\nbuiltin_interfaces/Time stamp\nuint8[16] client_gid\n"
            "int64 sequence_number\n",
            "service_msgs/msg/ServiceEventInfo",
        )
    )
    store.register(extra)
    return store


def _srv_name(name: str) -> str:
    return name.replace("/srv/msg/", "/srv/")


def _renamed(value: Any) -> Any:
    """A rosbags field table with ``pkg/srv/msg/X`` (its name for service parts) as
    ``pkg/srv/X``, rosidl's."""
    if isinstance(value, str):
        return _srv_name(value)
    if isinstance(value, tuple):
        return tuple(_renamed(item) for item in value)
    if isinstance(value, list):
        return [_renamed(item) for item in value]
    return value


def _oracle_service_hash(
    name: str, request: Any, response: Any, messages: dict[str, Any] | None = None
) -> str:
    """A service's hash from rosbags' message hash of the type rosidl describes it as;
    `messages`: the field tables of the package's messages it references."""
    package, _, service = name.split("/")
    # rosbags' names of the parts: a msg package of their own, so references resolve plainly.
    base = f"{package}/srv/{service}"
    types = {**(messages or {}), f"{base}_Request": request, f"{base}_Response": response}
    event = (
        f"service_msgs/ServiceEventInfo info\n{base}_Request[<=1] request\n"
        f"{base}_Response[<=1] response\n"
    )
    types.update(get_types_from_msg(event, f"{base}_Event"))
    service_text = (
        f"{base}_Request request_message\n{base}_Response response_message\n"
        f"{base}_Event event_message\n"
    )
    types.update(get_types_from_msg(service_text, base))
    fixed = {_srv_name(key): _renamed(value) for key, value in types.items()}
    return str(_oracle_store(fixed).hash_rihs01(base))


def test_the_oracle_reproduces_the_published_service_hash() -> None:
    request, response = (
        next(iter(get_types_from_msg(text, f"example_interfaces/msg/{part}").values()))
        for part, text in zip(("Q", "A"), ADD_TWO_INTS, strict=True)
    )
    name = "example_interfaces/srv/AddTwoInts"
    assert _oracle_service_hash(name, request, response) == PUBLISHED[name]


def test_every_message_of_the_package_matches_rosbags_hash() -> None:
    interfaces = load_interfaces()
    assert set(interfaces.messages) == {p.stem for p in (interface_directory() / "msg").iterdir()}
    for stem, ros_type in interfaces.messages.items():
        assert ros_type.type_hash == interfaces.store.hash_rihs01(ros_type.name), stem
        assert ros_type.dds_name == f"allocsvc_interfaces::msg::dds_::{stem}_"


@pytest.mark.parametrize("service", ["Solve", "Decompose"])
def test_every_service_of_the_package_matches_the_oracle(service: str) -> None:
    interfaces = load_interfaces()
    fields = interfaces.store.fielddefs
    request = fields[Interfaces.store_name(service, "Request")]
    response = fields[Interfaces.store_name(service, "Response")]
    name = f"allocsvc_interfaces/srv/{service}"
    messages = {
        key: value for key, value in fields.items() if key.startswith("allocsvc_interfaces/msg/")
    }
    oracle = _oracle_service_hash(name, request, response, messages)
    assert interfaces.services[service].type_hash == oracle
    assert interfaces.services[service].dds_name == dds_type_name(name)
    assert dds_type_name(name) == f"allocsvc_interfaces::srv::dds_::{service}_"
