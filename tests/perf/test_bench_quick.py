"""``allocsvc bench --quick`` runs and prints every row of the table (no timing assertions)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROW_MARKERS = (
    "one problem in-process",
    "same geometry, new h",
    "batched closed form n=2, diag costs",
    "batched closed form n=2 vs a cvxpy loop",
    "batched closed form n=4, diag costs",
    "batched closed form n=4 vs a cvxpy loop",
    "pure-numpy fallback",
    "peak extra memory",
    "numba JIT compile, cold cache",
    "CLI solve .npz end to end",
    "JSON Lines solve",
    "2-robot solve (UR5 + UR5), effort limits slack",
    "2-robot solve (UR5 + UR5), effort limits binding",
    "joint torques of one arm (UR5)",
    "2-robot plan with IK",
    "service 2-arm solve, sequential round trip p50, cross-check ON",
    "service 2-arm solve, sequential round trip p50, cross-check OFF",
    "service throughput, 8 concurrent clients",
    "service 2-arm solve, sequential round trip p99, cross-check ON",
    "service batch of",
    "service columnar batch (.npz) of",
    "ROS 2 service /allocsvc/solve round trip p50",
    "ROS 2 topic pair LoadTask -> WrenchCommands at 1 kHz",
)


@pytest.mark.timeout(900)
def test_bench_quick_prints_every_row(tmp_path: Path) -> None:
    report = tmp_path / "bench.json"
    result = subprocess.run(
        [sys.executable, "-m", "allocsvc.cli", "bench", "--quick", "--json", str(report)],
        capture_output=True,
        text=True,
        timeout=900,
        check=False,
    )
    assert result.returncode == 0, result.stderr[-3000:]
    for marker in ROW_MARKERS:
        assert marker in result.stdout, f"row {marker!r} missing:\n{result.stdout}"
    data = json.loads(report.read_text())
    assert data["quick"] is True and data["machine"]["nproc"]
    figures = [row["figure"] for row in data["rows"]]
    assert all(any(marker in f for f in figures) for marker in ROW_MARKERS)
    for row in data["rows"]:
        assert row["value"] == row["value"]  # not NaN


def test_bench_plot_draws_a_png(tmp_path: Path) -> None:
    pytest.importorskip("matplotlib")
    from allocsvc_bench.plot import ARM_COUNTS, plot_solver_times

    target = tmp_path / "times.png"
    plot_solver_times(str(target), quick=True)
    assert target.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert len(ARM_COUNTS) >= 4


def test_bench_without_the_benchmark_package_says_so(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    import argparse

    from allocsvc.cli import bench

    monkeypatch.setattr(bench, "BENCH_PACKAGE", "allocsvc_bench_not_installed")
    args = argparse.Namespace(quick=True, json=None, plot=None, no_service=True)
    assert bench.run_bench(args) == 1
    error = capsys.readouterr().err
    assert "allocsvc_bench_not_installed" in error and "not installed" in error
