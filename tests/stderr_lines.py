"""A background process's stderr, read line by line as it comes (services the tests start)."""

from __future__ import annotations

import queue
import subprocess
import threading
import time


class StderrLines:
    """Collects `process`'s stderr lines in `lines`, on a reader thread of its own."""

    def __init__(self, process: subprocess.Popen[bytes]) -> None:
        self.process = process
        self.lines: list[str] = []
        self._queue: queue.Queue[str | None] = queue.Queue()
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        assert self.process.stderr is not None
        for raw in self.process.stderr:
            line = raw.decode(errors="replace")
            self.lines.append(line)
            self._queue.put(line)
        self._queue.put(None)

    def wait_for(self, prefix: str, timeout: float, what: str) -> str:
        """The first line starting with `prefix`; AssertionError naming `what` if the process
        exits first or nothing comes within `timeout` [s] (the process is then killed)."""
        deadline = time.monotonic() + timeout
        while True:
            try:
                line = self._queue.get(timeout=max(0.01, deadline - time.monotonic()))
            except queue.Empty:
                self.process.kill()
                raise AssertionError(
                    f"{what}: no readiness line in {timeout} s: {self.lines}"
                ) from None
            if line is None:
                self.process.wait(10)
                raise AssertionError(
                    f"{what} exited ({self.process.returncode}) before ready:\n"
                    + "".join(self.lines)
                )
            if line.startswith(prefix):
                return line

    def join(self, timeout: float = 10.0) -> None:
        """Wait for the reader (after the process has ended)."""
        self._reader.join(timeout)
