"""docs/performance.md quotes `examples/fast_paths.py` and its real output."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_readme_quotes_the_fast_paths_example_and_its_output() -> None:
    example = ROOT / "examples" / "fast_paths.py"
    result = subprocess.run(
        [sys.executable, str(example)], capture_output=True, text=True, timeout=300, check=True
    )
    section = (ROOT / "docs" / "performance.md").read_text(encoding="utf-8")
    assert result.stdout in section
    code = example.read_text(encoding="utf-8").split('"""', 2)[2].strip()
    assert code in section
