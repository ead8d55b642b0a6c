"""rmw_zenoh's naming: key expressions, liveliness tokens, GIDs and attachments.

As rmw_zenoh (its ``docs/design.md``) and every implementation of its conventions spell them:

- data key: ``<domain>/<fully qualified name without the leading />/<DDS type>/<RIHS01 hash>``;
- node token: ``@ros2_lv/<domain>/<session id>/<node id>/<node id>/NN/<enclave>/<namespace>/
  <node>``; an entity's token continues ``/<name>/<DDS type>/<hash>/<qos>`` with its own id and
  kind (``SS`` service server, ``MP`` publisher, ``MS`` subscription); ``/`` in names becomes
  ``%``, and an empty enclave or the root namespace is ``%``;
- attachment: sequence number (8 bytes LE), source timestamp [ns since the epoch] (8 bytes
  LE), GID length (1 byte, 16) and the GID.
"""

from __future__ import annotations

import hashlib
import struct
import time
from dataclasses import dataclass

from ..errors import InvalidRequest

LIVELINESS_PREFIX = "@ros2_lv"

DEFAULT_QOS = "::,10:,:,:,,"
"""The QoS part of a token for ROS 2's default profile (reliable, volatile, keep last 10):
rmw_zenoh leaves every field at its default empty but the history depth."""

GID_BYTES = 16
ATTACHMENT_HEADER = struct.Struct("<qqB")
"""Sequence number, timestamp [ns], GID length; the GID follows."""


def mangle(name: str) -> str:
    """A name as a single key chunk: ``/`` → ``%``; empty or ``/`` alone → ``%``."""
    return name.replace("/", "%") if name not in ("", "/") else "%"


def check_namespace(namespace: str) -> str:
    """A ROS namespace, absolute, without a trailing ``/`` (``/`` for the root).

    Raises
    ------
    InvalidRequest
        If it holds characters a ROS name cannot.
    """
    cleaned = "/" + namespace.strip().strip("/")
    if not all(part.isidentifier() for part in cleaned.strip("/").split("/") if part):
        raise InvalidRequest(f"invalid ROS namespace {namespace!r}: letters, digits, _ and /")
    return cleaned


def private_name(namespace: str, node: str, name: str) -> str:
    """The fully qualified name of ``~/<name>`` of `node` in `namespace`."""
    return f"{namespace.rstrip('/')}/{node}/{name}"


def data_key(domain: int, qualified_name: str, dds_type: str, type_hash: str) -> str:
    """The key expression a service's queries or a topic's samples travel on."""
    return f"{domain}/{qualified_name.lstrip('/')}/{dds_type}/{type_hash}"


@dataclass(frozen=True)
class NodeIdentity:
    """Who declares the tokens: a domain, a Zenoh session and a node within it."""

    domain: int
    session_id: str
    node_id: int
    namespace: str
    name: str
    enclave: str = ""

    def _head(self, entity_id: int, kind: str) -> str:
        return (
            f"{LIVELINESS_PREFIX}/{self.domain}/{self.session_id}/{self.node_id}/{entity_id}/"
            f"{kind}/{mangle(self.enclave)}/{mangle(self.namespace)}/{self.name}"
        )

    def node_token(self) -> str:
        """The node's liveliness key (kind ``NN``)."""
        return self._head(self.node_id, "NN")

    def entity_token(
        self, entity_id: int, kind: str, qualified_name: str, dds_type: str, type_hash: str
    ) -> str:
        """An entity's liveliness key (`kind` ``SS``, ``MP``, ``MS`` …)."""
        return (
            f"{self._head(entity_id, kind)}/{mangle(qualified_name)}/{dds_type}/{type_hash}/"
            f"{DEFAULT_QOS}"
        )


def gid_of(token: str) -> bytes:
    """A 16-byte GID for the entity declaring `token` (unique per session, node and entity)."""
    return hashlib.sha256(token.encode()).digest()[:GID_BYTES]


def attachment(sequence_number: int, gid: bytes, timestamp_ns: int | None = None) -> bytes:
    """An rmw_zenoh attachment; `timestamp_ns` default now."""
    stamp = time.time_ns() if timestamp_ns is None else timestamp_ns
    return ATTACHMENT_HEADER.pack(sequence_number, stamp, len(gid)) + gid


def parse_attachment(data: bytes) -> tuple[int, int, bytes]:
    """``(sequence number, timestamp [ns], GID)`` of an attachment.

    Raises
    ------
    ValueError
        If `data` is shorter than its header says.
    """
    if len(data) < ATTACHMENT_HEADER.size:
        raise ValueError(f"attachment of {len(data)} bytes: at least {ATTACHMENT_HEADER.size}")
    sequence, stamp, length = ATTACHMENT_HEADER.unpack_from(data)
    gid = data[ATTACHMENT_HEADER.size : ATTACHMENT_HEADER.size + length]
    if len(gid) != length:
        raise ValueError(f"attachment announces a GID of {length} bytes, holds {len(gid)}")
    return sequence, stamp, gid
