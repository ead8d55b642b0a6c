"""benchmarks/limits.py runs and prints both tables (a smoke test with tiny repetition counts;
the timings themselves are not checked — benchmarks are not timed tests)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

BENCHMARK = Path(__file__).resolve().parents[2] / "benchmarks" / "limits.py"


def test_the_limits_benchmark_prints_its_tables() -> None:
    result = subprocess.run(
        [
            sys.executable,
            str(BENCHMARK),
            "--repeat",
            "2",
            "--cvxpy-repeat",
            "1",
            "--sizes",
            "2",
            "--rounds",
            "1",
        ],
        capture_output=True,
        text=True,
        timeout=300,
        check=True,
    )
    lines = result.stdout.splitlines()
    assert lines[0].startswith("# limits benchmark")
    solver_rows = [line.split(" | ") for line in lines if line.startswith("| box | 2 |")]
    assert {row[2] for row in solver_rows} >= {"daqp", "quadprog"}
    assert any(line.startswith("| cone | 2 | clarabel_socp |") for line in lines)
    stream = [line for line in lines if line.startswith("| fast path | 2 | closed_form |")]
    assert len(stream) == 1
    for line in lines:
        if line.startswith("| ") and "---" not in line and "problem" not in line:
            cells = [c.strip() for c in line.strip("|").split("|")]
            assert all(cell for cell in cells), line
            float(cells[-1])  # the ratio / gain column is a number
