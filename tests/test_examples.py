"""Examples are runnable and run here; README snippets are copied from them."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def test_two_arm_box_example_prints_the_allocation() -> None:
    result = subprocess.run(
        [sys.executable, str(EXAMPLES / "two_arm_box.py")],
        capture_output=True,
        text=True,
        timeout=120,
        check=True,
    )
    lines = result.stdout.splitlines()
    assert lines[0].startswith("left force [N] [ 0.     0.    80.953]")
    assert lines[1].startswith("right force [N] [ 0.     0.    42.767]")
    assert float(lines[2].split()[1]) < 1e-12
    readme = (EXAMPLES.parent / "README.md").read_text(encoding="utf-8")
    assert result.stdout in readme  # the README quotes the real output


def test_readme_cli_example_is_the_real_output() -> None:
    result = subprocess.run(
        [sys.executable, "-m", "allocsvc.cli", "solve", str(EXAMPLES / "box.json")],
        capture_output=True,
        text=True,
        timeout=120,
        check=True,
    )
    readme = (EXAMPLES.parent / "README.md").read_text(encoding="utf-8")
    assert "$ allocsvc solve examples/box.json\n" + result.stdout in readme
