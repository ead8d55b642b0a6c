"""`allocsvc motion|plan FILE|- [--plot]` as real subprocesses; the carry-and-turn example."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np

from .cli_runner import run_cli

ROOT = Path(__file__).resolve().parents[1]
SAMPLES = {"samples": [{"t": 0, "pose": {}}, {"t": 1, "pose": {"position": [1, 0, 0]}}]}
MOTION = {"trajectory": SAMPLES, "arms": [{"name": "a", "grapple": {"position": [0, 0.2, 0]}}]}
PLAN = {
    "trajectory": {
        "waypoints": [
            {"t": 0, "pose": {}},
            {
                "t": 1,
                "pose": {
                    "position": [0.5, 0, 0.2],
                    "orientation": [0, 0, 0.3826834323650898, 0.9238795325112867],
                },
            },
            {
                "t": 2,
                "pose": {
                    "position": [1, 0, 0],
                    "orientation": [0, 0, 0.7071067811865476, 0.7071067811865476],
                },
            },
        ],
        "rate": 20,
    },
    "load": {"mass": 5.0, "inertia": [[0.1, 0, 0], [0, 0.1, 0], [0, 0, 0.1]]},
    "arms": [
        {"name": "left", "grapple": {"position": [0, 0.3, 0]}},
        {"name": "right", "base": {"position": [0, -1, 0]}, "grapple": {"position": [0, -0.3, 0]}},
    ],
}


def test_motion_object_array_and_json_lines() -> None:
    one = run_cli("motion", "-", stdin=json.dumps(MOTION).encode())
    assert one.returncode == 0, one.stderr
    reply = json.loads(one.stdout)
    assert [s["t"] for s in reply["arms"][0]["samples"]] == [0, 1]
    many = run_cli("motion", "-", stdin=json.dumps([MOTION, MOTION]).encode())
    assert many.returncode == 0 and len(json.loads(many.stdout)) == 2
    lines = (json.dumps(MOTION) + "\n" + json.dumps({"trajectory": {}}) + "\n").encode()
    mixed = run_cli("motion", "-", stdin=lines)
    assert mixed.returncode == 2  # one line failed, in place
    out = [json.loads(line) for line in mixed.stdout.splitlines()]
    assert "arms" in out[0] and out[1]["error"]["code"] == "invalid_request"
    assert out[1]["error"]["index"] == 1


def test_plan_from_a_file_and_a_whole_query_error(tmp_path: Path) -> None:
    request = tmp_path / "plan.json"
    request.write_text(json.dumps(PLAN))
    result = run_cli("plan", str(request))
    assert result.returncode == 0, result.stderr
    reply = json.loads(result.stdout)
    assert reply["status"] == "optimal" and reply["trajectory"]["count"] == 41
    lift = [sum(a["samples"][k]["wrench"]["force"][2] for a in reply["arms"]) for k in (0, 40)]
    assert np.allclose(lift, 5.0 * 9.81)  # at rest at both ends: the arms carry the weight
    bad = run_cli("plan", "-", stdin=json.dumps({**PLAN, "load": {"mass": 1}}).encode())
    assert bad.returncode == 1 and bad.stdout == b""
    assert json.loads(bad.stderr)["error"]["code"] == "invalid_request"


def _png_pixels(path: Path) -> Any:
    import matplotlib.image

    return matplotlib.image.imread(path)


def test_plan_plot_writes_a_non_trivial_png(tmp_path: Path) -> None:
    picture = tmp_path / "plan.png"
    result = run_cli("plan", "-", "--plot", str(picture), stdin=json.dumps(PLAN).encode())
    assert result.returncode == 0, result.stderr
    assert json.loads(result.stdout)["status"] == "optimal"  # the reply still goes to stdout
    data = picture.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20_000
    pixels = _png_pixels(picture)
    assert pixels.shape[0] > 300 and pixels.shape[1] > 1000
    assert float(np.std(pixels[..., :3])) > 0.05  # lines and text, not a blank canvas
    assert len(np.unique(pixels[..., :3].reshape(-1, 3), axis=0)) > 50


def test_plot_of_a_batch_draws_the_first_plan_and_a_failed_input_draws_nothing(
    tmp_path: Path,
) -> None:
    picture = tmp_path / "batch.png"
    result = run_cli("plan", "-", "--plot", str(picture), stdin=json.dumps([PLAN, PLAN]).encode())
    assert result.returncode == 0 and picture.exists()
    assert b"first of 2" in result.stderr
    nothing = tmp_path / "none.png"
    failed = run_cli("plan", "-", "--plot", str(nothing), stdin=b"{")
    assert failed.returncode == 1 and not nothing.exists()


def test_the_cli_does_not_import_matplotlib_unless_plotting() -> None:
    code = (
        "import sys, allocsvc.cli, allocsvc.cli.motion; allocsvc.cli.build_parser(); "
        "print('matplotlib' in sys.modules)"
    )
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT
    )
    assert result.stdout.strip() == "False"


def test_carry_and_turn_example_writes_the_readme_request_and_its_output_is_quoted(
    tmp_path: Path,
) -> None:
    sys.path.insert(0, str(ROOT / "examples"))
    try:
        import carry_and_turn
    finally:
        sys.path.remove(str(ROOT / "examples"))
    request_path, picture = tmp_path / "request.json", tmp_path / "carry.png"
    reply = carry_and_turn.main(request_path, picture)
    assert json.loads(request_path.read_text()) == json.loads(
        (ROOT / "examples" / "carry_and_turn.json").read_text()
    )  # the committed request is the example's
    assert reply["status"] == "optimal" and picture.stat().st_size > 20_000
    printed = subprocess.run(
        [sys.executable, str(ROOT / "examples" / "carry_and_turn.py")],
        capture_output=True,
        text=True,
        check=True,
        cwd=ROOT,
        timeout=120,
    ).stdout
    guide = (ROOT / "docs" / "cli.md").read_text(encoding="utf-8")
    assert "## Coordinated motion (eq. 1–5)" in guide
    assert printed in guide  # the guide quotes the real output
    assert "img/carry_and_turn.png" in guide and (ROOT / "docs/img/carry_and_turn.png").exists()
