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

Every large buffer of a columnar call is fresh (the received payload, the answer, the reply
zenoh-python hands over as bytes), and glibc's malloc gives blocks of tens of megabytes their
own mapping and unmaps them when freed, so each one costs a page fault per 4 KiB page on first
touch, several times the copy that fills it. `keep_large_blocks` makes the process keep such
blocks in its heap and reuse them (the service at start, the client at its first columnar
batch).
"""

from __future__ import annotations

import ctypes
import ctypes.util
import functools
import logging
import sys
import threading
from typing import Any

LOG = logging.getLogger("allocsvc.transport")

SHM_MIN_BYTES = 1 << 20
"""Payloads from this size on go through shared memory [bytes]; below, the copy into the
buffer costs about what it saves."""

DEFAULT_POOL_BYTES = 256 << 20
"""Size of the service's shared-memory pool [bytes]: the answers of several 10⁵-problem
batches at once, or of one 10⁶-problem batch. Its pages are mapped as they are first written; a
payload that does not fit is sent as bytes."""

CLIENT_POOL_BYTES = 64 << 20
"""Size of a client's shared-memory pool [bytes]: two 10⁵-problem requests (22 MB each) in
flight; a larger request is sent as bytes. Kept small because the receiving side keeps a
sender's whole pool mapped and locked for as long as it runs, after the sender has exited
(Zenoh 1.x): a long-running service holds this much of every client process that ever sent it
a payload through shared memory (docs/service.md)."""


HEAP_BLOCK_MAX_BYTES = 32 << 20
"""Largest block `keep_large_blocks` has malloc take from its heap [bytes]: glibc's own cap
for the threshold on 64-bit, and room for a 10⁵-problem request (22 MB); larger blocks are
still mapped on their own."""

KEEP_FREED_BYTES = 256 << 20
"""Free memory an arena of malloc keeps at its top before it gives memory back to the system
[bytes] (after `keep_large_blocks`): a few columnar calls' buffers."""

_MALLOPT_KEEP_TOP = -1  # mallopt parameters, <malloc.h>: M_TRIM_THRESHOLD
_MALLOPT_HEAP_BLOCK_MAX = -3  # M_MMAP_THRESHOLD


@functools.cache
def keep_large_blocks() -> bool:
    """Have glibc's malloc serve blocks up to `HEAP_BLOCK_MAX_BYTES` from its heap and keep up
    to `KEEP_FREED_BYTES` of freed memory for reuse, for the whole process; once per process.

    A freed payload buffer is then reused by the next one without page faults, at the price of
    a resident set that does not shrink below what recent calls used. Elsewhere than glibc
    (macOS, musl) nothing changes.

    Returns
    -------
    bool
        True if malloc took both settings.
    """
    if not sys.platform.startswith("linux"):
        return False
    try:
        mallopt = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6").mallopt
    except (OSError, AttributeError):  # not glibc
        return False
    mallopt.argtypes = (ctypes.c_int, ctypes.c_int)
    mallopt.restype = ctypes.c_int
    kept = bool(
        mallopt(_MALLOPT_HEAP_BLOCK_MAX, HEAP_BLOCK_MAX_BYTES)
        and mallopt(_MALLOPT_KEEP_TOP, KEEP_FREED_BYTES)
    )
    LOG.debug("malloc keeps large blocks: %s", kept)
    return kept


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
