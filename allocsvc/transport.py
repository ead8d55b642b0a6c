"""Large payloads through Zenoh's shared memory, for the service and the client alike.

A columnar batch is megabytes (10⁵ problems with 2 arms: 22 MB in, 10 MB out). Sent as plain
bytes, Zenoh cuts it into 64 KiB batches on the link and joins them again on the other side,
which costs several times the copy (docs/performance.md has the echo's figures). Written into
a buffer of a Zenoh shared-memory provider instead, only a reference crosses the link when
both sessions are on the same machine; to a session elsewhere Zenoh sends the buffer's bytes
as usual, so nothing changes for it. Shared memory is on in Zenoh's default
configuration (``transport/shared_memory/enabled``).

zenoh-python gives no buffer-protocol access to a shared-memory buffer, so filling one costs a
copy (`SharedPayloads.payload`); small payloads, and any that do not fit the pool, are sent as
bytes.
"""

from __future__ import annotations

import logging
import threading
from typing import Any

LOG = logging.getLogger("allocsvc.transport")

SHM_MIN_BYTES = 1 << 20
"""Payloads from this size on go through shared memory [bytes]; below, the copy into the
buffer costs about what it saves."""

DEFAULT_POOL_BYTES = 256 << 20
"""Size of the shared-memory pool of one process [bytes]: a 10⁵-problem request several times
over. Its pages are mapped as they are first written; a payload that does not fit is sent as
bytes."""


class SharedPayloads:
    """A lazily made Zenoh shared-memory provider, and payloads written into its buffers.

    Parameters
    ----------
    pool_bytes
        Size of the pool [bytes].
    min_bytes
        Smallest payload sent through shared memory [bytes].
    """

    def __init__(self, pool_bytes: int = DEFAULT_POOL_BYTES, min_bytes: int = SHM_MIN_BYTES):
        self.pool_bytes = pool_bytes
        self.min_bytes = min_bytes
        self._provider: Any = None
        self._unavailable = False
        self._lock = threading.Lock()

    def _get_provider(self) -> Any:
        if self._provider is None and not self._unavailable:
            with self._lock:
                if self._provider is None and not self._unavailable:
                    try:
                        from zenoh.shm import ShmProvider

                        self._provider = ShmProvider.default_backend(self.pool_bytes)
                    except Exception as exc:  # noqa: BLE001 - no shared memory: bytes it is
                        LOG.info("no Zenoh shared memory (%s): large payloads go as bytes", exc)
                        self._unavailable = True
        return self._provider

    def payload(self, data: bytes | bytearray) -> Any:
        """`data` in a shared-memory buffer (a ``zenoh.shm.ZShmMut``), or `data` itself when it
        is small, does not fit the pool right now, or shared memory is unavailable."""
        if len(data) < self.min_bytes:
            return data
        provider = self._get_provider()
        if provider is None:
            return data
        try:
            from zenoh.shm import GarbageCollect

            buffer = provider.alloc(len(data), GarbageCollect())
        except Exception:  # noqa: BLE001 - the pool is full: bytes it is
            return data
        buffer[:] = data
        return buffer
