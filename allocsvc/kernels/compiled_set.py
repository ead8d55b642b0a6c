"""One module's compiled kernels beside their interpreted twins, compiled once per process.

Every module with numba entries (`programs`, `robot_kernels`, `limit_rows`, and the entries
built on them in higher layers) keeps one `CompiledSet`: the interpreted entries serve until
`install` has compiled (or loaded from numba's cache) and run every entry once; a failure is
logged once and leaves the interpreted entries serving. When a caller waits for the compiled
entries is each module's own rule (its ``kernel`` function).
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable
from typing import Any

import numpy as np

from .batched import HAVE_NUMBA

LOG = logging.getLogger("allocsvc")

Kernel = Callable[..., Any]


def quiet(function: Kernel) -> Kernel:
    """`function` with numpy's floating-point warnings off: an overflow is a value the caller
    measures or refuses, as in the compiled kernel, not a warning."""

    def run(*arguments: object) -> Any:
        with np.errstate(all="ignore"):
            return function(*arguments)

    return run


def _always() -> bool:
    return True


class CompiledSet:
    """The entries of one kernel module, interpreted and (once installed) compiled.

    Parameters
    ----------
    what
        What the entries are, for the log line of a failed compile ("the limit kernels").
    interpreted
        Each entry's interpreted form, by name (`quiet` applied).
    build
        Compiles every entry and runs each once (numba compiles or loads on the first call);
        returns them by name. It runs at most once per process, under the set's lock.
    ready
        Whether the entries may be compiled at all (a layout guard, say); checked before the
        lock is taken.
    """

    def __init__(
        self,
        what: str,
        interpreted: dict[str, Kernel],
        build: Callable[[], dict[str, Kernel]],
        ready: Callable[[], bool] = _always,
    ) -> None:
        self.what = what
        self.interpreted = interpreted
        self.compiled: dict[str, Kernel] = {}
        self._build = build
        self._ready = ready
        self._lock = threading.Lock()
        self._failed = threading.Event()

    def find(self, name: str) -> Kernel | None:
        """The compiled entry `name` once installed, else None."""
        return self.compiled.get(name)

    def get(self, name: str, *, compiled: bool | None = None, wait: bool = False) -> Kernel:
        """The entry `name`: interpreted when `compiled` is False; else the compiled entry once
        installed, installing it first when `compiled` is True or `wait` (the interpreted
        entry until then, and for good if compiling fails)."""
        if compiled is not False:
            found = self.compiled.get(name)
            if found is None and (compiled or wait):
                self.install()
                found = self.compiled.get(name)
            if found is not None:
                return found
        return self.interpreted[name]

    def installed(self) -> bool:
        """True once the compiled entries serve."""
        return bool(self.compiled)

    def failed(self) -> bool:
        """True once compiling has failed (the interpreted entries serve for good)."""
        return self._failed.is_set()

    def install(self) -> None:
        """Build the compiled entries and install them all at once; once per process."""
        if not HAVE_NUMBA or self.compiled or self._failed.is_set() or not self._ready():
            return
        with self._lock:
            if self.compiled or self._failed.is_set():
                return
            try:
                compiled = self._build()
            except Exception:  # a broken numba install: the interpreted entries answer
                LOG.exception("compiling %s failed; the interpreted ones serve", self.what)
                self._failed.set()
                return
            self.compiled.update(compiled)
