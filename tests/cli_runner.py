"""Run the ``allocsvc`` command line as a real subprocess (shared by the CLI tests)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def run_cli(
    *args: str, stdin: bytes = b"", timeout: float = 300.0
) -> subprocess.CompletedProcess[bytes]:
    """``python -m allocsvc.cli ARGS`` from the repository root, stdin given, output captured."""
    return subprocess.run(
        [sys.executable, "-m", "allocsvc.cli", *args],
        input=stdin,
        capture_output=True,
        timeout=timeout,
        check=False,
        cwd=ROOT,
    )
