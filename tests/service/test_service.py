"""The real service in another process, queried from this one over Zenoh."""

from __future__ import annotations

import json
import sys
import threading
import time
from collections.abc import Callable
from typing import Any

import pytest
import zenoh

from allocsvc.client import Client, InvalidArgument, ServiceUnavailable
from allocsvc.errors import Infeasible, InvalidRequest, TooLarge, error_from_wire
from allocsvc.robots.models import MAX_ROBOT_JOINTS, MAX_URDF_BYTES

from ..vector_cases import assert_matches
from .conftest import REPO, RunningService, free_port, run_cli, subprocess_env

LOAD = {"mass": 10.0, "inertia": [[0.1, 0, 0], [0, 0.2, 0], [0, 0, 0.3]]}
ARMS = [
    {"name": "left", "grapple": {"position": [0.3, 0, 0]}},
    {"name": "right", "grapple": {"position": [-0.3, 0, 0]}},
]


def solve_request(**fields: Any) -> dict[str, Any]:
    """A valid two-arm solve request, with `fields` replacing or adding top-level fields."""
    request: dict[str, Any] = {"load": dict(LOAD), "arms": [dict(arm) for arm in ARMS]}
    request.update(fields)
    return request


def decompose_request(**fields: Any) -> dict[str, Any]:
    """A valid decompose request: both arms push 1 N against each other along x."""
    request: dict[str, Any] = {
        "load": {},
        "arms": [dict(arm) for arm in ARMS],
        "measured": [
            {"name": "left", "force": [-1.0, 0, 0], "torque": [0, 0, 0]},
            {"name": "right", "force": [1.0, 0, 0], "torque": [0, 0, 0]},
        ],
    }
    request.update(fields)
    return request


def raw_get(endpoint: str, key: str, payload: bytes, timeout: float = 20.0) -> list[zenoh.Reply]:
    """A generic Zenoh client that knows nothing of allocsvc: open, get, collect, close."""
    config = zenoh.Config()
    config.insert_json5("mode", json.dumps("client"))
    config.insert_json5("connect/endpoints", json.dumps([endpoint]))
    with zenoh.open(config) as session:
        return list(session.get(key, payload=payload, timeout=timeout))


# -- the three operations ------------------------------------------------------------------------


def test_solve_is_answered(client: Client) -> None:
    reply = client.solve(solve_request())
    assert reply["status"] == "optimal"
    assert [arm["name"] for arm in reply["arms"]] == ["left", "right"]
    # Symmetric grasp, equal costs: each arm carries half the weight (10 kg * 9.81 / 2).
    for arm in reply["arms"]:
        assert arm["force"][2] == pytest.approx(49.05, abs=1e-9)
    assert reply["residual"] < 1e-9


def test_decompose_is_answered(client: Client) -> None:
    reply = client.decompose(decompose_request())
    assert [arm["name"] for arm in reply["arms"]] == ["left", "right"]
    # A pure squeeze: no net wrench, all counter-active.
    for arm in reply["arms"]:
        assert max(abs(x) for x in arm["coactive"]["force"]) < 1e-9


def test_motion_and_plan_are_answered(client: Client) -> None:
    """A static load: each hand sits at its grapple; the plan carries half the weight each."""
    trajectory = {"samples": [{"t": 0.0, "pose": {}}, {"t": 0.5, "pose": {}}]}
    arms = solve_request()["arms"]
    motion = client.motion({"trajectory": trajectory, "arms": arms})
    assert [arm["name"] for arm in motion["arms"]] == ["left", "right"]
    for arm, request_arm in zip(motion["arms"], arms, strict=True):
        assert [s["t"] for s in arm["samples"]] == [0.0, 0.5]
        assert arm["samples"][0]["pose"]["position"] == pytest.approx(
            request_arm["grapple"]["position"], abs=1e-12
        )
    plan = client.plan({"trajectory": trajectory, "arms": arms, "load": solve_request()["load"]})
    assert plan["status"] == "optimal"
    for arm in plan["arms"]:
        assert arm["samples"][0]["wrench"]["force"][2] == pytest.approx(49.05, abs=1e-9)


def test_info_is_answered(client: Client, service: RunningService) -> None:
    info = client.info()
    assert info["name"] == "allocsvc" and info["schema_version"] == 1
    assert info["instance_id"] == service.instance_id
    assert info["prefix"] == "allocsvc"
    assert {"allocsvc/solve", "allocsvc/decompose", "allocsvc/info"} <= set(info["keys"])
    assert "daqp" in info["solvers"]


@pytest.mark.parametrize("request_id", ["tick-1042", 7, 0, -3, ""])
def test_id_is_echoed(client: Client, request_id: str | int) -> None:
    assert client.solve(solve_request(id=request_id))["id"] == request_id
    assert client.decompose(decompose_request(id=request_id))["id"] == request_id
    assert client.info({"id": request_id})["id"] == request_id


def test_no_id_no_id_in_reply(client: Client) -> None:
    assert "id" not in client.solve(solve_request())


def test_batch_with_a_bad_item_gets_a_per_item_error(client: Client) -> None:
    bad = solve_request(id="bad")
    bad["load"]["mass"] = -1
    replies = client.solve([solve_request(id="a"), bad, solve_request(id="c")])
    assert [reply.get("id") for reply in replies] == ["a", None, "c"]
    assert replies[0]["status"] == replies[2]["status"] == "optimal"
    error = replies[1]["error"]
    assert error["code"] == "invalid_request"
    assert error["index"] == 1
    assert error["path"] == "/load/mass"  # relative to the item
    typed = error_from_wire(replies[1])
    assert isinstance(typed, InvalidRequest) and typed.index == 1


def test_empty_batch_gets_an_empty_array(client: Client) -> None:
    assert client.solve([]) == []


# -- bad input: each with its code (and path), and the service keeps serving -------------------


def _bad(**fields: Any) -> bytes:
    return json.dumps(solve_request(**fields)).encode()


def _bad_load(**fields: Any) -> bytes:
    return _bad(load={**LOAD, **fields})


def _bad_arm0(**fields: Any) -> bytes:
    return _bad(arms=[{**ARMS[0], **fields}, ARMS[1]])


NOT_SYMMETRIC = [[1.0 if i == j else 0.0 for j in range(6)] for i in range(6)]
NOT_SYMMETRIC[0][1] = 1.0

BAD_INPUTS: list[tuple[str, str, bytes, str, str | None]] = [
    # (name, operation, payload, code, path or None if the path is not checked)
    ("empty payload", "solve", b"", "invalid_json", None),
    ("truncated JSON", "solve", b'{"load": {"mass": 1', "invalid_json", None),
    ("NaN", "solve", b'{"load": {"mass": NaN}}', "invalid_json", None),
    ("Infinity", "solve", b"Infinity", "invalid_json", None),
    ("not UTF-8", "solve", b"\xff\xfe{}", "invalid_json", None),
    ("plain text", "solve", b"hello", "invalid_json", None),
    ("a number", "solve", b"42", "invalid_request", ""),
    ("a string", "solve", b'"solve"', "invalid_request", ""),
    ("null", "solve", b"null", "invalid_request", ""),
    ("unknown field", "solve", _bad(colour="red"), "invalid_request", "/colour"),
    ("missing arms", "solve", json.dumps({"load": LOAD}).encode(), "invalid_request", "/arms"),
    ("mass 0", "solve", _bad_load(mass=0), "invalid_request", "/load/mass"),
    ("mass a string", "solve", _bad_load(mass="10"), "invalid_request", "/load/mass"),
    ("mass a boolean", "solve", _bad_load(mass=True), "invalid_request", "/load/mass"),
    ("com of 2", "solve", _bad_load(com=[0, 0]), "invalid_request", "/load/com"),
    (
        "inertia not SPD",
        "solve",
        _bad_load(inertia=[[0.1, 0, 0], [0, -0.2, 0], [0, 0, 0.3]]),
        "invalid_request",
        "/load/inertia",
    ),
    (
        "non-unit quaternion",
        "solve",
        _bad_load(pose={"position": [0, 0, 0], "orientation": [0, 0, 0, 2]}),
        "invalid_request",
        "/load/pose/orientation",
    ),
    ("duplicate arm", "solve", _bad(arms=[ARMS[0], ARMS[0]]), "invalid_request", "/arms/1/name"),
    (
        "grapple of 4",
        "solve",
        _bad_arm0(grapple={"position": [0, 0, 0, 0]}),
        "invalid_request",
        "/arms/0/grapple/position",
    ),
    (
        "cost not symmetric",
        "solve",
        _bad_arm0(cost={"matrix": NOT_SYMMETRIC}),
        "invalid_request",
        "/arms/0/cost/matrix",
    ),
    (
        "bad cost frame",
        "solve",
        _bad_arm0(cost_frame="world"),
        "invalid_request",
        "/arms/0/cost_frame",
    ),
    ("schema_version 2", "solve", _bad(schema_version=2), "unsupported_version", "/schema_version"),
    ("schema_version 0", "solve", _bad(schema_version=0), "invalid_request", "/schema_version"),
    ("id a float", "solve", _bad(id=1.5), "invalid_request", "/id"),
    (
        "unknown solver",
        "solve",
        _bad(options={"solver": "nosuch"}),
        "invalid_request",
        "/options/solver",
    ),
    (
        "unknown method",
        "solve",
        _bad(options={"method": "magic"}),
        "invalid_request",
        "/options/method",
    ),
    (
        "internal_wrench of 6",
        "solve",
        _bad(internal_wrench=[0] * 6),
        "invalid_request",
        "/internal_wrench",
    ),
    ("nested 40 deep", "solve", b"[" * 40 + b"]" * 40, "too_large", None),
    (
        "decompose without measured",
        "decompose",
        json.dumps({"load": {}, "arms": ARMS}).encode(),
        "invalid_request",
        "/measured",
    ),
    (
        "decompose unknown split",
        "decompose",
        json.dumps(decompose_request(split="diagonal")).encode(),
        "invalid_request",
        "/split",
    ),
    ("info unknown field", "info", b'{"verbose": true}', "invalid_request", "/verbose"),
    ("info not JSON", "info", b"{", "invalid_json", None),
]


def test_there_are_20_plus_kinds_of_bad_input() -> None:
    assert len({name for name, *_ in BAD_INPUTS}) >= 20
    assert {code for *_, code, _ in BAD_INPUTS} >= {
        "invalid_json",
        "invalid_request",
        "unsupported_version",
        "too_large",
    }


@pytest.mark.parametrize(
    ("operation", "payload", "code", "path"),
    [pytest.param(*case[1:], id=case[0]) for case in BAD_INPUTS],
)
def test_bad_input_gets_an_error_reply_and_the_service_still_answers(
    service: RunningService,
    client: Client,
    operation: str,
    payload: bytes,
    code: str,
    path: str | None,
) -> None:
    replies = raw_get(service.endpoint, f"allocsvc/{operation}", payload)
    assert len(replies) == 1
    error_reply = replies[0].err
    assert error_reply is not None, "expected reply_err"
    assert str(error_reply.encoding) == "application/json"
    body = json.loads(error_reply.payload.to_bytes())
    assert set(body) == {"error"}
    assert body["error"]["code"] == code, body
    assert "Traceback" not in body["error"]["message"]
    if path is not None:
        assert body["error"].get("path") == path, body
    assert client.solve(solve_request(id="after"))["status"] == "optimal"


def test_strict_infeasible_is_an_error_reply(client: Client) -> None:
    # 10 N of lift per arm cannot carry 98.1 N: infeasible; with strict it is an error reply.
    # (Cross-check off: this checks the service's error path; the shared vectors check the
    # default, cross-checked, answer to the same problem.)
    arms = [{**arm, "limits": {"force_max": [100, 100, 10]}} for arm in ARMS]
    options = {"cross_check": False}
    assert client.solve(solve_request(arms=arms, options=options))["status"] == "infeasible"
    with pytest.raises(Infeasible) as caught:
        client.solve(solve_request(arms=arms, options={**options, "strict": True}))
    assert caught.value.code == "infeasible"


def test_client_raises_typed_errors_with_path(client: Client) -> None:
    with pytest.raises(InvalidRequest) as caught:
        client.solve(solve_request(colour="red"))
    assert caught.value.code == "invalid_request"
    assert caught.value.path == "/colour"
    assert caught.value.index is None


# -- any Zenoh client --------------------------------------------------------------------------


def test_a_generic_zenoh_client_gets_json(service: RunningService) -> None:
    replies = raw_get(service.endpoint, "allocsvc/solve", json.dumps(solve_request(id=1)).encode())
    assert len(replies) == 1
    sample = replies[0].ok
    assert sample is not None
    assert str(sample.key_expr) == "allocsvc/solve"
    assert str(sample.encoding) == "application/json"
    reply = json.loads(sample.payload.to_bytes())
    assert reply["id"] == 1 and reply["status"] == "optimal"


def test_a_wildcard_query_is_finalised_by_every_queryable(service: RunningService) -> None:
    # ``allocsvc/*`` reaches solve, decompose and info with an empty payload: info answers,
    # solve and decompose refuse with invalid_json — and nobody waits for the timeout.
    started = time.monotonic()
    replies = raw_get(service.endpoint, "allocsvc/*", b"", timeout=30.0)
    assert time.monotonic() - started < 15.0
    answered = {}
    for reply in replies:
        if reply.ok is not None:
            answered[str(reply.ok.key_expr)] = "ok"
        else:
            assert reply.err is not None
            answered[json.loads(reply.err.payload.to_bytes())["error"]["code"]] = "err"
    assert answered.get("allocsvc/info") == "ok"
    assert "invalid_json" in answered


def test_liveliness_token_is_visible(service: RunningService, client: Client) -> None:
    config = zenoh.Config()
    config.insert_json5("mode", json.dumps("client"))
    config.insert_json5("connect/endpoints", json.dumps([service.endpoint]))
    with zenoh.open(config) as session:
        keys = [
            str(reply.ok.key_expr)
            for reply in session.liveliness().get("allocsvc/alive/**", timeout=5.0)
            if reply.ok is not None
        ]
    assert f"allocsvc/alive/{service.instance_id}" in keys
    assert service.instance_id in client.alive()


# -- cross-check defaults ----------------------------------------------------------------------


def test_a_lone_request_is_cross_checked_by_default(client: Client) -> None:
    check = client.solve(solve_request())["cross_check"]
    assert check["solver"] == "daqp"
    assert check["agrees"] is True
    assert check["max_abs_diff"] <= check.get("tolerance", 1e-6)


def test_batch_items_are_not_cross_checked_by_default(client: Client) -> None:
    replies = client.solve([solve_request(), solve_request()])
    assert all("cross_check" not in reply for reply in replies)
    assert all(reply["residual"] < 1e-9 for reply in replies)
    asked = client.solve([solve_request(options={"cross_check": True})])
    assert asked[0]["cross_check"]["agrees"] is True


def test_no_cross_check_flag(start_service: Callable[..., RunningService]) -> None:
    instance = start_service("--no-cross-check", "--no-warm-up")
    with instance.client() as client:
        assert "cross_check" not in client.solve(solve_request())
        forced = client.solve(solve_request(options={"cross_check": True}))
        assert forced["cross_check"]["agrees"] is True
        assert client.info()["cross_check_default"] is False


def test_no_warm_up_flag_serves_the_same_answers_interpreted(
    start_service: Callable[..., RunningService], client: Client
) -> None:
    """``--no-warm-up``: no kernel is loaded at start (no heap freeze follows), ``info`` says
    so, and the interpreted kernels answer what the warm shared instance answers."""
    instance = start_service("--no-warm-up", log_level="DEBUG")
    friction = solve_request(
        arms=[{**arm, "limits": {"friction": {"mu": 0.5, "model": "pyramid"}}} for arm in ARMS]
    )
    with instance.client() as cold:
        assert cold.info()["warm_up"] is False
        assert client.info()["warm_up"] is True
        for request in (solve_request(), friction, decompose_request()):
            operation = "decompose" if "measured" in request else "solve"
            compiled = getattr(client, operation)(request)
            assert len(compiled["arms"]) == 2
            # the shared vectors' rule: every number of the warm reply within 1e-9
            assert_matches(compiled, getattr(cold, operation)(request), 1e-9)
    # A stop waits for the warm-up threads, and a warm instance logs its heap freeze once they
    # are done (tests/service/test_heap_freeze.py): stopped, this one has logged none.
    assert instance.terminate() == 0
    assert any("allocsvc: stopped" in line for line in instance.lines)
    assert not any("objects frozen" in line for line in instance.lines)


def test_no_warm_up_is_refused_with_ros() -> None:
    """The ROS node's 1 kHz stream needs the compiled kernels: one error line, exit 1."""
    done = run_cli("serve", "--ros", "--no-warm-up", "--listen", f"tcp/127.0.0.1:{free_port()}")
    assert done.returncode == 1
    lines = done.stderr.decode().strip().splitlines()
    assert len(lines) == 1 and "--no-warm-up does not go with --ros" in lines[0], lines


# -- caps --------------------------------------------------------------------------------------


def test_caps_flags_give_too_large(start_service: Callable[..., RunningService]) -> None:
    instance = start_service(
        "--max-payload-bytes",
        "2000",
        "--max-batch",
        "3",
        "--max-arms",
        "2",
        "--max-depth",
        "8",
        "--no-warm-up",
    )
    with instance.client() as client:
        limits = client.info()["limits"]
        assert limits == {
            "max_payload_bytes": 2000,
            "max_arms": 2,
            "max_batch": 3,
            "max_depth": 8,
            "max_urdf_bytes": MAX_URDF_BYTES,
            "max_robot_joints": MAX_ROBOT_JOINTS,
            "max_columnar_problems": 1_000_000,
        }
        padded = solve_request(id="x" * 3000)
        with pytest.raises(TooLarge):
            client.solve(padded)
        with pytest.raises(TooLarge):
            client.solve([solve_request()] * 4)
        three_arms = solve_request(
            arms=[*ARMS, {"name": "third", "grapple": {"position": [0, 0.3, 0]}}]
        )
        with pytest.raises(TooLarge) as caught:
            client.solve(three_arms)
        assert caught.value.path == "/arms"
        with pytest.raises(TooLarge):
            client.query("solve", b"[" * 9 + b"]" * 9)
        assert len(client.solve([solve_request()] * 3)) == 3
        assert client.solve(solve_request())["status"] == "optimal"


# -- prefix, CLI, example ----------------------------------------------------------------------


def test_custom_prefix(start_service: Callable[..., RunningService]) -> None:
    instance = start_service("--no-warm-up", prefix="robots/cell1/alloc")
    assert "robots/cell1/alloc/**" in instance.ready_line
    with instance.client() as client:
        info = client.info()
        assert info["prefix"] == "robots/cell1/alloc"
        assert "robots/cell1/alloc/solve" in info["keys"]
        assert client.solve(solve_request())["status"] == "optimal"
        assert client.alive() == [instance.instance_id]
    replies = raw_get(instance.endpoint, "allocsvc/solve", json.dumps(solve_request()).encode())
    assert replies == []  # nothing under the default prefix there


def test_cli_query_and_info(service: RunningService, tmp_path: Any) -> None:
    request = tmp_path / "request.json"
    request.write_text(json.dumps(solve_request(id="cli")))
    result = run_cli("query", "solve", str(request), "--connect", service.endpoint)
    assert result.returncode == 0, result.stderr
    reply = json.loads(result.stdout)
    assert reply["id"] == "cli" and reply["status"] == "optimal"

    piped = run_cli(
        "query",
        "allocsvc/solve",
        "-",
        "--connect",
        service.endpoint,
        stdin=json.dumps(solve_request(id=3)).encode(),
    )
    assert piped.returncode == 0, piped.stderr
    assert json.loads(piped.stdout)["id"] == 3

    info = run_cli("info", "--connect", service.endpoint)
    assert info.returncode == 0, info.stderr
    assert json.loads(info.stdout)["instance_id"] == service.instance_id


def test_cli_query_error_goes_to_stderr(service: RunningService) -> None:
    result = run_cli("query", "solve", "-", "--connect", service.endpoint, stdin=b'{"load": {}}')
    assert result.returncode == 1
    assert result.stdout == b""
    assert json.loads(result.stderr)["error"]["path"] == "/arms"


def test_cli_query_partial_batch_exit_code(service: RunningService) -> None:
    batch = [solve_request(), {"load": {}}]
    result = run_cli(
        "query", "solve", "-", "--connect", service.endpoint, stdin=json.dumps(batch).encode()
    )
    assert result.returncode == 2
    items = json.loads(result.stdout)
    assert items[1]["error"]["index"] == 1


def test_cli_query_without_a_service(tmp_path: Any) -> None:
    result = run_cli("info", "--connect", f"tcp/127.0.0.1:{free_port()}", "--retries", "1")
    assert result.returncode == 3
    assert b"cannot connect" in result.stderr
    assert result.stdout == b""


@pytest.mark.parametrize("key", ["a//b", "allocsvc/solve/", "allocsvc/so?lve", "allocsvc/#"])
def test_invalid_key_is_refused_at_once_never_retried(service: RunningService, key: str) -> None:
    """A key that is no key expression is the caller's mistake: no query, no retry, no wait."""
    with service.client(timeout=30.0) as client:
        started = time.monotonic()
        with pytest.raises(InvalidArgument, match="invalid key expression") as raised:
            client.query(key, solve_request())
        assert time.monotonic() - started < 1.0
        assert raised.value.code == "invalid_argument"
        assert " at /" not in raised.value.message  # no source path of zenoh's build
        assert client.query("solve", solve_request())["status"] == "optimal"  # still usable


def test_cli_query_with_an_invalid_key(service: RunningService) -> None:
    result = run_cli(
        "query",
        "a//b",
        "-",
        "--connect",
        service.endpoint,
        "--retries",
        "4",
        stdin=json.dumps(solve_request()).encode(),
    )
    assert result.returncode == 1
    assert result.stdout == b""
    error = json.loads(result.stderr)["error"]
    assert error["code"] == "invalid_argument"
    assert "empty chunks are forbidden" in error["message"]


def test_client_without_a_service() -> None:
    with pytest.raises(ServiceUnavailable, match="cannot connect"):
        Client([f"tcp/127.0.0.1:{free_port()}"], connect_retries=1, retry_delay=0.05)


def test_client_timeout_is_service_unavailable(
    start_service: Callable[..., RunningService],
) -> None:
    instance = start_service()
    with instance.client(timeout=30.0) as client:
        batch = _batch_taking(client, 2.0)
        with pytest.raises(ServiceUnavailable, match="no reply from allocsvc/solve within"):
            client.solve(batch, timeout=0.2)
        # The service finishes that batch and goes on answering.
        assert client.solve(solve_request())["status"] == "optimal"


def test_client_batch_method(client: Client) -> None:
    replies = client.batch("solve", [solve_request(id=i) for i in range(5)])
    assert [reply["id"] for reply in replies] == list(range(5))


def test_client_no_service_on_the_key(client: Client) -> None:
    with pytest.raises(ServiceUnavailable, match="no allocsvc service answers"):
        client.query("no-such-operation", {})


def test_example_runs(service: RunningService) -> None:
    import subprocess

    result = subprocess.run(
        [
            sys.executable,
            str(REPO / "examples" / "solve_over_zenoh.py"),
            "--connect",
            service.endpoint,
        ],
        capture_output=True,
        text=True,
        timeout=120,
        env=subprocess_env(),
        check=False,
    )
    assert result.returncode == 0, result.stderr
    assert "left" in result.stdout and "right" in result.stdout
    assert "cross-check daqp agrees: True" in result.stdout


def test_demo_runs() -> None:
    result = run_cli("demo", "--listen", f"tcp/127.0.0.1:{free_port()}")
    assert result.returncode == 0, result.stderr
    text = result.stdout.decode()
    assert "# request to allocsvc/solve" in text and "# reply" in text
    reply = json.loads(text.split("# reply\n", 1)[1])
    assert reply["id"] == "demo-1" and reply["status"] == "optimal"
    assert reply["cross_check"]["agrees"] is True


# -- start-up and shutdown ---------------------------------------------------------------------


def test_port_in_use_is_a_clear_startup_error(service: RunningService) -> None:
    result = run_cli("serve", "--listen", service.endpoint, timeout=90)
    assert result.returncode != 0
    lines = result.stderr.decode().strip().splitlines()
    assert len(lines) == 1, lines
    assert "address already in use" in lines[0] and service.endpoint in lines[0]
    assert result.stdout == b""


def test_port_held_by_another_program(tmp_path: Any) -> None:
    import socket

    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        sock.listen()
        endpoint = f"tcp/127.0.0.1:{sock.getsockname()[1]}"
        result = run_cli("serve", "--listen", endpoint, timeout=90)
    assert result.returncode == 1
    assert result.stderr.decode().startswith("allocsvc: error: cannot listen on")


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--listen", "nonsense"], "Endpoints must be of the form"),
        (["--config", "/nonexistent/zenoh.json5"], "invalid Zenoh config file"),
        (["--prefix", "allocsvc/*"], "invalid prefix"),
    ],
)
def test_bad_startup_arguments(args: list[str], message: str) -> None:
    result = run_cli("serve", *args, timeout=90)
    assert result.returncode == 1
    assert message in result.stderr.decode()
    assert len(result.stderr.decode().strip().splitlines()) == 1


def test_config_file(start_service: Callable[..., RunningService], tmp_path: Any) -> None:
    port = free_port()
    config = tmp_path / "zenoh.json5"
    config.write_text(
        "{ mode: 'peer', // JSON5: comments and single quotes\n"
        f"  listen: {{ endpoints: ['tcp/127.0.0.1:{port}'] }},\n"
        "  scouting: { multicast: { enabled: false } } }\n"
    )
    # --listen (the fixture's) overrides the file's
    instance = start_service("--config", str(config), "--no-warm-up")
    assert instance.endpoint in instance.ready_line
    with instance.client() as client:
        assert client.info()["instance_id"] == instance.instance_id


def _batch_taking(client: Client, seconds: float) -> list[dict[str, Any]]:
    """A batch that takes about `seconds` to serve on this machine (measured, not guessed), within
    the service's caps.

    Its items carry slack force limits, so each is checked against its limits after the closed
    form (slower per item than a plain request), and a batch of a few seconds stays well below
    the payload cap.
    """
    arms = [{**arm, "limits": {"force_max": [1000.0, 1000.0, 1000.0]}} for arm in ARMS]
    item = solve_request(arms=arms)
    probe = [item] * 1000
    client.solve(probe)  # the first batches may meet the kernel's warm-up
    times = []
    for _ in range(3):  # the fastest of three: a hiccup must not shrink the batch
        started = time.monotonic()
        client.solve(probe)
        times.append(time.monotonic() - started)
    per_item = min(times) / len(probe)
    caps = client.info()["limits"]
    item_bytes = len(json.dumps(item, separators=(",", ":")).encode()) + 1
    fits = min(caps["max_batch"], (caps["max_payload_bytes"] - 2) // item_bytes)
    return [item] * min(fits, max(2000, int(seconds / per_item)))


def test_sigterm_finishes_the_query_in_flight(
    start_service: Callable[..., RunningService],
) -> None:
    """A batch (served by the pool, not on its queryable's thread) that is in flight at SIGTERM."""
    instance = start_service(log_level="DEBUG")
    with instance.client(timeout=120.0) as client:
        batch = _batch_taking(client, 3.0)
        size = len(json.dumps(batch, separators=(",", ":")).encode())
        result: dict[str, Any] = {}

        def send() -> None:
            try:
                result["reply"] = client.solve(batch)
            except Exception as exc:  # noqa: BLE001 — reported by the assertion below
                result["error"] = exc
            result["at"] = time.monotonic()

        sent = time.monotonic()
        sender = threading.Thread(target=send)
        sender.start()
        # The service logs each query as it starts serving it (at DEBUG): wait for this one.
        instance.wait_for_line(f"query on allocsvc/solve: {size} bytes")
        signalled = time.monotonic()
        code = instance.terminate()
        sender.join(120)
    assert "error" not in result, result.get("error")
    assert len(result["reply"]) == len(batch)
    assert all(item["status"] == "optimal" for item in result["reply"])
    # It really was in flight when SIGTERM came (a batch of ~3 s, signalled as it started).
    assert result["at"] > signalled, (len(batch), result["at"] - sent)
    assert code == 0, instance.lines
    assert instance.stdout() == b""
    assert instance.lines[-1].strip() == "allocsvc: stopped", instance.lines


def test_sigint_also_stops_cleanly(start_service: Callable[..., RunningService]) -> None:
    import signal

    instance = start_service("--no-warm-up")
    with instance.client() as client:
        assert client.solve(solve_request())["status"] == "optimal"
    instance.process.send_signal(signal.SIGINT)
    assert instance.process.wait(60) == 0
    assert instance.stdout() == b""


def test_layering_service_is_the_only_server_module_importing_zenoh() -> None:
    import subprocess

    code = (
        "import sys; import allocsvc.cli, allocsvc.cli.serve, allocsvc.cli.query, "
        "allocsvc.codec.operations, allocsvc.codec.dispatch; print('zenoh' in sys.modules)"
    )
    result = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        timeout=120,
        env=subprocess_env(),
        check=True,
    )
    assert result.stdout.strip() == "False"


# -- the docs tell the truth ------------------------------------------------------------------


def _doc_section(title: str, document: str) -> str:
    text = (REPO / document).read_text(encoding="utf-8")
    start = text.index(f"## {title}")
    end = text.find("\n## ", start + 1)
    return text[start : end if end != -1 else len(text)]


def _code_blocks(section: str, language: str) -> list[str]:
    parts = section.split(f"```{language}\n")[1:]
    return [part.split("```", 1)[0] for part in parts]


def test_readme_wire_example_is_what_the_service_answers(client: Client) -> None:
    request, reply, error, batch = (
        json.loads(block)
        for block in _code_blocks(_doc_section("Wire contract by example", "docs/wire.md"), "json")
    )
    assert_matches(reply, client.solve(request), 1e-6)
    bad = solve_request(id=7)
    bad["load"]["mass"] = -1
    with pytest.raises(InvalidRequest) as caught:
        client.solve(bad)
    assert caught.value.to_wire() == error
    assert_matches(
        batch, client.solve([batch_item(batch[0]["id"], 1.0), batch_item("b", -1.0)]), 1e-9
    )


def batch_item(request_id: str, mass: float) -> dict[str, Any]:
    """An item of the wire guide's batch: one arm at the CoM of a 1 kg load (or a bad mass)."""
    return {
        "id": request_id,
        "load": {"mass": mass, "inertia": [[0.01, 0, 0], [0, 0.01, 0], [0, 0, 0.01]]},
        "arms": [{"name": "solo", "grapple": {"position": [0, 0, 0]}}],
    }


def test_readme_python_snippet_is_copied_from_the_example() -> None:
    example = (REPO / "examples" / "solve_over_zenoh.py").read_text(encoding="utf-8")
    snippet = _code_blocks(_doc_section("Query it", "docs/service.md"), "python")[1]
    for line in snippet.strip().splitlines():
        assert line.strip() in example, line
