"""The worked example runs, tells its story, and its JSON file is the request it builds."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "examples" / "two_ur5_carry.py"


def _run(*arguments: str) -> str:
    result = subprocess.run(
        [sys.executable, str(EXAMPLE), *arguments],
        capture_output=True,
        text=True,
        timeout=300,
        check=True,
    )
    return result.stdout


def test_one_ur5_cannot_lift_the_box_and_two_saturate_their_wrists_on_the_way() -> None:
    output = _run()
    lines = output.splitlines()
    assert lines[0].startswith("one UR5 alone: infeasible (without its limits it would need")
    assert float(lines[0].split("need ")[1].split("x")[0]) > 1.0
    assert lines[1] == "two UR5s: plan optimal, feasible True"
    saturated = [line for line in lines if "effort:wrist" in line]
    assert saturated, "the wrists must reach their limit somewhere"
    assert all(" 1.000 / 1.000" in line for line in saturated)
    assert lines[-1].startswith("the left wrist is at its limit from t = ")
    docs = (ROOT / "docs" / "robots.md").read_text(encoding="utf-8")
    assert "$ python examples/two_ur5_carry.py\n" + output in docs  # the docs quote it


def test_the_json_file_is_the_request_the_example_builds() -> None:
    shipped = json.loads((ROOT / "examples" / "two_ur5_carry.json").read_text(encoding="utf-8"))
    assert shipped == json.loads(_run("--request"))


def test_the_cli_plots_the_effort_ratios(tmp_path: Path) -> None:
    pytest.importorskip("matplotlib")
    image = tmp_path / "carry.png"
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "allocsvc.cli",
            "plan",
            str(ROOT / "examples" / "two_ur5_carry.json"),
            "--plot",
            str(image),
        ],
        capture_output=True,
        text=True,
        timeout=300,
        check=True,
    )
    reply = json.loads(result.stdout)
    assert reply["status"] == "optimal" and reply["feasibility"]["feasible"] is True
    ratios = [s["effort_ratio"] for s in reply["arms"][0]["samples"]]
    assert max(ratios) == pytest.approx(1.0, abs=1e-6)
    assert image.stat().st_size > 10_000
