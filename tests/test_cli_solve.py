"""`allocsvc solve FILE|-` as a real subprocess: object, array, JSON Lines, exit codes."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from .cli_runner import run_cli

BOX = {
    "load": {"mass": 10.0, "inertia": [[0.2, 0, 0], [0, 0.3, 0], [0, 0, 0.4]]},
    "arms": [
        {"name": "left", "grapple": {"position": [0.3, 0, 0]}},
        {"name": "right", "grapple": {"position": [-0.3, 0, 0]}},
    ],
}


def _lifts(reply: dict[str, Any]) -> list[float]:
    return [arm["force"][2] for arm in reply["arms"]]


def test_one_object_in_one_object_out() -> None:
    result = run_cli("solve", "-", stdin=json.dumps(BOX).encode())
    assert result.returncode == 0, result.stderr
    reply = json.loads(result.stdout)
    assert reply["status"] == "optimal" and reply["method"] == "closed_form"
    assert _lifts(reply) == pytest.approx([49.05, 49.05], abs=1e-12)
    assert "cross_check" not in reply  # the CLI reports residuals, not cross-checks, by default


def test_cross_check_flag() -> None:
    result = run_cli("solve", "--cross-check", "-", stdin=json.dumps(BOX).encode())
    reply = json.loads(result.stdout)
    assert reply["cross_check"]["agrees"] is True


def test_file_argument(tmp_path: Path) -> None:
    path = tmp_path / "box.json"
    path.write_text(json.dumps(BOX))
    result = run_cli("solve", str(path))
    assert result.returncode == 0
    assert json.loads(result.stdout)["residual"] < 1e-12


def test_array_in_array_out_with_a_bad_item() -> None:
    bad = {**BOX, "colour": "red"}
    result = run_cli("solve", "-", stdin=json.dumps([BOX, bad, {**BOX, "id": 3}]).encode())
    assert result.returncode == 2  # served, but one item failed
    replies = json.loads(result.stdout)
    assert len(replies) == 3
    assert replies[1] == {
        "error": {
            "code": "invalid_request",
            "message": replies[1]["error"]["message"],
            "path": "/colour",
            "index": 1,
        }
    }
    assert replies[2]["id"] == 3 and _lifts(replies[2]) == pytest.approx([49.05, 49.05])


def test_json_lines_one_line_out_per_line_in() -> None:
    lines = [json.dumps({**BOX, "id": i}) for i in range(3)]
    lines.insert(1, "{not json")
    result = run_cli("solve", "-", stdin=("\n".join(lines) + "\n").encode())
    assert result.returncode == 2
    out = [json.loads(line) for line in result.stdout.splitlines()]
    assert len(out) == 4
    assert out[1]["error"]["code"] == "invalid_json" and out[1]["error"]["index"] == 1
    assert [o.get("id") for o in out] == [0, None, 1, 2]


def test_unreadable_input_is_a_json_error_on_stderr() -> None:
    result = run_cli("solve", "-", stdin=b"this is not json")
    assert result.returncode == 1
    assert result.stdout == b""
    assert json.loads(result.stderr.splitlines()[-1])["error"]["code"] == "invalid_json"


def test_single_bad_request_fails_with_its_error() -> None:
    result = run_cli("solve", "-", stdin=json.dumps({**BOX, "arms": []}).encode())
    assert result.returncode == 1
    error = json.loads(result.stderr.splitlines()[-1])["error"]
    assert error["code"] == "invalid_request" and error["path"] == "/arms"


def test_missing_file() -> None:
    result = run_cli("solve", "/nonexistent/problem.json")
    assert result.returncode == 1
    assert "cannot read" in json.loads(result.stderr.splitlines()[-1])["error"]["message"]


def test_decompose_subcommand() -> None:
    request = {
        "load": {},
        "arms": BOX["arms"],
        "measured": [
            {"name": "left", "force": [-5, 0, 49.05], "torque": [0, 0, 0]},
            {"name": "right", "force": [5, 0, 49.05], "torque": [0, 0, 0]},
        ],
    }
    result = run_cli("decompose", "-", stdin=json.dumps(request).encode())
    assert result.returncode == 0, result.stderr
    reply = json.loads(result.stdout)
    left = reply["arms"][0]
    assert left["counteractive"]["force"] == pytest.approx([-5, 0, 0], abs=1e-12)
    assert left["coactive"]["force"] == pytest.approx([0, 0, 49.05], abs=1e-12)


def test_long_json_lines_are_solved_in_chunks_and_keep_every_line_in_place() -> None:
    """5000 lines (in chunks of `LINES_PER_CHUNK`, each solved together): replies in order,
    bad lines as errors at their own index, answers equal to the oracle's."""
    from .oracle import oracle

    requests: list[Any] = [
        {**BOX, "id": i, "required_wrench": {"force": [0, 0, 10 + i % 7], "torque": [0, 0, 0]}}
        for i in range(5000)
    ]
    lines = [json.dumps(r) for r in requests]
    lines[10] = "{not json"
    lines[4100] = json.dumps({**BOX, "id": 4100, "colour": "red"})  # refused: unknown field
    lines[4200] = ""  # blank: no output line
    result = run_cli("solve", "-", stdin=("\n".join(lines) + "\n").encode())
    assert result.returncode == 2
    out = [json.loads(line) for line in result.stdout.splitlines()]
    assert len(out) == 4999
    assert out[10]["error"] == {**out[10]["error"], "code": "invalid_json", "index": 10}
    assert out[4100]["error"]["code"] == "invalid_request"
    assert out[4100]["error"]["index"] == 4100 and out[4100]["error"]["path"] == "/colour"
    kept = [i for i in range(5000) if i not in (10, 4100, 4200)]
    assert [o.get("id") for o in out if "error" not in o] == kept
    for index in (0, 11, 4099, 4201, 4999):
        expected = oracle(requests[index])
        got = next(o for o in out if o.get("id") == index)
        assert got["status"] == "optimal"
        wrenches = np.array([arm["force"] + arm["torque"] for arm in got["arms"]])
        assert np.max(np.abs(wrenches - expected.closed.wrenches)) <= 1e-12 * expected.scale


def test_json_lines_chunks_meet_the_kernel_once(monkeypatch: pytest.MonkeyPatch) -> None:
    """In-process, with a spy on the real kernel: each chunk's valid lines are one kernel call."""
    import io

    from allocsvc.cli import batch
    from allocsvc.cli.batch import run_lines
    from allocsvc.codec import solve as solve_codec
    from allocsvc.codec.operations import OperationContext

    kernel_calls: list[int] = []
    real = solve_codec.solve_packed

    def spy(loads: Any, arms: Any, arm_start: Any) -> Any:
        kernel_calls.append(len(loads))
        return real(loads, arms, arm_start)

    monkeypatch.setattr(solve_codec, "solve_packed", spy)
    monkeypatch.setattr(batch, "LINES_PER_CHUNK", 512)  # three chunks
    lines = [json.dumps({**BOX, "id": i}).encode() for i in range(1500)]
    lines[3] = b"[1, 2"
    sink = io.BytesIO()
    code = run_lines("solve", lines, OperationContext(single=True), sink)
    assert code == 2
    assert kernel_calls == [511, 512, 476]  # line 3 is not JSON
    assert len(sink.getvalue().splitlines()) == 1500


def test_json_lines_keep_the_nesting_cap_for_every_operation() -> None:
    """A line nests like a payload: too deep is too_large, whichever the operation."""
    import io

    from allocsvc.cli.batch import run_lines
    from allocsvc.codec.caps import Caps
    from allocsvc.codec.operations import OperationContext

    deep = b'{"x":' + b"[" * 40 + b"]" * 40 + b"}"
    for operation in ("decompose", "solve", "motion"):
        sink = io.BytesIO()
        run_lines(operation, [deep], OperationContext(single=True), sink)
        assert json.loads(sink.getvalue())["error"]["code"] == "too_large", operation
    # A cap below what a valid request nests: every line is walked.
    sink = io.BytesIO()
    shallow = OperationContext(single=True, caps=Caps(max_depth=4))
    run_lines("solve", [json.dumps(BOX).encode()], shallow, sink)
    assert json.loads(sink.getvalue())["error"]["code"] == "too_large"
