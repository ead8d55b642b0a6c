"""The compliance client's parts, without a service: messages, effector modes, physics, layering."""

from __future__ import annotations

import ast
import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from .conftest import CLIENT_DIR, child_env
from .conftest import schema_validator as validator

sys.path.insert(0, str(CLIENT_DIR))

from allocsvc_compliance.effector import (
    EffectorCommand,
    EffectorState,
    IdealEffector,
    MessageError,
)
from allocsvc_compliance.effector_node import EffectorNode
from allocsvc_compliance.rigid_body import LoadParameters, RigidLoad
from allocsvc_compliance.scenarios import SCENARIOS, make_scenario
from allocsvc_compliance.spatial import (
    Pose,
    quat_from_rotation,
    rotation_from_quat,
    rotation_from_rotvec,
    rotvec_from_rotation,
    skew,
)
from allocsvc_compliance.wire import counteractive_projector

PACKAGE = CLIENT_DIR / "allocsvc_compliance"


def a_command(modes: tuple[str, ...] = ("motion",) * 6, **fields: Any) -> EffectorCommand:
    pose = Pose.from_rotvec([0.4, -0.1, 0.3], [0.1, 0.2, -0.3])
    return EffectorCommand(
        robot="arm0", seq=3, time_s=0.5, modes=modes, hand_in_base=pose, **fields
    )


# -- the virtual robot interface's messages ------------------------------------------------------


def test_command_state_and_step_messages_validate() -> None:
    command = a_command(("motion", "force", "compliance", "motion", "motion", "force"))
    validator("robot.command.schema.json").validate(command.to_message())
    effector = IdealEffector("arm0")
    state = effector.step(0.0, np.zeros(6), command).to_message()
    validator("robot.state.schema.json").validate(state)
    step = {"dt": 0.001, "sensor": {"force": [1, 2, 3], "torque": [0, 0, 0]}, "command": None}
    validator("robot.step.schema.json").validate(step)
    validator("robot.step.schema.json").validate({**step, "command": command.to_message()})


def test_messages_round_trip_and_bad_ones_are_refused() -> None:
    command = a_command(("force",) * 6, stiffness=np.arange(6.0), wrench_in_base=np.ones(6))
    again = EffectorCommand.from_message(json.loads(json.dumps(command.to_message())))
    assert again.modes == command.modes
    np.testing.assert_allclose(
        again.hand_in_base.rotation, command.hand_in_base.rotation, atol=1e-12
    )
    np.testing.assert_allclose(again.stiffness, command.stiffness)
    state = IdealEffector("arm0").step(0.0, np.zeros(6), command)
    assert EffectorState.from_message(state.to_message()).seq == 3
    bad = command.to_message()
    bad["modes"] = ["motion"] * 5
    with pytest.raises(MessageError, match="modes"):
        EffectorCommand.from_message(bad)
    validate = validator("robot.command.schema.json")
    assert not validate.is_valid(bad)
    assert not validate.is_valid({**command.to_message(), "typo": 1})
    with pytest.raises(MessageError, match="robot"):
        IdealEffector("arm1").step(0.0, np.zeros(6), command)


def test_effector_node_handles_a_step_message_like_the_in_process_effector() -> None:
    class FakeSession:
        def declare_queryable(self, *_: Any) -> Any:
            return None

        def declare_subscriber(self, *_: Any) -> Any:
            return None

    node = EffectorNode(FakeSession(), "arm0")  # type: ignore[arg-type]
    command = a_command()
    reply = node.handle_step(
        {
            "dt": 0.0,
            "sensor": {"force": [0, 0, 0], "torque": [0, 0, 0]},
            "command": command.to_message(),
        }
    )
    validator("robot.state.schema.json").validate(reply)
    with pytest.raises(MessageError):
        node.handle_step({"dt": -1, "sensor": {}})


# -- the ideal effector's three behaviours -------------------------------------------------------


def _against_spring(command: EffectorCommand, stiffness: float, steps: int) -> EffectorState:
    """Step the effector with its hand against a spring of `stiffness` anchored at the reference."""
    effector = IdealEffector("arm0")
    state = effector.step(0.0, np.zeros(6), command)
    anchor = command.hand_in_base.position
    for _ in range(steps):
        push = stiffness * (state.hand_in_base.position - anchor)  # hand on the spring, base axes
        sensor_in_hand = state.hand_in_base.rotation.T @ -push  # the spring's force on the hand
        state = effector.step(1e-3, np.concatenate([sensor_in_hand, np.zeros(3)]), None)
    return state


def test_motion_mode_executes_the_reference_and_its_twist_exactly() -> None:
    twist = np.array([0.1, 0.0, -0.2, 0.0, 0.5, 0.0])
    command = a_command(twist_in_base=twist)
    state = _against_spring(command, 1e4, 100)
    np.testing.assert_allclose(
        state.hand_in_base.position, command.hand_in_base.position + 0.1 * twist[:3]
    )
    expected = rotation_from_rotvec(0.1 * twist[3:]) @ command.hand_in_base.rotation
    np.testing.assert_allclose(state.hand_in_base.rotation, expected, atol=1e-12)
    np.testing.assert_allclose(state.offset_in_base, 0.0)


def test_force_mode_reaches_the_commanded_force() -> None:
    wrench = np.array([20.0, -5.0, 0.0, 0.0, 0.0, 0.0])
    command = a_command(
        ("force", "force", "motion", "motion", "motion", "motion"), wrench_in_base=wrench
    )
    state = _against_spring(command, 1e4, 2000)  # τ = d / k = 0.2 s
    applied = -(state.hand_in_base.rotation @ state.sensor_in_hand[:3])
    np.testing.assert_allclose(applied[:2], wrench[:2], rtol=1e-3)
    assert state.offset_in_base[2] == 0.0


def test_compliance_mode_settles_where_the_two_springs_balance() -> None:
    k_command, k_environment = 2e3, 6e3
    wrench = np.array([0.0, 0.0, 16.0, 0.0, 0.0, 0.0])
    command = a_command(
        ("motion", "motion", "compliance", "motion", "motion", "motion"),
        wrench_in_base=wrench,
        stiffness=np.full(6, k_command),
    )
    state = _against_spring(command, k_environment, 3000)
    # d δ/dt = (w_cmd − k_env δ − k δ) / d → δ = w_cmd / (k + k_env)
    assert state.offset_in_base[2] == pytest.approx(16.0 / (k_command + k_environment), rel=1e-4)


# -- physics and algebra -------------------------------------------------------------------------


def test_rotation_helpers_agree() -> None:
    rng = np.random.default_rng(1)
    for raw in rng.normal(size=(20, 3)):
        rotvec = raw * min(1.0, 3.0 / np.linalg.norm(raw))
        rotation = rotation_from_rotvec(rotvec)
        np.testing.assert_allclose(rotation @ rotation.T, np.eye(3), atol=1e-12)
        np.testing.assert_allclose(rotvec_from_rotation(rotation), rotvec, atol=1e-9)
        np.testing.assert_allclose(
            rotation_from_quat(quat_from_rotation(rotation)), rotation, atol=1e-12
        )
        np.testing.assert_allclose(skew(rotvec) @ np.ones(3), np.cross(rotvec, np.ones(3)))
    stacked = rng.normal(size=(4, 3))
    np.testing.assert_allclose(rotation_from_rotvec(stacked)[2], rotation_from_rotvec(stacked[2]))


def test_free_rigid_body_keeps_momentum_and_a_unit_quaternion() -> None:
    params = LoadParameters(3.0, np.diag([0.1, 0.2, 0.3]), np.array([0.01, 0.0, 0.02]))
    body = RigidLoad.at_pose(params, Pose.identity())
    body.angular_velocity_in_task = np.array([0.3, 2.0, 0.1])
    body.com_velocity_in_task = np.array([0.1, 0.0, 0.0])

    def momentum() -> np.ndarray:
        rotation = body.rotation_task_load
        return rotation @ params.inertia_in_load @ rotation.T @ body.angular_velocity_in_task

    before = momentum()
    for _ in range(2000):  # 2 s at 1 kHz, no forces, no gravity
        body.step(np.zeros(3), np.zeros(3), np.zeros(3), 1e-3)
    assert np.linalg.norm(body.quat_task_load) == pytest.approx(1.0, abs=1e-12)
    np.testing.assert_allclose(momentum(), before, rtol=2e-2)
    np.testing.assert_allclose(body.com_in_task, [0.21, 0.0, 0.02], atol=1e-12)


def test_projector_from_d_is_the_physical_split() -> None:
    """P⁻ = I − D (DᵀCD)⁻¹ DᵀC equals I − D·B for D from eq. 19b (B built here from scratch)."""
    rng = np.random.default_rng(2)
    points = rng.normal(size=(3, 3)) * 0.3
    blocks = [np.block([[np.eye(3), np.zeros((3, 3))], [skew(p), np.eye(3)]]) for p in points]
    grasp = np.hstack(blocks)
    cost = np.diag(rng.uniform(0.5, 10.0, size=18))
    inverse = np.linalg.inv(cost)
    distribution = inverse @ grasp.T @ np.linalg.inv(grasp @ inverse @ grasp.T)
    projector = counteractive_projector(distribution, cost)
    np.testing.assert_allclose(projector, np.eye(18) - distribution @ grasp, atol=1e-10)
    np.testing.assert_allclose(grasp @ projector, 0.0, atol=1e-10)


@pytest.mark.parametrize("name", SCENARIOS)
def test_scenarios_carry_millimetre_and_sub_degree_modelling_errors(name: str) -> None:
    errors = make_scenario(name).describe_errors()
    for part in ("base", "grapple"):
        assert 0.5 <= errors[part]["max_mm"] <= 5.0
        assert 0.05 <= errors[part]["max_deg"] < 1.0


# -- it is a separate program ------------------------------------------------------------------


def test_the_client_never_imports_allocsvc() -> None:
    for path in PACKAGE.glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            names = []
            if isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names = [node.module]
            assert not any(n == "allocsvc" or n.startswith("allocsvc.") for n in names), path
    code = (
        "import sys, allocsvc_compliance.cli, allocsvc_compliance.effector_node\n"
        "bad = [m for m in sys.modules if m == 'allocsvc' or m.startswith('allocsvc.')]\n"
        "assert not bad, bad\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", code],
        env=child_env(),
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert done.returncode == 0, done.stderr


def test_help_and_bad_arguments() -> None:
    done = subprocess.run(
        [sys.executable, "-m", "allocsvc_compliance", "--help"],
        env=child_env(),
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert done.returncode == 0
    for flag in (
        "--connect",
        "--scenario",
        "--duration",
        "--no-internal-compliance",
        "--report",
        "--plot",
    ):
        assert flag in done.stdout
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "allocsvc_compliance",
            "--connect",
            "tcp/127.0.0.1:1",
            "--scenario",
            "carry",
            "--duration",
            "0.2",
        ],
        env=child_env(),
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert done.returncode == 2 and "settling time" in done.stderr


def test_package_files_are_where_pyproject_says() -> None:
    text = (CLIENT_DIR / "pyproject.toml").read_text()
    assert 'allocsvc-compliance = "allocsvc_compliance.cli:main"' in text
    assert Path(PACKAGE / "__main__.py").exists()
