"""Two service instances behind zenohd; one is killed mid-run; every query gets one answer.

The Rust client sends ``info`` queries with ids 0..N through the router (target BEST_MATCHING:
the service's queryables are complete, so each query reaches ONE instance; consolidation NONE:
the first reply is taken as it arrives). The instance that is answering is SIGKILLed after a
while: zenohd sees its transport close and finalises the queries routed to it with no reply, the
client retries them (every operation is a pure function of its payload), and the other instance
answers. The client's ``failover`` example checks that every id got exactly one reply, echoing
that id.
"""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
import zenoh

from .test_clients import ROUTER, Process, execute, free_port, need

pytestmark = pytest.mark.timeout(3600)

QUERIES = 300


def alive(router: str) -> list[str]:
    """Instance ids of the liveliness tokens seen through the router."""
    conf = zenoh.Config()
    conf.insert_json5("mode", '"client"')
    conf.insert_json5("connect/endpoints", json.dumps([router]))
    conf.insert_json5("scouting/multicast/enabled", "false")
    with zenoh.open(conf) as session:
        replies = session.liveliness().get("allocsvc/alive/*", timeout=5.0)
        return sorted(str(r.ok.key_expr).rsplit("/", 1)[1] for r in replies if r.ok is not None)


@pytest.fixture
def bare_router(tmp_path: Path) -> Iterator[dict[str, str]]:
    """zenohd on free ports, connected to nothing: services connect to it."""
    found = need(["cargo", "curl"], "router", ["ZENOHD"])
    env = {
        **os.environ,
        "ZENOHD": found["ZENOHD"],
        "ZENOH_PLUGIN_DIR": found["PLUGIN_DIR"],
        "ROUTER_ZENOH": f"tcp/127.0.0.1:{free_port()}",
        "ROUTER_REST": f"127.0.0.1:{free_port()}",
        "ROUTER_WS": f"127.0.0.1:{free_port()}",
        "ROUTER_PIDFILE": str(tmp_path / "router.pid"),
        "ROUTER_LOG": str(tmp_path / "router.log"),
    }
    env.pop("ROUTER_CONNECT", None)
    start = execute(["bash", str(ROUTER), "start"], env=env)
    assert start.returncode == 0, start.stderr[-4000:]
    try:
        yield env
    finally:
        execute(["bash", str(ROUTER), "stop", start.stdout.strip()], env=env)


def test_killing_an_instance_mid_run_loses_no_query(bare_router: dict[str, str]) -> None:
    found = need(["cargo"], "rust", ["ALLOCSVC_VECTORS_BIN"])
    failover = Path(found["RUST_BIN"]) / "examples" / "failover"
    assert failover.exists(), f"{failover} missing: clients/build.sh rust builds the examples"
    router = bare_router["ROUTER_ZENOH"]
    services = {
        name: Process(
            [
                sys.executable,
                "-m",
                "allocsvc",
                "serve",
                "--instance-id",
                name,
                "--listen",
                f"tcp/127.0.0.1:{free_port()}",
                "--connect",
                router,
            ],
            "allocsvc: serving",
        )
        for name in ("instance-a", "instance-b")
    }
    try:
        deadline = time.monotonic() + 30
        while alive(router) != ["instance-a", "instance-b"]:
            assert time.monotonic() < deadline, f"tokens seen: {alive(router)}"
            time.sleep(0.2)
        client = subprocess.Popen(
            [str(failover), router, str(QUERIES), "10"],
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
        )
        assert client.stdout is not None
        lines, killed = [], None
        for line in client.stdout:
            lines.append(line)
            answered = re.match(r"answered (\d+) by (\S+)", line)
            if answered and killed is None and int(answered.group(1)) >= QUERIES // 3:
                killed = answered.group(2)
                services[killed].proc.send_signal(signal.SIGKILL)
        client.wait(120)
        output = "".join(lines)
        print(output.splitlines()[-1])  # the summary, with the slowest (failed-over) query
        assert killed is not None, output[-3000:]
        assert client.returncode == 0, output[-3000:]
        summary = re.search(r"failover: answered (\d+) of (\d+), wrong ids (\d+)", output)
        assert summary and summary.groups() == (str(QUERIES), str(QUERIES), "0"), output[-3000:]
        answered_ids = [int(m) for m in re.findall(r"^answered (\d+) by", output, re.MULTILINE)]
        assert answered_ids == list(range(QUERIES))  # each exactly once, in order
        survivor = ({"instance-a", "instance-b"} - {killed}).pop()
        last = re.findall(r"^answered \d+ by (\S+)", output, re.MULTILINE)[-1]
        assert last == survivor
        assert alive(router) == [survivor]
    finally:
        for service in services.values():
            service.stop()
