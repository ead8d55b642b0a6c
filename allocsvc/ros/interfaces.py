"""The ``allocsvc_interfaces`` package as this process knows it: parsed definitions, RIHS01
hashes, DDS type names and CDR (de)serialisation.

The package's own ``.msg``/``.srv`` files (``ros/allocsvc_interfaces`` of a checkout, packaged
as ``allocsvc/_ros_interfaces``) are parsed by rosbags, beside the standard definitions rosbags
ships (geometry_msgs, std_msgs, builtin_interfaces, service_msgs of ROS 2 Jazzy); the hashes
are computed from them once per process (`load_interfaces`). No ROS installation and no
network are needed.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

from .cdr import ENCAPSULATION_LE, compile_codec
from .type_hash import (
    FieldTable,
    message_hash,
    rihs01,
    service_fields,
    service_hash,
    type_description,
)

PACKAGE = "allocsvc_interfaces"

SERVICES = ("Solve", "Decompose")
"""The package's services (``srv/<name>.srv``)."""


def interface_directory() -> Path:
    """Where the package's definitions are: packaged beside the code, or the repository's."""
    packaged = Path(__file__).resolve().parent.parent / "_ros_interfaces"
    if packaged.is_dir():
        return packaged
    return Path(__file__).resolve().parents[2] / "ros" / PACKAGE


def dds_type_name(type_name: str) -> str:
    """The DDS name of a ROS type: ``pkg/msg/Name`` → ``pkg::msg::dds_::Name_``."""
    package, kind, name = type_name.split("/")
    return f"{package}::{kind}::dds_::{name}_"


@dataclass(frozen=True)
class RosType:
    """A message or service type as it appears on rmw_zenoh's keys.

    Attributes
    ----------
    name
        The ROS name, ``allocsvc_interfaces/srv/Solve``.
    dds_name
        The DDS name in key expressions, ``allocsvc_interfaces::srv::dds_::Solve_``.
    type_hash
        ``RIHS01_<hex>``.
    """

    name: str
    dds_name: str
    type_hash: str


class Interfaces:
    """The package's types in a rosbags type store, with their hashes.

    Messages are stored under their own names; a service's request and response under
    ``allocsvc_interfaces/msg/<Service>_Request`` / ``_Response`` (names only this process
    sees: CDR carries no type names).
    """

    def __init__(self, directory: Path) -> None:
        from rosbags.typesys import Stores, get_types_from_msg, get_typestore

        self.store = get_typestore(Stores.ROS2_JAZZY)
        parsed: dict[str, Any] = {}
        for path in sorted((directory / "msg").glob("*.msg")):
            parsed.update(get_types_from_msg(path.read_text(), f"{PACKAGE}/msg/{path.stem}"))
        for name in SERVICES:
            text = (directory / "srv" / f"{name}.srv").read_text()
            request, response = (part.strip("\n") + "\n" for part in text.split("\n---\n", 1))
            parsed.update(get_types_from_msg(request, self.store_name(name, "Request")))
            parsed.update(get_types_from_msg(response, self.store_name(name, "Response")))
        self.store.register(parsed)
        table: dict[str, Any] = dict(self.store.fielddefs)
        for name in SERVICES:  # the hashed names of the request and response, the event's
            for part in ("Request", "Response"):
                table[f"{PACKAGE}/srv/{name}_{part}"] = table[self.store_name(name, part)]
            table.update(service_fields(f"{PACKAGE}/srv/{name}"))
        self._table: FieldTable = table
        self.messages = {
            path.stem: self._message(f"{PACKAGE}/msg/{path.stem}")
            for path in sorted((directory / "msg").glob("*.msg"))
        }
        self.services = {name: self._service(f"{PACKAGE}/srv/{name}") for name in SERVICES}
        own = [t.name for t in self.messages.values()]
        own += [
            self.store_name(name, part) for name in SERVICES for part in ("Request", "Response")
        ]
        self._codecs = compile_codec(self.store, own)

    @staticmethod
    def store_name(service: str, part: str) -> str:
        """The type store's name of a service's ``Request`` or ``Response``."""
        return f"{PACKAGE}/msg/{service}_{part}"

    def _message(self, name: str) -> RosType:
        return RosType(name, dds_type_name(name), message_hash(name, self._table))

    def _service(self, name: str) -> RosType:
        return RosType(name, dds_type_name(name), service_hash(name, self._table))

    def message_class(self, name: str) -> Any:
        """The class of a stored type (``geometry_msgs/msg/Wrench``, `store_name` …)."""
        return self.store.types[name]

    def decode(self, payload: bytes, name: str) -> Any:
        """A CDR payload (with its 4-byte encapsulation header) as a message of type `name`:
        the package's types little endian by the compiled codec, the rest by rosbags."""
        codec = self._codecs.get(name)
        if codec is not None and payload[:2] == ENCAPSULATION_LE[:2]:
            return codec[0](payload)
        return self.store.deserialize_cdr(payload, name)

    def encode(self, message: Any, name: str) -> bytes:
        """`message` as CDR, little endian, with its encapsulation header (``00 01 00 00``)."""
        codec = self._codecs.get(name)
        if codec is not None:
            return codec[1](message)
        return bytes(self.store.serialize_cdr(message, name))

    def description_of(self, name: str) -> dict[str, Any]:
        """The hashed description (`type_description`) of any type the store holds, standard
        ones included (``std_msgs/msg/String``), and of the package's services and their parts
        under rosidl's names (``allocsvc_interfaces/srv/Solve``, ``.../srv/Solve_Event``)."""
        return type_description(name, self._table)

    def hash_of(self, name: str) -> str:
        """RIHS01 of a type `description_of` describes."""
        return rihs01(self.description_of(name))


@lru_cache(maxsize=1)
def load_interfaces() -> Interfaces:
    """The package's interfaces, parsed and hashed once per process (≈ tens of ms)."""
    return Interfaces(interface_directory())
