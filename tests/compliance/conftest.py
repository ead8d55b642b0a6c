"""Fixtures: the real allocsvc service and the compliance client, each in its own process.

The service is the session's shared instance (``python -m allocsvc.cli serve --listen
tcp/127.0.0.1:PORT`` on a port picked free: tests/conftest.py's `service`). The client runs as
``python -m allocsvc_compliance``: a separate program that reaches the service over Zenoh only.
"""

from __future__ import annotations

import fcntl
import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

REPO = Path(__file__).resolve().parents[2]
CLIENT_DIR = REPO / "clients" / "compliance"
READY_TIMEOUT_S = 120.0
"""Longest wait for a readiness line [s] (the service's first start imports numpy, cvxpy …)."""
CLIENT_TIMEOUT_S = 180.0
"""Longest run of one client process [s]."""


def free_port() -> int:
    """A TCP port on 127.0.0.1 that is free right now."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as sock:
        sock.bind(("127.0.0.1", 0))
        port: int = sock.getsockname()[1]
        return port


def child_env() -> dict[str, str]:
    """Environment of child processes: this checkout and the client package importable."""
    path = os.environ.get("PYTHONPATH")
    entries = [str(REPO), str(CLIENT_DIR)] + ([path] if path else [])
    return {**os.environ, "PYTHONPATH": os.pathsep.join(entries)}


class Process:
    """A child process whose stderr lines are collected as they come."""

    def __init__(self, args: list[str], ready: str) -> None:
        self.process = subprocess.Popen(
            args,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            env=child_env(),
            cwd=REPO,
            text=True,
        )
        self.lines: list[str] = []
        self._ready = threading.Event()
        self._marker = ready
        threading.Thread(target=self._read, daemon=True).start()
        if not self._ready.wait(READY_TIMEOUT_S) or self.process.poll() is not None:
            self.stop()
            raise RuntimeError(f"{args} did not become ready:\n" + "".join(self.lines))

    def _read(self) -> None:
        assert self.process.stderr is not None
        for line in self.process.stderr:
            self.lines.append(line)
            if self._marker in line:
                self._ready.set()

    def stop(self) -> int:
        """SIGTERM, wait (bounded), SIGKILL if needed; the exit code."""
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGTERM)
            try:
                self.process.wait(60)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait(10)
        return self.process.returncode


class EffectorNodeProcess(Process):
    """``allocsvc-compliance-effector`` (as ``python -m``) for one robot on a free port."""

    def __init__(self, name: str) -> None:
        self.endpoint = f"tcp/127.0.0.1:{free_port()}"
        super().__init__(
            [
                sys.executable,
                "-m",
                "allocsvc_compliance.effector_node",
                "--name",
                name,
                "--listen",
                self.endpoint,
            ],
            ready="allocsvc-compliance-effector: serving",
        )


def schema_validator(name: str) -> Any:
    """A Draft 2020-12 validator of one schema of clients/compliance/schemas ($refs resolved)."""
    jsonschema = pytest.importorskip("jsonschema")
    referencing = pytest.importorskip("referencing")
    resources = []
    for path in (CLIENT_DIR / "schemas").glob("*.schema.json"):
        contents = json.loads(path.read_text())
        resource = referencing.Resource.from_contents(contents)
        resources += [(path.name, resource), (contents["$id"], resource)]
    registry = referencing.Registry().with_resources(resources)
    schema = json.loads((CLIENT_DIR / "schemas" / name).read_text())
    return jsonschema.Draft202012Validator(schema, registry=registry)


def run_client(*args: str) -> subprocess.CompletedProcess[str]:
    """``python -m allocsvc_compliance ARGS`` to completion (bounded)."""
    return subprocess.run(
        [sys.executable, "-m", "allocsvc_compliance", *args],
        stdin=subprocess.DEVNULL,
        capture_output=True,
        text=True,
        timeout=CLIENT_TIMEOUT_S,
        env=child_env(),
        cwd=REPO,
        check=False,
    )


def run_report(tmp: Path, endpoint: str, *args: str) -> dict[str, Any]:
    """Run the client with ``--report`` and return the parsed report (exit 0 asserted)."""
    path = tmp / f"report-{time.monotonic_ns()}.json"
    done = run_client("--connect", endpoint, *args, "--report", str(path))
    assert done.returncode == 0, done.stderr + done.stdout
    report: dict[str, Any] = json.loads(path.read_text())
    return report


@pytest.fixture(scope="session")
def shared_runs(tmp_path_factory: pytest.TempPathFactory) -> Callable[..., dict[str, Any]]:
    """``shared_runs(key, run)``: `run()`'s report, computed once per test session.

    pytest-xdist spreads one module's tests over its workers, and each would run the client
    for the same report. Here the first worker to ask runs it, holding a lock on `key`, and
    writes it in a directory every worker of the session sees (the parent of the workers'
    temporary directories: pytest-xdist's documented pattern); the others wait for it and read
    it. Without xdist the directory is the session's own. A run that fails is not tried again:
    the tests that wait for it fail at once with its error.
    """
    base = tmp_path_factory.getbasetemp()
    directory = base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base

    def get(key: str, run: Callable[[], dict[str, Any]]) -> dict[str, Any]:
        path = directory / f"compliance-report-{key}.json"
        failed = path.with_suffix(".failed")
        with open(f"{path}.lock", "w", encoding="utf-8") as lock:
            fcntl.flock(lock, fcntl.LOCK_EX)  # released when the file closes
            if path.exists():
                report: dict[str, Any] = json.loads(path.read_text())
                return report
            if failed.exists():
                pytest.fail(f"the {key} run failed in another test:\n{failed.read_text()}")
            try:
                report = run()
            except Exception as error:
                failed.write_text(f"{type(error).__name__}: {error}"[-4000:])
                raise
            partial = path.with_suffix(".partial")
            partial.write_text(json.dumps(report))
            partial.replace(path)
            return report

    return get


def compared_run(report: dict[str, Any], internal: bool) -> dict[str, Any]:
    """One of the two runs of a ``--compare`` report: with or without internal compliance."""
    run: dict[str, Any] = report[
        "with_internal_compliance" if internal else "without_internal_compliance"
    ]
    return run
