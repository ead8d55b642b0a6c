"""The "Limits and friction" examples of docs/limits.md are the real output of `allocsvc solve`.

Compared as JSON, numbers to 1e-9 relative + 1e-9 absolute (the interior-point digits past
that may differ between machines), everything else exactly.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

REPO = Path(__file__).resolve().parents[2]


def _close(expected: Any, actual: Any, path: str = "") -> None:
    if isinstance(expected, dict):
        assert isinstance(actual, dict) and set(expected) == set(actual), path
        for key in expected:
            _close(expected[key], actual[key], f"{path}/{key}")
    elif isinstance(expected, list):
        assert isinstance(actual, list) and len(expected) == len(actual), path
        for index, (e, a) in enumerate(zip(expected, actual, strict=True)):
            _close(e, a, f"{path}/{index}")
    elif isinstance(expected, float) and not isinstance(expected, bool):
        assert math.isclose(expected, actual, rel_tol=1e-9, abs_tol=1e-9), (path, expected, actual)
    else:
        assert expected == actual, (path, expected, actual)


@pytest.mark.parametrize("example", ["friction_grasp.json", "friction_grasp_heavy.json"])
def test_readme_quotes_the_real_reply(example: str) -> None:
    result = subprocess.run(
        [sys.executable, "-m", "allocsvc.cli", "solve", str(REPO / "examples" / example)],
        capture_output=True,
        text=True,
        timeout=120,
        check=True,
        cwd=REPO,
    )
    readme = (REPO / "docs" / "limits.md").read_text(encoding="utf-8")
    prompt = f"$ allocsvc solve examples/{example}\n"
    assert prompt in readme
    quoted = readme.split(prompt, 1)[1].split("\n", 1)[0]
    _close(json.loads(quoted), json.loads(result.stdout))
    reply = json.loads(result.stdout)
    assert any(limits for limits in (a["limits"] for a in reply["active_limits"]))
