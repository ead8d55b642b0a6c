"""The README's test command is the one CI runs, and it runs the suite on both cores.

README.md names the test command in its set-up section; `.ci/run` must end by running exactly
that command, so that what a user is told to run and what CI runs cannot drift apart.
"""

from __future__ import annotations

import re
import shlex
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def readme_test_command() -> str:
    """The command of README.md's "The test command itself ... is `...`" sentence."""
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    found = re.findall(r"The test command itself \([^)]*\) is `([^`]+)`", text)
    assert len(found) == 1, "README.md: one sentence naming the test command"
    return str(found[0])


def test_ci_runs_the_readme_test_command() -> None:
    lines = (ROOT / ".ci" / "run").read_text(encoding="utf-8").splitlines()
    commands = [
        line.strip() for line in lines if line.strip() and not line.lstrip().startswith("#")
    ]
    assert commands[-1] == readme_test_command()


def test_the_test_command_runs_on_both_cores() -> None:
    words = shlex.split(readme_test_command())
    assert words[:3] == ["python3", "-m", "pytest"]
    assert "-n" in words and words[words.index("-n") + 1] == "2", words
