"""The clients in other languages against a real service (and a real zenohd), as programs.

A service is started on a free loopback port (``python -m allocsvc serve --listen ...``), then
every client runs against it: the Rust CLI and vector runner, the C API test and C vector runner
(both over liballocsvc.so), and, through a zenohd started on free ports with the REST and
remote-api plugins, HTTP and the TypeScript client (node:test). The builds come from
``clients/build.sh`` (a no-op when its caches under ``$ALLOCSVC_CACHE`` are current; .ci/run runs
it first). A test is skipped only when the toolchain it needs is not installed; a toolchain that
is there but fails to build fails the test.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import signal
import socket
import subprocess
import threading
import time
import urllib.request
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
import zenoh

from allocsvc.codec.operations import OPERATIONS

from ..service.conftest import RunningService
from ..vector_cases import load_cases
from .http_vectors import rest_get, run, unwrap

ROOT = Path(__file__).resolve().parents[2]
BUILD = ROOT / "clients" / "build.sh"
ROUTER = ROOT / "deploy" / "router.sh"
VECTORS = ROOT / "schemas" / "vectors"

# A cold build (no cache) of the router takes tens of minutes on 2 cores; .ci/run builds first.
pytestmark = pytest.mark.timeout(3600)

SUMMARY = re.compile(r"^[\s#]*(\w+): (\d+) passed, (\d+) failed(?:, (\d+) skipped)?$", re.MULTILINE)


def execute(args: list[str], **kwargs: Any) -> subprocess.CompletedProcess[str]:
    """Run a program, capturing text output; the caller checks the return code."""
    return subprocess.run(args, capture_output=True, text=True, check=False, **kwargs)


def served_case_count() -> int:
    """Vector cases whose key this build serves (the others are skipped by every runner)."""
    return sum(1 for case in load_cases() if case.key in OPERATIONS)


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def paths() -> dict[str, str]:
    out = subprocess.run(["bash", str(BUILD), "paths"], capture_output=True, text=True, check=True)
    return dict(line.split("=", 1) for line in out.stdout.splitlines() if "=" in line)


def need(tools: list[str], step: str, artefacts: list[str]) -> dict[str, str]:
    """The paths of `step`'s build; skip only if a tool is missing.

    Built artefacts are used as they are (.ci/run runs clients/build.sh first, which rebuilds
    what changed). Missing ones are built here under CI (CI=true) or with
    ALLOCSVC_BUILD_CLIENTS=1; elsewhere the test is skipped with the command to run, so that a
    plain `pytest` on a shared machine never starts a multi-minute cargo build by surprise.
    """
    missing = [tool for tool in tools if shutil.which(tool) is None]
    if missing:
        pytest.skip(f"toolchain not installed: {', '.join(missing)} (needed for {step})")
    found = paths()
    absent = [found[name] for name in artefacts if not Path(found[name]).exists()]
    if absent:
        if os.environ.get("CI") != "true" and os.environ.get("ALLOCSVC_BUILD_CLIENTS") != "1":
            pytest.skip(
                f"{step} not built yet ({absent[0]} missing): run `bash clients/build.sh {step}` "
                "(CI builds it; ALLOCSVC_BUILD_CLIENTS=1 builds it here)"
            )
        build = execute(["bash", str(BUILD), step])
        assert build.returncode == 0, f"clients/build.sh {step} failed:\n{build.stderr[-4000:]}"
        for name in artefacts:
            assert Path(found[name]).exists(), f"{found[name]} missing after building {step}"
    return found


def summary_of(output: str, label: str) -> tuple[int, int, int]:
    lines = [m for m in SUMMARY.finditer(output) if m.group(1) == label]
    assert lines, f"no '{label}: N passed, M failed' line in:\n{output[-3000:]}"
    last = lines[-1]
    return int(last.group(2)), int(last.group(3)), int(last.group(4) or 0)


def assert_all_vectors_pass(output: str, label: str) -> None:
    passed, failed, _ = summary_of(output, label)
    failures = "\n".join(line for line in output.splitlines() if line.startswith("FAIL"))
    assert failed == 0, f"{label}: {failed} failed\n{failures}"
    assert passed == served_case_count(), f"{label}: {passed} passed of {served_case_count()}"


class Process:
    """A child process whose stderr is drained in a thread (kept for failure messages)."""

    def __init__(self, args: list[str], ready: str, timeout: float = 90.0) -> None:
        self.lines: list[str] = []
        self.proc = subprocess.Popen(
            args,
            cwd=ROOT,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            text=True,
        )
        self.ready = threading.Event()
        threading.Thread(target=self._drain, args=(ready,), daemon=True).start()
        if not self.ready.wait(timeout) or self.proc.poll() is not None:
            self.stop()
            raise AssertionError(f"{args} did not get ready:\n" + "".join(self.lines[-30:]))

    def _drain(self, ready: str) -> None:
        assert self.proc.stderr is not None
        for line in self.proc.stderr:
            self.lines.append(line)
            if ready in line:
                self.ready.set()
        self.ready.set()  # exited

    def stop(self) -> None:
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(15)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()


@pytest.fixture(scope="module")
def service(service: RunningService) -> str:
    """The endpoint of the session's shared allocsvc instance (tests/conftest.py's `service`,
    a real ``allocsvc serve`` on a free loopback port)."""
    return service.endpoint


@pytest.fixture(scope="module")
def router(service: str, tmp_path_factory: pytest.TempPathFactory) -> Iterator[dict[str, str]]:
    """zenohd with both plugins on free loopback ports, connected to the service."""
    found = need(["cargo", "curl"], "router", ["ZENOHD"])
    tmp = tmp_path_factory.mktemp("router")
    env = {
        **os.environ,
        "ZENOHD": found["ZENOHD"],
        "ZENOH_PLUGIN_DIR": found["PLUGIN_DIR"],
        "ROUTER_ZENOH": f"tcp/127.0.0.1:{free_port()}",
        "ROUTER_REST": f"127.0.0.1:{free_port()}",
        "ROUTER_WS": f"127.0.0.1:{free_port()}",
        "ROUTER_CONNECT": service,
        "ROUTER_PIDFILE": str(tmp / "router.pid"),
        "ROUTER_LOG": str(tmp / "router.log"),
    }
    start = execute(["bash", str(ROUTER), "start"], env=env)
    assert start.returncode == 0, f"router.sh start failed:\n{start.stderr[-4000:]}"
    pid = start.stdout.strip()
    try:
        base = f"http://{env['ROUTER_REST']}"
        deadline = time.monotonic() + 30
        while True:  # the service's queryables reach the router just after the connection
            try:
                if unwrap(rest_get(base, "allocsvc/info", b"{}"))[0]:
                    break
            except (LookupError, OSError):
                pass
            assert time.monotonic() < deadline, (tmp / "router.log").read_text()[-4000:]
            time.sleep(0.2)
        yield env
    finally:
        subprocess.run(["bash", str(ROUTER), "stop", pid], env=env, check=False)


SOLVE = {
    "id": "c-1",
    "load": {"mass": 10, "inertia": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]},
    "arms": [
        {"name": "a", "grapple": {}, "cost": {"weight": 1}},
        {"name": "b", "grapple": {}, "cost": {"weight": 2}},
    ],
}


# -- Rust ---------------------------------------------------------------------------------------


def test_rust_cli_prints_the_reply_and_the_error_json(service: str) -> None:
    found = need(["cargo"], "rust", ["ALLOCSVC_QUERY"])
    query = [found["ALLOCSVC_QUERY"], "--connect", service, "solve"]
    ok = execute(query, input=json.dumps(SOLVE), timeout=60)
    assert ok.returncode == 0, ok.stderr
    reply = json.loads(ok.stdout)
    assert reply["id"] == "c-1" and reply["status"] == "optimal"
    assert abs(reply["arms"][0]["force"][2] - 98.1 * 2 / 3) < 1e-9
    bad = execute(query, input='{"load": ', timeout=60)
    assert bad.returncode == 1
    assert json.loads(bad.stdout)["error"]["code"] == "invalid_json"
    none = execute(
        [found["ALLOCSVC_QUERY"], "--connect", service, "--retries", "0", "no_such_key"],
        input="{}",
        timeout=60,
    )
    assert none.returncode == 3
    assert json.loads(none.stdout)["error"]["code"] == "no_service"


# Keys that are not key expressions, and what Zenoh's rule says about each.
INVALID_KEYS = {
    "a//b": "empty chunks are forbidden",
    "allocsvc/solve?x=1": "forbidden characters",
    "allocsvc/": "trailing slashes",
}


def assert_plain_text(message: str) -> None:
    """An error text for users: no Rust Debug output, no source paths of the cargo registry."""
    for leak in (".rs:", "/.cargo/", "registry/src", "Json5Err", "Message {", "Some(", "Single("):
        assert leak not in message, f"{leak!r} in {message!r}"


def test_rust_cli_refuses_invalid_keys_at_once_and_never_retries(service: str) -> None:
    found = need(["cargo"], "rust", ["ALLOCSVC_QUERY"])
    for key, rule in INVALID_KEYS.items():
        started = time.monotonic()
        # With 4 retries a retried failure sleeps 0.1 + 0.2 + 0.4 + 0.8 s between attempts.
        run_ = execute(
            [found["ALLOCSVC_QUERY"], "--connect", service, "--retries", "4", key],
            input="{}",
            timeout=60,
        )
        elapsed = time.monotonic() - started
        assert run_.returncode == 2, (key, run_.stdout, run_.stderr)
        error = json.loads(run_.stdout)["error"]
        assert error["code"] == "invalid_argument", error
        assert rule in error["message"] and json.dumps(key) in error["message"], error
        assert_plain_text(error["message"])
        assert elapsed < 1.5, f"{key}: {elapsed:.2f} s, as if retried with back-off"


def test_rust_cli_says_what_is_wrong_with_an_endpoint(service: str) -> None:
    found = need(["cargo"], "rust", ["ALLOCSVC_QUERY"])
    for endpoint, says, exit_code in [
        ("foo", "expected <protocol>/<address>", 2),
        ("udp/127.0.0.1:7447", 'protocol "udp" is not built into this client', 2),
        ("tcp/127.0.0.1", "expected <host>:<port>", 2),
        (f"tcp/127.0.0.1:{free_port()}", "nothing answered there", 4),
    ]:
        run_ = execute(
            [found["ALLOCSVC_QUERY"], "--connect", endpoint, "--retries", "0", "info"],
            input="{}",
            timeout=60,
        )
        assert run_.returncode == exit_code, (endpoint, run_.stdout, run_.stderr)
        error = json.loads(run_.stdout)["error"]
        assert says in error["message"], error
        assert_plain_text(error["message"])
        assert_plain_text(run_.stderr)


def test_rust_examples_blocking_and_async(service: str) -> None:
    found = need(["cargo"], "rust", ["ALLOCSVC_QUERY"])
    examples = Path(found["RUST_BIN"]) / "examples"
    blocking = execute([str(examples / "solve"), service], timeout=60)
    assert blocking.returncode == 0, blocking.stdout + blocking.stderr
    # Two arms at +-0.3 m on the x axis share 10 kg at rest: 49.05 N up each.
    lines = blocking.stdout.splitlines()
    assert lines[0].startswith("left force [") and "49.05" in lines[0], blocking.stdout
    assert lines[-1] == "status optimal by closed_form", blocking.stdout
    asynchronous = execute([str(examples / "solve_async"), service], timeout=60)
    assert asynchronous.returncode == 0, asynchronous.stdout + asynchronous.stderr
    out = asynchronous.stdout.splitlines()
    assert out[0].startswith("allocsvc ") and "allocsvc/solve" in out[0], out
    assert out[1:] == [
        "5 kg: left lifts 24.525 N",
        "10 kg: left lifts 49.050 N",
        "20 kg: left lifts 98.100 N",
    ], out


def test_rust_vectors(service: str) -> None:
    found = need(["cargo"], "rust", ["ALLOCSVC_VECTORS_BIN"])
    run_ = execute(
        [found["ALLOCSVC_VECTORS_BIN"], "--connect", service, "--dir", str(VECTORS)],
        timeout=600,
    )
    assert_all_vectors_pass(run_.stdout, "rust")
    assert run_.returncode == 0, run_.stderr


def test_rust_unit_tests_and_live_tests_blocking_and_async(service: str) -> None:
    need(["cargo"], "rust", ["ALLOCSVC_VECTORS_BIN"])
    target = paths()["RUST_BIN"].rsplit("/", 1)[0]
    # The crate's own tests and the vector runner's (the matching rule), in the cached copy of
    # the workspace that clients/build.sh builds.
    workspace = str(ROOT / "clients" / "cargo-workspace.sh")
    packages = ["-p", "allocsvc-client", "-p", "allocsvc-conformance", "--lib", "--bins"]
    test = execute(
        [workspace, "test", "--release", "--locked", *packages],
        env={
            **os.environ,
            "CARGO_TARGET_DIR": target,
            "ALLOCSVC_VECTORS": str(VECTORS),
            "ALLOCSVC_CONNECT": service,
        },
        timeout=3000,
    )
    assert test.returncode == 0, test.stdout[-3000:] + test.stderr[-3000:]
    results = re.findall(r"test result: ok\. (\d+) passed; 0 failed", test.stdout)
    # The client's library tests and the vector runner's binary tests (allocsvc-query has none).
    assert len([n for n in results if int(n) > 0]) >= 2, test.stdout
    for live in (
        "blocking_invalid_keys_are_refused_at_once",
        "async_solve_and_invalid_keys",
        "async_open_says_what_is_wrong_with_an_endpoint",
        "columnar_solve_and_refusals",
    ):
        assert f"test live_tests::{live} ... ok" in test.stdout, test.stdout


# -- C ------------------------------------------------------------------------------------------


NUL_REPLY = b'{"a": "\x00"}'


@pytest.fixture(scope="module")
def nul_replier() -> Iterator[str]:
    """A Zenoh peer on a free port whose ``allocsvc/nul`` replies bytes holding a NUL.

    The service never sends such a reply (JSON has no raw NUL), but a C string cannot carry one:
    the C client must refuse it rather than cut it short.
    """
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    conf = zenoh.Config()
    conf.insert_json5("mode", '"peer"')
    conf.insert_json5("listen/endpoints", json.dumps([endpoint]))
    conf.insert_json5("scouting/multicast/enabled", "false")
    with zenoh.open(conf) as session:
        queryable = session.declare_queryable(
            "allocsvc/nul", lambda query: query.reply(query.key_expr, NUL_REPLY)
        )
        yield endpoint
        queryable.undeclare()


def test_c_api(service: str, nul_replier: str) -> None:
    found = need(["cargo", "gcc"], "c", ["C_VECTORS_BIN"])
    test = execute([f"{found['C_BIN']}/test_allocsvc", service, nul_replier], timeout=120)
    assert test.returncode == 0, test.stdout + test.stderr
    assert re.search(r"^[1-9]\d* passed, 0 failed$", test.stdout, re.MULTILINE), test.stdout


def test_c_example(service: str) -> None:
    found = need(["cargo", "gcc"], "c", ["C_VECTORS_BIN"])
    example = execute([f"{found['C_BIN']}/example", service], timeout=60)
    assert example.returncode == 0, example.stdout + example.stderr
    assert example.stdout.startswith("ok: {")


def test_c_api_under_asan_and_ubsan(service: str, nul_replier: str, tmp_path: Path) -> None:
    """The same C test (8 threads on one handle among its checks) built with the sanitizers."""
    found = need(["cargo", "gcc"], "c", ["C_VECTORS_BIN"])
    c_dir, lib = ROOT / "clients" / "c", found["RUST_BIN"]
    binary = tmp_path / "test_allocsvc_sanitized"
    strict = ["gcc", "-std=c11", "-Wall", "-Wextra", "-Wpedantic", "-Werror"]
    sanitize = ["-g", "-fsanitize=address,undefined", "-fno-sanitize-recover=all"]
    includes = ["-I", str(c_dir / "include"), "-I", str(c_dir), "-o", str(binary)]
    sources = [str(c_dir / "test_allocsvc.c"), str(c_dir / "json.c")]
    link = ["-L", lib, f"-Wl,-rpath,{lib}", "-lallocsvc", "-lm"]
    build = execute([*strict, *sanitize, *includes, *sources, *link])
    assert build.returncode == 0, build.stderr
    run_ = execute(
        [str(binary), service, nul_replier],
        env={**os.environ, "ASAN_OPTIONS": "detect_leaks=1", "UBSAN_OPTIONS": "halt_on_error=1"},
        timeout=300,
    )
    assert run_.returncode == 0, run_.stdout + run_.stderr[-4000:]
    assert re.search(r"^[1-9]\d* passed, 0 failed$", run_.stdout, re.MULTILINE), run_.stdout


def test_c_readme_example_builds_with_pkg_config_and_runs(service: str, tmp_path: Path) -> None:
    found = need(["cargo", "gcc", "pkg-config"], "c", ["C_VECTORS_BIN"])
    readme = (ROOT / "clients" / "c" / "README.md").read_text()
    source = re.search(r"^```c\n(.*?)^```$", readme, re.MULTILINE | re.DOTALL)
    assert source, "no C example in clients/c/README.md"
    (tmp_path / "example.c").write_text(source.group(1).replace("tcp/127.0.0.1:7447", service))
    flags = execute(
        ["pkg-config", "--cflags", "--libs", "allocsvc"],
        env={**os.environ, "PKG_CONFIG_PATH": found["PKG_CONFIG_DIR"]},
    )
    assert flags.returncode == 0, flags.stderr
    strict = ["gcc", "-std=c11", "-Wall", "-Wextra", "-Wpedantic", "-Werror"]
    files = ["-o", str(tmp_path / "example"), str(tmp_path / "example.c")]
    build = execute([*strict, *files, *flags.stdout.split(), f"-Wl,-rpath,{found['RUST_BIN']}"])
    assert build.returncode == 0, build.stderr
    run_ = execute([str(tmp_path / "example")], timeout=60)
    assert run_.returncode == 0, run_.stdout + run_.stderr
    assert run_.stdout.startswith('ok: {"schema_version":1,"status":"optimal"'), run_.stdout


def test_c_vectors(service: str) -> None:
    found = need(["cargo", "gcc"], "c", ["C_VECTORS_BIN"])
    run_ = execute(
        [f"{found['C_BIN']}/allocsvc_vectors_c", service, str(VECTORS)],
        timeout=600,
    )
    assert_all_vectors_pass(run_.stdout, "c")
    assert run_.returncode == 0, run_.stderr


# -- Go (cgo over liballocsvc.so) --------------------------------------------------------------


def test_go_vectors(service: str) -> None:
    found = need(["cargo", "go"], "go", ["GO_VECTORS_BIN"])
    run_ = execute([found["GO_VECTORS_BIN"], service, str(VECTORS)], timeout=600)
    assert_all_vectors_pass(run_.stdout, "go")
    assert run_.returncode == 0, run_.stderr


def test_go_package_tests(service: str) -> None:
    found = need(["cargo", "go"], "go", ["GO_VECTORS_BIN"])
    lib = found["RUST_BIN"]
    test = execute(
        ["go", "test", "-count=1", "-v", "./..."],
        cwd=found["GO_DIR"],
        env={
            **os.environ,
            "ALLOCSVC_CONNECT": service,
            "CGO_ENABLED": "1",
            "PKG_CONFIG_PATH": found["PKG_CONFIG_DIR"],
            "CGO_LDFLAGS": f"-Wl,-rpath,{lib}",
        },
        timeout=900,
    )
    assert test.returncode == 0, test.stdout[-3000:] + test.stderr[-3000:]
    for live in (
        "TestSolveLive",
        "TestServiceErrorsMatchWithErrorsIs",
        "TestInvalidKeysAreRefusedAtOnce",
        "TestContextEndsTheWait",
        "TestCloseWithQueriesInFlight",
    ):
        assert f"--- PASS: {live}" in test.stdout, test.stdout  # ran, not skipped


# -- the router: plugins, HTTP ------------------------------------------------------------------


def test_router_loaded_both_plugins(router: dict[str, str]) -> None:
    smoke = execute(["bash", str(ROUTER), "smoke"], env=router)
    assert smoke.returncode == 0, smoke.stdout + smoke.stderr
    assert "plugin rest loaded" in smoke.stdout and "plugin remote_api loaded" in smoke.stdout


def test_http_solve_and_error_wrapping(router: dict[str, str]) -> None:
    base = f"http://{router['ROUTER_REST']}"
    entries = rest_get(base, "allocsvc/solve", json.dumps(SOLVE).encode())
    assert len(entries) == 1
    assert entries[0]["key"] == "allocsvc/solve"
    assert entries[0]["encoding"] == "application/json"
    assert entries[0]["value"]["id"] == "c-1"
    error = rest_get(base, "allocsvc/solve", b'{"load": ')
    assert error[0]["key"] == "ERROR"
    assert error[0]["value"]["error"]["code"] == "invalid_json"
    # ?_raw: the first reply's payload itself, no wrapping.
    request = urllib.request.Request(
        f"{base}/allocsvc/solve?_raw=true", data=json.dumps(SOLVE).encode(), method="GET"
    )
    with urllib.request.urlopen(request, timeout=30) as response:
        assert json.loads(response.read())["id"] == "c-1"


def test_http_vectors(router: dict[str, str]) -> None:
    passed, failed, _skipped, failures = run(f"http://{router['ROUTER_REST']}")
    assert failed == 0, "\n".join(failures)
    assert passed == served_case_count()


# -- TypeScript ---------------------------------------------------------------------------------


def test_typescript_client(router: dict[str, str]) -> None:
    found = need(["node", "npm"], "typescript", ["TS_VECTORS_JS"])
    test = execute(
        ["npm", "test", "--silent"],
        cwd=found["TS_DIR"],
        env={
            **os.environ,
            "ALLOCSVC_WS": f"ws/{router['ROUTER_WS']}",
            "ALLOCSVC_VECTORS": str(VECTORS),
        },
        timeout=900,
    )
    out = test.stdout
    assert test.returncode == 0, out[-4000:] + test.stderr[-2000:]
    assert re.search(r"^# skipped 0$", out, re.MULTILINE), out[-2000:]  # the live tests ran
    assert_all_vectors_pass(out, "typescript")
