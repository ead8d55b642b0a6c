"""The real service (``python -m allocsvc.cli serve``) in another process: `RunningService`
and its helpers. The session fixtures built on it (`start_service`, `service`, `client`) are in
tests/conftest.py, so that every test directory of an xdist worker shares one default instance.

Every instance listens on a port picked free at start (never 7447), is waited for through its
readiness line on stderr, and is stopped with SIGTERM at the end — its exit code must be 0 and
its stdout empty (logs go to stderr only).
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

from allocsvc.client import Client

from ..stderr_lines import StderrLines

REPO = Path(__file__).resolve().parents[2]
READY_TIMEOUT = 90.0
"""Longest wait for the readiness line [s] (the first start imports numpy, pinocchio, cvxpy)."""
STOP_TIMEOUT = 60.0


def free_port() -> int:
    """A TCP port on 127.0.0.1 that is free right now (bind to port 0, read it, release it)."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as sock:
        sock.bind(("127.0.0.1", 0))
        port: int = sock.getsockname()[1]
        return port


def subprocess_env() -> dict[str, str]:
    """The environment for child processes: this checkout first on the import path."""
    path = os.environ.get("PYTHONPATH")
    return {**os.environ, "PYTHONPATH": str(REPO) + (os.pathsep + path if path else "")}


def run_cli(
    *args: str, stdin: bytes | None = None, timeout: float = 120.0
) -> subprocess.CompletedProcess[bytes]:
    """Run ``python -m allocsvc.cli ARGS`` to completion."""
    return subprocess.run(
        [sys.executable, "-m", "allocsvc.cli", *args],
        input=stdin,
        stdin=None if stdin is not None else subprocess.DEVNULL,
        capture_output=True,
        timeout=timeout,
        env=subprocess_env(),
        cwd=REPO,
        check=False,
    )


class RunningService:
    """One ``allocsvc serve`` process; its stderr lines are collected as they come.

    `port` (default: a free one) lets a restarted instance listen where the last one did;
    `protocol` is the endpoint's (``tcp``, or ``tls`` with a config file giving the keys).
    """

    def __init__(
        self,
        *extra: str,
        prefix: str = "allocsvc",
        log_level: str | None = None,
        port: int | None = None,
        protocol: str = "tcp",
    ) -> None:
        self.port = port if port is not None else free_port()
        self.endpoint = f"{protocol}/127.0.0.1:{self.port}"
        self.prefix = prefix
        args = ["--log-level", log_level] if log_level else []
        args += ["serve", "--listen", self.endpoint, *extra]
        if prefix != "allocsvc":
            args += ["--prefix", prefix]
        self.process = subprocess.Popen(
            [sys.executable, "-m", "allocsvc.cli", *args],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            env=subprocess_env(),
            cwd=REPO,
        )
        self.stderr = StderrLines(self.process)
        self.lines = self.stderr.lines
        self.ready_line = self.stderr.wait_for("allocsvc: serving", READY_TIMEOUT, "service")
        self.instance_id = self.ready_line.rsplit("(instance ", 1)[1].rstrip(")\n ")

    def wait_for_line(self, text: str, timeout: float = 60.0) -> str:
        """Wait until a stderr line containing `text` has been printed; return it."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            for line in list(self.lines):
                if text in line:
                    return line
            time.sleep(0.01)
        raise AssertionError(f"no line with {text!r} within {timeout} s: {self.lines[-5:]}")

    def client(self, **kwargs: object) -> Client:
        """A `Client` connected to this instance."""
        return Client([self.endpoint], prefix=self.prefix, **kwargs)  # type: ignore[arg-type]

    def terminate(self, timeout: float = STOP_TIMEOUT) -> int:
        """SIGTERM, wait; return the exit code (killing it if it does not stop in time)."""
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGTERM)
        try:
            code = self.process.wait(timeout)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait(10)
            raise AssertionError(f"service did not stop within {timeout} s") from None
        self.stderr.join()
        return code

    def stdout(self) -> bytes:
        """Everything the (stopped) service wrote on stdout."""
        assert self.process.stdout is not None
        return self.process.stdout.read()
