"""The compliance client against the real service, both as separate processes.

Per scenario: with internal compliance the counter-active force after settling is at least 100×
lower than with position control alone; the wall holds its commanded contact force within 5 %;
the client really queried the service; without a service it fails loudly.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from ..service.conftest import RunningService
from .conftest import (
    EffectorNodeProcess,
    compared_run,
    free_port,
    run_client,
    run_report,
    schema_validator,
)

DURATION_S = "1.5"
"""Simulated seconds per run: 0.5 s to settle, then 1 s of figures (motion included)."""
SCENARIOS = ("carry", "squeeze", "wall")


@pytest.fixture
def reports(service: RunningService, tmp_path: Path, shared_runs: Any) -> Any:
    """The report of (scenario, internal compliance), run once per test session.

    Every scenario's tests read both runs, so one ``--compare`` client process runs them (the
    same runs as two processes, figures equal)."""

    def run(scenario: str) -> dict[str, Any]:
        return run_report(
            tmp_path,
            service.endpoint,
            "--scenario",
            scenario,
            "--duration",
            DURATION_S,
            "--compare",
        )

    def get(scenario: str, internal: bool) -> dict[str, Any]:
        return compared_run(shared_runs(f"ideal-{scenario}", lambda: run(scenario)), internal)

    return get


def validate_report(report: dict[str, Any]) -> None:
    """The report matches clients/compliance/schemas/report.schema.json."""
    schema_validator("report.schema.json").validate(report)


@pytest.mark.parametrize("scenario", SCENARIOS)
def test_internal_compliance_reduces_counteractive_force_100x(scenario: str, reports: Any) -> None:
    with_ic, without = reports(scenario, True), reports(scenario, False)
    for report in (with_ic, without):
        validate_report(report)
        assert report["queries"] > 0
        assert report["queries_by_operation"]["decompose"] > 0
        assert report["queries_by_operation"]["solve"] > 0
    # pure position control with the modelling errors squeezes the load hard
    assert without["counteractive_force_rms"] > 50.0
    ratio = without["counteractive_force_rms"] / with_ic["counteractive_force_rms"]
    assert ratio >= 100.0, (scenario, with_ic["counteractive_force_rms"], ratio)
    # the true squeeze (simulator's wrenches, true geometry) falls as much
    truth_with = with_ic["ground_truth"]["counteractive_force_rms"]
    truth_without = without["ground_truth"]["counteractive_force_rms"]
    assert truth_without / truth_with >= 100.0, (scenario, truth_with, truth_without)
    # the local projector built from the service's D is the service's split
    assert with_ic["projector_check"]["fresh_max_abs_diff"] < 1e-6
    # settled, the load still follows its commanded pose within the modelling errors
    assert with_ic["pose_tracking_error"]["position_max_m"] < 0.005


def test_wall_holds_the_commanded_contact_force_within_5_percent(reports: Any) -> None:
    for internal in (True, False):
        report = reports("wall", internal)
        assert report["contact_force"]["commanded_n"] == pytest.approx(30.0)
        assert report["contact_force_error"]["max_relative"] <= 0.05, report["contact_force"]
    assert reports("carry", True)["contact_force"] is None


def test_spring_law_also_reduces_the_squeeze_100x(
    service: RunningService, tmp_path: Path, reports: Any
) -> None:
    spring = run_report(
        tmp_path,
        service.endpoint,
        "--scenario",
        "squeeze",
        "--duration",
        DURATION_S,
        "--law",
        "spring",
    )
    assert spring["law"] == "spring"
    ratio = reports("squeeze", False)["counteractive_force_rms"] / spring["counteractive_force_rms"]
    assert ratio >= 100.0, ratio


def test_one_effector_as_its_own_zenoh_node_gives_the_same_run(
    service: RunningService, tmp_path: Path, reports: Any
) -> None:
    node = EffectorNodeProcess("arm1")
    try:
        remote = run_report(
            tmp_path,
            service.endpoint,
            "--scenario",
            "squeeze",
            "--duration",
            DURATION_S,
            "--remote-effector",
            f"arm1={node.endpoint}",
        )
    finally:
        assert node.stop() == 0
    assert remote["remote_robots"] == ["arm1"]
    local = reports("squeeze", True)
    assert remote["counteractive_force_rms"] == pytest.approx(
        local["counteractive_force_rms"], rel=1e-6
    )
    assert remote["pose_tracking_error"]["position_max_m"] == pytest.approx(
        local["pose_tracking_error"]["position_max_m"], rel=1e-6
    )


def test_compare_writes_both_runs_and_a_plot(service: RunningService, tmp_path: Path) -> None:
    pytest.importorskip("matplotlib")
    plot = tmp_path / "wall.png"
    report = run_report(
        tmp_path,
        service.endpoint,
        "--scenario",
        "wall",
        "--duration",
        "0.7",
        "--compare",
        "--plot",
        str(plot),
    )
    validate_report(report)
    assert report["counteractive_force_rms_ratio"] >= 100.0
    assert plot.stat().st_size > 10_000


def test_no_service_is_a_clear_error_and_a_nonzero_exit() -> None:
    endpoint = f"tcp/127.0.0.1:{free_port()}"  # nothing listens there
    done = run_client("--connect", endpoint, "--scenario", "carry", "--duration", "1")
    assert done.returncode != 0
    assert "allocsvc-compliance: error:" in done.stderr
    assert "cannot reach the allocsvc service" in done.stderr and endpoint in done.stderr
    assert "Traceback" not in done.stderr
    assert "counter-active" not in done.stdout  # no silent fallback run


def test_an_endpoint_without_allocsvc_is_a_clear_error() -> None:
    """Connected to something that is not allocsvc (an effector node): no answer on allocsvc/**."""
    node = EffectorNodeProcess("arm0")
    try:
        done = run_client(
            "--connect", node.endpoint, "--scenario", "carry", "--duration", "1", "--timeout", "2"
        )
    finally:
        node.stop()
    assert done.returncode == 1
    assert "no allocsvc service answers allocsvc/info" in done.stderr, done.stderr
    assert "Traceback" not in done.stderr


def test_effector_node_speaks_the_virtual_robot_interface_over_zenoh() -> None:
    """Command via the subscriber, step and state via the queryables, errors as reply_err."""
    zenoh = pytest.importorskip("zenoh")
    node = EffectorNodeProcess("arm0")
    command = {
        "robot": "arm0",
        "seq": 41,
        "time": 0.0,
        "modes": ["motion"] * 6,
        "pose": {"position": [0.4, 0.0, 0.3], "orientation": [0.0, 0.0, 0.0, 1.0]},
        "twist": {"linear": [0.1, 0.0, 0.0], "angular": [0.0, 0.0, 0.0]},
    }
    zero = {"force": [0.0, 0.0, 0.0], "torque": [0.0, 0.0, 0.0]}
    config = zenoh.Config()
    config.insert_json5("mode", json.dumps("client"))
    config.insert_json5("connect/endpoints", json.dumps([node.endpoint]))
    try:
        with zenoh.open(config) as session:

            def get(key: str, message: Any) -> Any:
                replies = list(
                    session.get(
                        f"compliance/robot/arm0/{key}", payload=json.dumps(message), timeout=10
                    )
                )
                assert len(replies) == 1
                return replies[0]

            first = get("step", {"dt": 0.0, "sensor": zero, "command": command})
            assert json.loads(first.ok.payload.to_bytes())["seq"] == 41
            session.put("compliance/robot/arm0/command", json.dumps({**command, "seq": 42}))
            state = None
            for _ in range(50):  # the put is asynchronous: step until the command is applied
                state = json.loads(get("step", {"dt": 0.001, "sensor": zero}).ok.payload.to_bytes())
                if state["seq"] == 42:
                    break
            assert state is not None and state["seq"] == 42
            now = json.loads(get("state", {}).ok.payload.to_bytes())
            schema_validator("robot.state.schema.json").validate(now)
            bad = get("step", {"dt": -1.0, "sensor": zero})
            assert bad.err is not None
            assert json.loads(bad.err.payload.to_bytes())["error"]["code"] == "invalid_message"
    finally:
        assert node.stop() == 0
