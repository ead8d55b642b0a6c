"""``--plot`` without matplotlib (the ``plot`` extra): one error line, exit 1, no traceback.

Each case runs the real command line in a subprocess in which matplotlib cannot be imported:
either a meta-path finder reports it as not installed (what a machine without the extra sees)
or ``sys.modules["matplotlib"] = None`` blocks it. Nothing is computed before the error.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
COMPLIANCE = ROOT / "clients" / "compliance"

NOT_INSTALLED = """
import sys

class NoMatplotlib:
    def find_spec(self, name, path=None, target=None):
        if name == "matplotlib" or name.startswith("matplotlib."):
            raise ModuleNotFoundError(f"No module named {name!r}", name=name)
        return None

sys.meta_path.insert(0, NoMatplotlib())
"""
BLOCKED = 'import sys\nsys.modules["matplotlib"] = None\n'
WITHOUT_MATPLOTLIB = {"not installed": NOT_INSTALLED, "blocked in sys.modules": BLOCKED}


def run_without_matplotlib(
    prelude: str, entry: str, args: list[str], cwd: Path
) -> subprocess.CompletedProcess[str]:
    """``entry(args)`` (a ``module:function`` returning an exit code) after `prelude`."""
    module, function = entry.split(":")
    code = f"{prelude}\nfrom {module} import {function}\nsys.exit({function}(sys.argv[1:]))\n"
    path = os.environ.get("PYTHONPATH")  # this checkout's allocsvc and compliance client first
    entries = [str(ROOT), str(COMPLIANCE)] + ([path] if path else [])
    return subprocess.run(
        [sys.executable, "-c", code, *args],
        capture_output=True,
        text=True,
        timeout=300,
        env={**os.environ, "PYTHONPATH": os.pathsep.join(entries)},
        cwd=cwd,
        check=False,
        stdin=subprocess.DEVNULL,
    )


def assert_one_clean_error_line(result: subprocess.CompletedProcess[str], install: str) -> None:
    assert result.returncode == 1, (result.returncode, result.stderr)
    assert "Traceback" not in result.stderr, result.stderr
    lines = result.stderr.splitlines()
    assert len(lines) == 1, result.stderr
    assert "error" in lines[0] and "matplotlib" in lines[0], lines[0]
    assert install in lines[0], lines[0]
    assert result.stdout == "", result.stdout  # failed before any work: no reply printed


@pytest.mark.parametrize("prelude", WITHOUT_MATPLOTLIB.values(), ids=WITHOUT_MATPLOTLIB.keys())
def test_plan_plot_without_matplotlib_is_one_line_naming_the_plot_extra(
    prelude: str, tmp_path: Path
) -> None:
    picture = tmp_path / "plan.png"
    args = ["plan", str(ROOT / "examples" / "carry_and_turn.json"), "--plot", str(picture)]
    result = run_without_matplotlib(prelude, "allocsvc.cli:main", args, tmp_path)
    assert_one_clean_error_line(result, "pip install 'allocsvc[plot]'")
    assert result.stderr.startswith("allocsvc plan: error: --plot needs matplotlib")
    assert not picture.exists()


def test_plan_without_plot_needs_no_matplotlib(tmp_path: Path) -> None:
    args = ["plan", str(ROOT / "examples" / "carry_and_turn.json")]
    result = run_without_matplotlib(BLOCKED, "allocsvc.cli:main", args, tmp_path)
    assert result.returncode == 0, result.stderr
    assert '"status":"optimal"' in result.stdout


def test_compliance_plot_without_matplotlib_fails_before_the_run(tmp_path: Path) -> None:
    """No service is needed to see it: the check comes before the client connects."""
    args = ["--connect", "tcp/127.0.0.1:1", "--scenario", "carry", "--duration", "2.5"]
    args += ["--plot", str(tmp_path / "carry.png")]
    result = run_without_matplotlib(NOT_INSTALLED, "allocsvc_compliance.cli:main", args, tmp_path)
    assert_one_clean_error_line(result, "pip install 'allocsvc-compliance[plot]'")
    assert result.stderr.startswith("allocsvc-compliance: error: --plot needs matplotlib")
