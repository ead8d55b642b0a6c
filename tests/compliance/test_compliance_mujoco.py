"""The MuJoCo world: real arm models under joint-torque control, against the real service.

Model checks (no service): MuJoCo's own URDF import and Pinocchio (the arm controllers' model)
agree on gravity, Coriolis and hand poses; the wrist sensor reads the wrench the simulator's
constraint solver puts on the load. Runs (seeded, the client and the service as separate
processes): internal compliance lowers the *true* counter-active force ≥ 20× on carry and
squeeze, the load tracks its plan within 1 cm and 2°, the wall force holds within 5 %, no joint
exceeds its effort limit, no contact slips, the loop runs 1 kHz simulated with ≥ 100 queries per
simulated second.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

from ..service.conftest import RunningService
from .conftest import compared_run, free_port, run_client, run_report, schema_validator

DURATION_S = {"carry": "1.8", "squeeze": "1.8", "wall": "1.9"}
"""Simulated seconds: the motion ends at 1.3 s (wall 1.6 s); figures from 0.5 s."""

COMPARED = ("carry", "squeeze")
"""Scenarios whose tests read the runs with and without internal compliance: one ``--compare``
client process runs both (the same runs as two processes, figures equal)."""


@pytest.fixture
def mujoco_reports(service: RunningService, tmp_path: Path, shared_runs: Any) -> Any:
    """The report of (scenario, internal compliance), run once per test session."""

    def run(scenario: str, extra: list[str]) -> dict[str, Any]:
        return run_report(
            tmp_path,
            service.endpoint,
            "--engine",
            "mujoco",
            "--robots",
            "ur5,ur5",
            "--scenario",
            scenario,
            "--duration",
            DURATION_S[scenario],
            *extra,
        )

    def get(scenario: str, internal: bool) -> dict[str, Any]:
        if scenario in COMPARED:
            both = shared_runs(f"mujoco-{scenario}", lambda: run(scenario, ["--compare"]))
            return compared_run(both, internal)
        extra = [] if internal else ["--no-internal-compliance"]
        return shared_runs(f"mujoco-{scenario}-{internal}", lambda: run(scenario, extra))

    return get


@pytest.mark.parametrize("robot", ["ur5", "panda"])
def test_mujoco_and_pinocchio_agree_on_the_arm(robot: str) -> None:
    """Two parsers of one URDF: MuJoCo's bias force is RNEA(q, q̇, 0); hand poses coincide."""
    import mujoco
    from allocsvc_compliance.mujoco_scenarios import make_mujoco_scenario
    from allocsvc_compliance.mujoco_world import MujocoWorld

    world = MujocoWorld(make_mujoco_scenario("carry", (robot, robot)))
    model = world.arm_models[0]
    base = world.spec.scenario.bases_true_in_task[0]
    gravity_in_base = base.rotation.T @ np.array([0.0, 0.0, -9.81])
    rng = np.random.default_rng(3)
    for _ in range(5):
        q = rng.uniform(model.lower, model.upper)
        dq = rng.normal(size=model.nq)
        world.data.qpos[world.qpos_slices[0]] = q
        world.data.qvel[:] = 0.0
        world.data.qvel[world.qvel_slices[0]] = dq
        mujoco.mj_forward(world.model, world.data)
        expected = model.inverse_dynamics(q, dq, np.zeros(model.nq), gravity_in_base)
        np.testing.assert_allclose(world.data.qfrc_bias[world.qvel_slices[0]], expected, atol=1e-8)
        hand, _ = model.kinematics(q)
        in_task = base @ hand
        body = world.hand_bodies[0]
        np.testing.assert_allclose(world.data.xpos[body], in_task.position, atol=1e-10)
        np.testing.assert_allclose(
            world.data.xmat[body].reshape(3, 3), in_task.rotation, atol=1e-10
        )


@pytest.mark.parametrize("robot", ["ur5", "panda"])
def test_one_pass_motion_is_the_kinematics_and_the_derivative_of_j_qdot(robot: str) -> None:
    """`ArmModel.motion`: the pose and J of `kinematics` bit for bit, and J̇ q̇ against the
    central difference of J(q + t q̇) q̇ in t (the hand's classical acceleration at q̈ = 0)."""
    from allocsvc_compliance.robot_models import ArmModel

    model = ArmModel(robot)
    rng = np.random.default_rng(5)
    step = 1e-6
    for _ in range(5):
        q = rng.uniform(model.lower, model.upper)
        dq = rng.normal(size=model.nq)
        pose, jacobian, bias = model.motion(q, dq)
        expected_pose, expected_jacobian = model.kinematics(q)
        assert np.array_equal(pose.position, expected_pose.position)
        assert np.array_equal(pose.rotation, expected_pose.rotation)
        assert np.array_equal(jacobian, expected_jacobian)
        ahead = model.kinematics(q + step * dq)[1] @ dq
        behind = model.kinematics(q - step * dq)[1] @ dq
        np.testing.assert_allclose(bias, (ahead - behind) / (2 * step), atol=1e-6)


def test_the_wrist_sensor_reads_the_wrench_the_constraints_put_on_the_load() -> None:
    """Held still (gravity + half the weight through Jᵀ), the negated sensor reading in task
    axes is the ground truth from the constraint forces, and the true forces carry the box."""
    from allocsvc_compliance.mujoco_scenarios import make_mujoco_scenario
    from allocsvc_compliance.mujoco_world import MujocoWorld

    spec = make_mujoco_scenario("carry", ("ur5", "ur5"))
    world = MujocoWorld(spec)
    weight = spec.scenario.load.mass_kg * 9.81
    for _ in range(400):
        torques = []
        for model, base, rows, dofs in zip(
            world.arm_models,
            spec.scenario.bases_true_in_task,
            world.qpos_slices,
            world.qvel_slices,
            strict=True,
        ):
            q, dq = world.data.qpos[rows], world.data.qvel[dofs]
            _, jacobian = model.kinematics(q)
            lift_in_base = base.rotation.T @ np.array([0.0, 0.0, weight / 2])
            torques.append(
                model.gravity_torque(q, base.rotation.T @ np.array([0.0, 0.0, -9.81]))
                + jacobian.T @ np.concatenate([lift_in_base, np.zeros(3)])
                - 5.0 * dq
            )
        world.step(torques)
    truth, wall_n = world.true_wrenches()
    readings = world.sensor_readings()
    assert wall_n == 0.0
    for i, body in enumerate(world.hand_bodies):
        rotation = world.data.xmat[body].reshape(3, 3)
        on_load = -np.concatenate([rotation @ readings[i, :3], rotation @ readings[i, 3:]])
        np.testing.assert_allclose(on_load[:3], truth[i, :3], atol=1e-6)
        # torques about the hand vs the true grapple: apart by the weld's stretch (< 0.1 mm)
        np.testing.assert_allclose(on_load[3:], truth[i, 3:], atol=5e-3)
    assert truth[:, 2].sum() == pytest.approx(weight, rel=5e-3)


def _validate(report: dict[str, Any]) -> None:
    schema_validator("report.schema.json").validate(report)


@pytest.mark.parametrize("scenario", ["carry", "squeeze"])
def test_internal_compliance_lowers_the_true_squeeze_20x(
    scenario: str, mujoco_reports: Any
) -> None:
    with_ic, without = mujoco_reports(scenario, True), mujoco_reports(scenario, False)
    for report in (with_ic, without):
        _validate(report)
        assert report["engine"] == "mujoco"
        assert report["robots"] == {"arm0": "ur5", "arm1": "ur5"}
    # the headline is the simulator's truth, not the sensed signal the law drives to zero
    assert with_ic["counteractive_force_rms"] == with_ic["ground_truth"]["counteractive_force_rms"]
    ratio = without["counteractive_force_rms"] / with_ic["counteractive_force_rms"]
    assert ratio >= 20.0, (scenario, with_ic["counteractive_force_rms"], ratio)
    # noise and bias: the true figure does not fall to round-off as the sensed one would
    assert with_ic["counteractive_force_rms"] > 1e-3


@pytest.mark.parametrize("scenario", ["carry", "squeeze", "wall"])
def test_the_load_tracks_its_plan_within_1_cm_and_2_degrees(
    scenario: str, mujoco_reports: Any
) -> None:
    pose = mujoco_reports(scenario, True)["pose_tracking_error"]
    assert pose["position_max_m"] <= 0.01, pose
    assert np.degrees(pose["orientation_max_rad"]) <= 2.0, pose


def test_the_wall_force_holds_within_5_percent(mujoco_reports: Any) -> None:
    report = mujoco_reports("wall", True)
    _validate(report)
    assert report["contact_force"]["commanded_n"] == pytest.approx(30.0)
    assert report["contact_force_error"]["max_relative"] <= 0.05, report["contact_force"]


@pytest.mark.parametrize(
    "key",
    [("carry", True), ("carry", False), ("squeeze", True), ("squeeze", False), ("wall", True)],
)
def test_no_joint_exceeds_its_effort_limit(key: tuple[str, bool], mujoco_reports: Any) -> None:
    effort = mujoco_reports(*key)["effort"]
    assert all(0.0 < ratio < 1.0 for ratio in effort["peak_ratio"].values()), effort
    assert all(ticks == 0 for ticks in effort["saturated_ticks"].values()), effort
    # the service's joint torques (its RNEA with the nominal wrench, at the measured joint
    # state) predict the simulated arms' torque demand (welded grasps: the palms' first touch
    # is a transient no nominal wrench foresees)
    if key[0] != "squeeze":
        for arm, ratio in effort["peak_ratio"].items():
            assert effort["service_peak_ratio"][arm] == pytest.approx(ratio, abs=0.06), effort


def test_no_contact_slips_in_the_squeeze(mujoco_reports: Any) -> None:
    slip = mujoco_reports("squeeze", True)["slip"]
    assert slip["slipped"] is False, slip
    assert all(m < slip["threshold_m"] for m in slip["max_m"].values()), slip
    assert slip["friction_usage_max"] is not None and 0.0 < slip["friction_usage_max"] < 1.0


def test_the_loop_runs_1_khz_and_queries_at_least_100_hz(mujoco_reports: Any) -> None:
    report = mujoco_reports("carry", True)
    assert report["control_rate_hz"] == pytest.approx(1000.0)
    duration = float(DURATION_S["carry"])
    for operation in ("solve", "decompose"):
        assert report["queries_by_operation"][operation] / duration >= 100.0
    # the nominal hand motion and wrenches: one plan for the whole run, before the loop
    assert report["queries_by_operation"]["plan"] == 1
    assert report["gains"]["nominal_source"] == "plan"
    # every query tick: the controller's split, then the ground truth's on its own (collected
    # at the next query tick, the last one at the end of the run)
    query_ticks = round(duration * 100)
    assert report["queries_by_operation"]["decompose"] == 2 * query_ticks
    assert report["query_items_by_operation"]["decompose"] == 2 * query_ticks
    assert report["real_time_factor"] > 0.0
    assert len(report["series"]["time_s"]) == round(duration * 100)


def test_unknown_robots_and_arm_counts_are_clear_errors(service: RunningService) -> None:
    for robots, scenario, needle in (
        ("ur5,kuka", "carry", "unknown robot 'kuka'"),
        ("ur5,ur5,ur5", "squeeze", "squeeze needs 2 robots"),
    ):
        done = run_client(
            "--connect",
            service.endpoint,
            "--engine",
            "mujoco",
            "--robots",
            robots,
            "--scenario",
            scenario,
            "--duration",
            "1",
        )
        assert done.returncode == 2, done.stderr
        lines = done.stderr.strip().splitlines()
        assert len(lines) == 1 and needle in lines[0], done.stderr


def _carry_with_video(service: RunningService, path: Path) -> bool:
    """Run a 0.6 s MuJoCo carry with ``--video path``; True when it rendered and wrote `path`.

    Where no offscreen GL context exists the client must say so in one error line (exit 1)
    and write nothing; that is asserted here and False returned.
    """
    done = run_client(
        "--connect",
        service.endpoint,
        "--engine",
        "mujoco",
        "--scenario",
        "carry",
        "--duration",
        "0.6",
        "--video",
        str(path),
    )
    if done.returncode == 1:
        lines = done.stderr.strip().splitlines()
        assert len(lines) == 1 and "no offscreen OpenGL context" in lines[0], done.stderr
        assert not path.exists()
        return False
    assert done.returncode == 0, done.stderr
    return True


def test_video_writes_a_strip_of_frames_or_says_why_not(
    service: RunningService, tmp_path: Path
) -> None:
    """Where an offscreen GL context exists a PNG strip is written; elsewhere one error line.

    Whether this machine renders is the client process's to find out (it chooses EGL before
    MuJoCo loads; this test process may have loaded MuJoCo already).
    """
    import struct

    path = tmp_path / "strip.png"
    if not _carry_with_video(service, path):
        return
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    width, height = struct.unpack(">II", data[16:24])
    assert (width, height) == (320 * 2, 240 * 2)  # 3 frames (0, 0.25, 0.5 s) in two rows of 2


def test_video_writes_an_mp4_whose_frames_decode_back(
    service: RunningService, tmp_path: Path
) -> None:
    """``--video FILE.mp4``: a 25 fps H.264 file of the run, read back frame by frame (or the
    same one error line as the strip where no GL context exists)."""
    import imageio.v2 as imageio

    path = tmp_path / "run.mp4"
    if not _carry_with_video(service, path):
        return
    reader = imageio.get_reader(str(path))
    frames = list(reader.iter_data())  # (its len() is inf: ffmpeg does not count ahead)
    assert reader.get_meta_data()["fps"] == pytest.approx(25.0)
    assert len(frames) == 16  # t = 0, 0.04, …, 0.6 s
    assert all(frame.shape == (240, 320, 3) for frame in frames)
    # a rendered scene (floor, arms, box), not a blank frame
    assert all(float(frame.std()) > 10.0 for frame in frames)


def test_the_start_blend_fades_from_one_to_zero_without_a_jump() -> None:
    from allocsvc_compliance.controller import start_blend

    blend_s = 0.3
    assert start_blend(0.0, blend_s) == (1.0, 0.0, 0.0)
    assert start_blend(blend_s, blend_s) == (0.0, 0.0, 0.0)
    assert start_blend(0.15, blend_s)[0] == pytest.approx(0.5)
    assert start_blend(0.2, 0.0) == (0.0, 0.0, 0.0)
    # the rate and the acceleration are the weight's derivatives (central differences)
    step = 1e-6
    for t in (0.03, 0.1, 0.21, 0.29):
        weight, rate, acceleration = start_blend(t, blend_s)
        before, after = start_blend(t - step, blend_s), start_blend(t + step, blend_s)
        assert rate == pytest.approx((after[0] - before[0]) / (2 * step), rel=1e-6, abs=1e-9)
        assert acceleration == pytest.approx((after[1] - before[1]) / (2 * step), rel=1e-5)
        assert 0.0 < weight < 1.0


def test_the_plan_interpolated_per_tick_matches_the_plan_sampled_at_1_khz(
    service: RunningService,
) -> None:
    """The nominal the MuJoCo loop reads every tick (the service's plan at 100 Hz, Hermite in
    between) against the service's own plan sampled at every tick (the oracle)."""
    from allocsvc_compliance.mujoco_scenarios import WorldErrors, make_mujoco_scenario
    from allocsvc_compliance.nominal_plan import NominalPlan
    from allocsvc_compliance.service_client import ServiceClient
    from allocsvc_compliance.spatial import rotation_angle_rad
    from allocsvc_compliance.wire import plan_request

    scenario = make_mujoco_scenario("carry", ("ur5", "ur5"), WorldErrors()).scenario
    with ServiceClient([service.endpoint], timeout_s=60.0) as client:
        coarse = NominalPlan(
            client.query("plan", plan_request(scenario, 100.0, 1.4, "coarse")),
            scenario.arm_names,
        )
        fine = NominalPlan(
            client.query("plan", plan_request(scenario, 1000.0, 1.4, "fine")),
            scenario.arm_names,
        )
    worst = np.zeros(5)
    for k, t in enumerate(fine.times_s):
        hands = coarse.hands(float(t))
        wrench, _ = coarse.wrench(float(t))
        for i, (pose, twist, acceleration) in enumerate(hands):
            worst = np.maximum(
                worst,
                [
                    np.linalg.norm(pose.position - fine.positions[i, k]),
                    rotation_angle_rad(pose.rotation @ fine.rotations[i, k].T),
                    np.max(np.abs(twist - fine.twists[i, k])),
                    np.max(np.abs(acceleration - fine.accelerations[i, k])),
                    np.max(np.abs(wrench[i] - fine.wrenches[k, i])),
                ],
            )
    # peak hand speed ≈ 0.3 m/s, acceleration ≈ 1 m/s², wrenches ≈ 30 N in this plan
    assert worst[0] < 1e-6 and worst[1] < 1e-6, worst
    assert worst[2] < 1e-4 and worst[3] < 2e-2, worst
    assert worst[4] < 0.05, worst


def test_no_contact_slips_in_the_squeeze_over_seeds_and_robots(
    service: RunningService, tmp_path: Path
) -> None:
    """The bumpless start and MuJoCo's noslip pass: no palm slips for other seeds either, nor
    with Pandas."""
    for robots, seed in (("ur5,ur5", "1"), ("ur5,ur5", "2"), ("panda,panda", "0")):
        report = run_report(
            tmp_path,
            service.endpoint,
            "--engine",
            "mujoco",
            "--robots",
            robots,
            "--scenario",
            "squeeze",
            "--duration",
            "1.4",
            "--seed",
            seed,
        )
        slip = report["slip"]
        assert slip["slipped"] is False, (robots, seed, slip)
        assert all(m < slip["threshold_m"] for m in slip["max_m"].values()), (robots, seed, slip)
        assert 0.0 < slip["friction_usage_max"] < 1.0, slip


def test_the_pandas_carry_meets_20x_within_their_effort_limits(
    service: RunningService, tmp_path: Path
) -> None:
    report = run_report(
        tmp_path,
        service.endpoint,
        "--engine",
        "mujoco",
        "--robots",
        "panda,panda",
        "--scenario",
        "carry",
        "--duration",
        "1.6",
        "--compare",
    )
    with_ic = report["with_internal_compliance"]
    assert report["counteractive_force_rms_ratio"] >= 20.0, report["counteractive_force_rms_ratio"]
    assert with_ic["robots"] == {"arm0": "panda", "arm1": "panda"}
    pose = with_ic["pose_tracking_error"]
    assert pose["position_max_m"] <= 0.01 and np.degrees(pose["orientation_max_rad"]) <= 2.0
    effort = with_ic["effort"]
    assert all(0.0 < ratio < 1.0 for ratio in effort["peak_ratio"].values()), effort
    assert all(ticks == 0 for ticks in effort["saturated_ticks"].values()), effort


def test_a_delay_sweep_too_short_to_reach_rest_is_a_clear_error() -> None:
    """Settling is judged at rest after the motion (the wall's ends at 1.6 s, rest from 1.9 s):
    a sweep whose runs end before that would call every delay settled, so it refuses, before
    any run (nothing listens at the endpoint it is given)."""
    done = run_client(
        "--connect",
        f"tcp/127.0.0.1:{free_port()}",
        "--engine",
        "mujoco",
        "--scenario",
        "wall",
        "--duration",
        "1.0",
        "--sweep",
        "delay",
    )
    assert done.returncode == 2, done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "--sweep delay needs --duration beyond 1.9 s" in lines[0], lines
