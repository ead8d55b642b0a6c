"""The MuJoCo world and its lock-step loop: real arms under joint-torque control, one free box.

One tick k (t = k·dt, dt = 1 ms, one MuJoCo step):

1. every arm's state comes from its encoders (q, q̇ → forward kinematics with its own model)
   and its wrist sensor (MuJoCo's force/torque site, plus seeded noise and bias);
2. the coordinator (`controller.Coordinator`, the same as in the fast world, ``wrench``
   feed-forward) returns the commands for t + dt, querying the service on query ticks;
   on those ticks the simulation also hands it the ground truth (true wrenches at the true
   grapples, true geometry and CoM), which it sends to decompose once the controller's own
   split is back and collects at the next query tick, for the report only;
3. the commands enter each arm's command path, which delivers them `command_delay_ticks` later;
4. every arm computes τ = g + Jᵀ(w + impedance) (`torque_arm`), limited to its effort limits,
   and MuJoCo steps.

Steps 2 and 4 overlap on query ticks: the torques of tick k use the command made at
k − `command_delay_ticks`, so with a delay of at least one tick the loop sends the tick's queries
(`Coordinator.begin_update`), computes the torques and steps while the service answers, and
only then takes the split and makes the tick's command (`Coordinator.finish_update`); the
result is that of the order above. The run's ``plan`` is sent before MuJoCo and the arms'
models are built (the arms' initial joint states come from the scene), so the service plans
meanwhile.

Ground truth is read from the simulator's constraint forces: for every constraint row (weld,
pad contact, wall contact) the generalised force it puts on the box's free joint, summed per
owner and turned into the wrench at the true grapple origin, task axes (solve's convention).
"""

from __future__ import annotations

import time
from collections import deque
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .controller import ControlOptions, Coordinator
from .effector import EffectorCommand
from .mujoco_scenarios import HAND_DAMPING, HAND_STIFFNESS, MujocoScenario, gravity_in_model_base
from .mujoco_scene import build_model
from .robot_models import ArmModel, prepared_urdf, robot_spec
from .service_client import ServiceClient
from .simulation import RunLog
from .spatial import FloatArray, Pose, cross_rows, rotation_angle_rad
from .torque_arm import TorqueArm
from .wire import decompose_request, robot_object

START_BLEND_S = 0.3
"""Bumpless start [s]: the hands' references fade from their measured poses to the plan's over
this time, before the load moves (the plans start at 0.3 s or later)."""

SLIP_THRESHOLD_M = 1e-3
"""A hand whose contact point moved more than this along the box face has slipped [m]."""

PAD_LOADED_THRESHOLD_N = 5.0
"""A pad counts in the friction usage once its normal force exceeds this [N] (at first touch
the pads carry almost nothing, and any tangential force is "at the cone")."""


def _mujoco() -> Any:
    from .mujoco_scene import _mj

    return _mj()


def mujoco_control_options(internal_compliance: bool, law: str, query_every: int) -> ControlOptions:
    """The coordinator's options for the MuJoCo world (wrench feed-forward, slower damper).

    The damper's time constant is 60 ms, not the fast world's 7 ms: the hands now follow their
    references through an impedance with its own dynamics (≈ 10–20 Hz), and the compliance loop
    must stay slower than that. The start is bumpless (`START_BLEND_S`): at t = 0 the hands
    stand on the true grapples while the plan's references come from the modelled frames, and
    an impedance pulling them there at once (≈ K · 5 mm = 30 N sideways, before the palms grip)
    would make them slip. The nominal (hand motion and φ_nom) comes from one ``plan`` query
    for the whole run, with every arm's robot model and effort limits, interpolated per tick;
    the query ticks ask for D and the split only.
    """
    return ControlOptions(
        query_every=query_every,
        internal_compliance=internal_compliance,
        law=law,
        damper_time_constant_s=0.06,
        wall_damping_ns_per_m=600.0,
        wall_filter_time_s=0.02,
        feedforward="wrench",
        hand_stiffness=HAND_STIFFNESS,
        hand_damping=HAND_DAMPING,
        start_blend_s=START_BLEND_S,
        nominal_source="plan",
    )


@dataclass
class MujocoLog:
    """What the MuJoCo loop records beyond `RunLog`.

    Attributes
    ----------
    effort_ratio_max
        Per arm, max over the run of max_j |τ_j| / limit_j of the torque demand [-].
    effort_ratio_joint
        Per arm, the joint where that peak occurred.
    saturated_ticks
        Per arm, ticks at which the demand was limited.
    slip_m
        Per arm, the largest tangential displacement of the hand on the box face since t = 0 [m].
    slip_time_s
        Per arm, when that displacement first exceeded `SLIP_THRESHOLD_M` [s], else None.
    friction_usage_max
        Max over the pads (f_n > `PAD_LOADED_THRESHOLD_N`) of |f_t| / (μ f_n) [-] (palm grasps),
        else None.
    friction_usage_time_s
        When that maximum occurred [s].
    grasp_stiffness_n_per_m
        Median |f| / |violation| of the weld rows (the stiffness the soft weld realised).
    effort_series
        On every query tick, per arm, max_j |τ_j| / limit_j of that tick's demand [-].
    planned_effort_ratio
        Per arm, the peak effort ratio of the service's nominal solves (its RNEA at the measured
        joint state with the nominal wrench), beside the simulated demand's.
    cpu_s
        Processor time of the loop in this process [s] (the service's is not included): on a
        shared machine the wall time also counts the waits for a core.
    """

    effort_ratio_max: list[float] = field(default_factory=list)
    effort_ratio_joint: list[str] = field(default_factory=list)
    saturated_ticks: list[int] = field(default_factory=list)
    slip_m: list[float] = field(default_factory=list)
    slip_time_s: list[float | None] = field(default_factory=list)
    friction_usage_max: float | None = None
    friction_usage_time_s: float | None = None
    grasp_stiffness_n_per_m: float | None = None
    stiffness_samples: list[float] = field(default_factory=list)
    cpu_s: float = 0.0
    planned_effort_ratio: list[float] = field(default_factory=list)
    effort_series: list[list[float]] = field(default_factory=list)


class MujocoWorld:
    """The simulated scene, its sensors and its ground truth (see the module docstring)."""

    def __init__(self, world: MujocoScenario) -> None:
        mujoco = _mujoco()
        self.mujoco = mujoco
        self.spec = world
        scene = world.scene
        self.model = build_model(scene)
        self.data = mujoco.MjData(self.model)
        m = self.model
        self.arm_count = len(scene.arm_names)
        self.arm_models = [ArmModel(r) for r in scene.robots]
        self.qpos_slices: list[slice] = []
        self.qvel_slices: list[slice] = []
        for arm, model in zip(scene.arm_names, self.arm_models, strict=True):
            first = m.joint(f"{arm}/{model.joint_names[0]}")
            self.qpos_slices.append(slice(int(first.qposadr[0]), int(first.qposadr[0]) + model.nq))
            self.qvel_slices.append(slice(int(first.dofadr[0]), int(first.dofadr[0]) + model.nq))
        load_joint = m.joint("load")
        self.load_qpos = int(load_joint.qposadr[0])
        self.load_dofs = slice(int(load_joint.dofadr[0]), int(load_joint.dofadr[0]) + 6)
        self.load_body = int(m.body("load").id)
        self.hand_bodies = [int(m.body(f"{a}/hand").id) for a in scene.arm_names]
        self.force_adr = [int(m.sensor(f"{a}/force").adr[0]) for a in scene.arm_names]
        self.torque_adr = [int(m.sensor(f"{a}/torque").adr[0]) for a in scene.arm_names]
        self.equality_owner = {
            int(m.equality(f"{a}/grasp").id): i
            for i, a in enumerate(scene.arm_names)
            if scene.grasp.kind == "weld"
        }
        self.geom_owner: dict[int, int] = {}
        if scene.grasp.kind == "palm":
            for i, a in enumerate(scene.arm_names):
                self.geom_owner[int(m.geom(f"{a}/pad").id)] = i
        self.wall_geom = int(m.geom("wall").id) if scene.wall is not None else -1
        self.wall_owner = self.arm_count
        # lookup tables: equality id → arm, geom id → arm or the wall (−1: nobody)
        self._equality_owner_of = np.full(max(int(m.neq), 1), -1)
        for eq, owner in self.equality_owner.items():
            self._equality_owner_of[eq] = owner
        self._geom_owner_of = np.full(int(m.ngeom), -1)
        for geom, owner in self.geom_owner.items():
            self._geom_owner_of[geom] = owner
        if self.wall_geom >= 0:
            self._geom_owner_of[self.wall_geom] = self.wall_owner
        self._equality_type = int(mujoco.mjtConstraint.mjCNSTR_EQUALITY)
        self._contact_type = int(mujoco.mjtConstraint.mjCNSTR_CONTACT_FRICTIONLESS)
        self.reset()

    def reset(self) -> None:
        """Arms at their initial joint positions, the box at its initial pose, all at rest."""
        scene = self.spec.scene
        d = self.data
        d.qpos[:] = 0.0
        d.qvel[:] = 0.0
        for q, rows in zip(scene.q_initial, self.qpos_slices, strict=True):
            d.qpos[rows] = q
        pose = scene.load_in_task
        from .mujoco_scene import wxyz

        d.qpos[self.load_qpos : self.load_qpos + 3] = pose.position
        d.qpos[self.load_qpos + 3 : self.load_qpos + 7] = wxyz(pose.rotation)
        self.mujoco.mj_forward(self.model, d)
        self.hand_on_box_initial = self.hands_in_load()

    def load_pose(self) -> Pose:
        """The box's frame in the task frame (as of the last computed state)."""
        d = self.data
        return Pose(
            np.array(d.xpos[self.load_body]),
            np.array(d.xmat[self.load_body]).reshape(3, 3),
        )

    def hands_in_load(self) -> FloatArray:
        """(n, 3) hand origins in the load frame [m] (for slip)."""
        d = self.data
        load = self.load_pose()
        return np.array([load.rotation.T @ (d.xpos[b] - load.position) for b in self.hand_bodies])

    def sensor_readings(self) -> FloatArray:
        """(n, 6) true wrist readings: the load's wrench on the hand, hand origin, hand axes.

        MuJoCo's force/torque sensor gives the flange's wrench on the (massless) hand, which
        balances the load's wrench on it: the reading is its negative.
        """
        s = self.data.sensordata
        return -np.array(
            [
                np.concatenate([s[f : f + 3], s[t : t + 3]])
                for f, t in zip(self.force_adr, self.torque_adr, strict=True)
            ]
        )

    def true_wrenches(self) -> tuple[FloatArray, float]:
        """(n, 6) each hand's wrench on the load at its true grapple origin, task axes, and the
        normal force the load exerts on the wall [N] (0 without a wall)."""
        m, d = self.model, self.data
        count = self.arm_count
        nefc = int(d.nefc)
        wrenches = np.zeros((count + 1, 6))
        if nefc:
            types = np.asarray(d.efc_type[:nefc])
            ids = np.asarray(d.efc_id[:nefc])
            owners = np.full(nefc, -1)
            equality = types == self._equality_type
            owners[equality] = self._equality_owner_of[ids[equality]]
            contact_rows = types >= self._contact_type
            if np.any(contact_rows) and int(d.ncon):
                pair_owner = self._geom_owner_of[np.asarray(d.contact.geom[: int(d.ncon)])]
                owners[contact_rows] = pair_owner.max(axis=1)[ids[contact_rows]]
            jacobian = np.asarray(d.efc_J[: nefc * m.nv]).reshape(nefc, m.nv)[:, self.load_dofs]
            generalised = jacobian * np.asarray(d.efc_force[:nefc])[:, None]
            for owner in range(count + 1):
                wrenches[owner] = generalised[owners == owner].sum(axis=0)
        load = self.load_pose()
        force = wrenches[:count, :3]
        torque_at_origin = wrenches[:count, 3:] @ load.rotation.T  # body axes → task axes
        grapples = np.array(
            [load.transform_point(g.position) for g in self.spec.scenario.grapples_true_in_load]
        )
        torque = torque_at_origin + cross_rows(load.position - grapples, force)
        wall_n = 0.0
        if self.spec.scene.wall is not None:
            wall_n = -float(self.spec.scene.wall.normal_in_task @ wrenches[count, :3])
        return np.concatenate([force, torque], axis=1), wall_n

    def friction_usage(self) -> float:
        """Max over the pads of |f_t| / (μ f_n) of the pad's total contact force [-].

        The pad's contact points are summed first (MuJoCo spreads one face contact over several
        points, and a lightly loaded corner point sits on its cone's edge while the pad as a
        whole holds); f_n is along the grapple's z axis, μ the pad's friction.
        """
        m, d = self.model, self.data
        result = np.zeros(6)
        totals = np.zeros((self.arm_count, 3))
        for i in range(int(d.ncon)):
            contact = d.contact[i]
            geoms = (int(contact.geom[0]), int(contact.geom[1]))
            arm = next((self.geom_owner[g] for g in geoms if g in self.geom_owner), None)
            if arm is None:
                continue
            self.mujoco.mj_contactForce(m, d, i, result)
            # contact frame rows: normal, two tangents (force on geom1 by geom2... sign below)
            frame = np.asarray(contact.frame).reshape(3, 3)
            force = frame.T @ result[:3]
            totals[arm] += force if geoms[0] in self.geom_owner else -force
        usage = 0.0
        grapples = self.spec.scenario.grapples_true_in_load
        load = self.load_pose()
        for arm, total in enumerate(totals):
            normal = load.rotation @ grapples[arm].rotation[:, 2]
            f_n = abs(float(total @ normal))
            if f_n > PAD_LOADED_THRESHOLD_N:
                f_t = float(np.linalg.norm(total - (total @ normal) * normal))
                usage = max(usage, f_t / (self.spec.scene.grasp.friction * f_n))
        return usage

    def weld_stiffness_samples(self) -> list[float]:
        """|f| / |violation| of each weld's translational rows [N/m] (where it is stretched)."""
        d = self.data
        nefc = int(d.nefc)
        samples = []
        equality = int(self.mujoco.mjtConstraint.mjCNSTR_EQUALITY)
        for eq in self.equality_owner:
            rows = [r for r in range(nefc) if d.efc_type[r] == equality and d.efc_id[r] == eq][:3]
            violation = float(np.linalg.norm(d.efc_pos[rows]))
            if violation > 1e-6:
                samples.append(float(np.linalg.norm(d.efc_force[rows])) / violation)
        return samples

    def step(self, torques: list[FloatArray]) -> None:
        """Apply the joint torques and advance one MuJoCo step."""
        d = self.data
        d.qfrc_applied[:] = 0.0
        for tau, rows in zip(torques, self.qvel_slices, strict=True):
            d.qfrc_applied[rows] = tau
        self.mujoco.mj_step(self.model, d)


class SensorModel:
    """Seeded white noise and constant bias on every wrist-sensor channel."""

    def __init__(self, world: MujocoScenario) -> None:
        errors = world.errors
        self.rng = np.random.default_rng(errors.seed + 1000)
        n = len(world.scene.arm_names)
        self.sigma = np.array(
            [errors.sensor_noise_force_n] * 3 + [errors.sensor_noise_torque_nm] * 3
        )
        bias = np.zeros((n, 6))
        for i in range(n):
            for block, size in (
                (slice(0, 3), errors.sensor_bias_force_n),
                (slice(3, 6), errors.sensor_bias_torque_nm),
            ):
                direction = self.rng.normal(size=3)
                bias[i, block] = size * direction / np.linalg.norm(direction)
        self.bias = bias

    def read(self, true_readings: FloatArray) -> FloatArray:
        """The sensed values of `true_readings` (n, 6)."""
        return true_readings + self.bias + self.sigma * self.rng.normal(size=true_readings.shape)


def truth_item(
    world: MujocoWorld, wrenches: FloatArray, nominal: FloatArray, tick: int
) -> dict[str, Any]:
    """The ground-truth decompose item: true wrenches, true grapples and CoM, true pose."""
    s = world.spec.scenario
    return decompose_request(
        s.arm_names,
        s.grapples_true_in_load,
        s.cost_diagonal,
        s.load.com_in_load,
        world.load_pose(),
        wrenches,
        nominal,
        f"truth-{tick}",
    )


def simulate_mujoco(
    world_spec: MujocoScenario,
    client: ServiceClient,
    options: ControlOptions,
    duration_s: float,
    video_path: str | None = None,
) -> tuple[Coordinator, RunLog, MujocoLog]:
    """Run the MuJoCo world for `duration_s` [s] simulated; return coordinator and logs.

    With `video_path` the run is also rendered offscreen (`video`; outside the timed loop's
    figures only in that rendering takes its share of the wall time).
    """
    scenario = world_spec.scenario
    urdfs = [prepared_urdf(r) for r in world_spec.scene.robots]
    coordinator = Coordinator(scenario, client, options)
    if options.nominal_source == "plan":
        # the arms stand still at their initial joint states: the service plans the run while
        # MuJoCo and the controllers' models are built
        coordinator.arm_robots = [
            robot_object(urdf, robot_spec(name).tool_frame, base, q, np.zeros_like(q))
            for urdf, name, base, q in zip(
                urdfs,
                world_spec.scene.robots,
                scenario.bases_model_in_task,
                world_spec.scene.q_initial,
                strict=True,
            )
        ]
        coordinator.send_plan(duration_s)
    world = MujocoWorld(world_spec)
    recorder = None
    if video_path is not None:
        from .video import VideoRecorder

        recorder = VideoRecorder(world.model, video_path, world_spec.scene.load_in_task.position)
    sensors = SensorModel(world_spec)
    arms = [
        TorqueArm(name, model, gravity_in_model_base(scenario, i), q)
        for i, (name, model, q) in enumerate(
            zip(scenario.arm_names, world.arm_models, world_spec.scene.q_initial, strict=True)
        )
    ]

    def arm_robots() -> list[dict[str, Any]]:
        """Each arm's model, frame, modelled base and current joint state, for solve."""
        d = world.data
        return [
            robot_object(urdf, model.spec.tool_frame, base, d.qpos[qs], d.qvel[vs])
            for urdf, model, base, qs, vs in zip(
                urdfs,
                world.arm_models,
                scenario.bases_model_in_task,
                world.qpos_slices,
                world.qvel_slices,
                strict=True,
            )
        ]

    log = RunLog()
    extra = MujocoLog(
        effort_ratio_max=[0.0] * len(arms),
        effort_ratio_joint=[""] * len(arms),
        saturated_ticks=[0] * len(arms),
        slip_m=[0.0] * len(arms),
        slip_time_s=[None] * len(arms),
    )
    dt = options.dt_s
    ticks = round(duration_s / dt)
    delay = world_spec.errors.command_delay_ticks
    pipeline: deque[list[EffectorCommand]] = deque()
    wait_before = client.total_wait_s()
    started = time.perf_counter()
    cpu_started = time.process_time()
    coordinator.arm_robots = arm_robots()
    sensed = sensors.read(world.sensor_readings())

    def measured_states(tick: int) -> list[Any]:
        d = world.data
        return [
            arm.state(tick * dt, d.qpos[qs], d.qvel[vs], reading)
            for arm, qs, vs, reading in zip(
                arms, world.qpos_slices, world.qvel_slices, sensed, strict=True
            )
        ]

    commands = coordinator.initial_commands(measured_states(0), duration_s)
    for arm, command in zip(arms, commands, strict=True):
        arm.apply(command)
    usage = 0.0
    for tick in range(ticks):
        d = world.data
        states = measured_states(tick)
        truth = None
        query_tick = coordinator.is_query_tick(tick)
        if query_tick or scenario.wall is not None:
            wrenches, wall_n = world.true_wrenches()
        if query_tick:
            if options.nominal_source == "solve":
                coordinator.arm_robots = arm_robots()
            truth = truth_item(world, wrenches, coordinator.nominal(tick * dt)[0], tick)
            if (
                world.geom_owner and tick > 0
            ):  # t = 0: the initial contact solve, before any command
                now = world.friction_usage()
                if now > usage:
                    usage, extra.friction_usage_time_s = now, tick * dt
            extra.stiffness_samples.extend(world.weld_stiffness_samples())
        # The query tick's split is in flight while the arms compute their torques and MuJoCo
        # steps: those use the command of tick − delay, already made (with delay 0 the command
        # is made first). The loop's result is the same as with a blocking update.
        coordinator.begin_update(tick, states, truth)
        if delay == 0:
            pipeline.append(coordinator.finish_update())
        if len(pipeline) >= max(delay, 1):
            for arm, command in zip(arms, pipeline.popleft(), strict=True):
                arm.apply(command)
        pose = world.load_pose()
        torques = []
        tick_ratios = []
        for i, (arm, vs, qs) in enumerate(
            zip(arms, world.qvel_slices, world.qpos_slices, strict=True)
        ):
            demand = arm.torque(d.qpos[qs], d.qvel[vs])
            ratios = np.abs(demand) / arm.model.effort_limit
            j = int(ratios.argmax())
            tick_ratios.append(float(ratios[j]))
            if ratios[j] > extra.effort_ratio_max[i]:
                extra.effort_ratio_max[i] = float(ratios[j])
                extra.effort_ratio_joint[i] = arm.model.joint_names[j]
            if ratios[j] > 1.0:
                extra.saturated_ticks[i] += 1
            torques.append(arm.limited(demand))
        if query_tick:
            extra.effort_series.append(tick_ratios)
        world.step(torques)
        if recorder is not None:
            recorder.capture(world.data, (tick + 1) * dt)
        sensed = sensors.read(world.sensor_readings())
        if delay > 0:
            pipeline.append(coordinator.finish_update())
        log.time_s.append(tick * dt)
        log.counteractive_local_force_n.append(
            float(np.linalg.norm(coordinator.counteractive_local[:, :3]))
        )
        commanded = coordinator.commanded_sample(tick * dt).load_in_task
        log.position_error_m.append(float(np.linalg.norm(pose.position - commanded.position)))
        log.orientation_error_rad.append(
            float(rotation_angle_rad(pose.rotation @ commanded.rotation.T))
        )
        if scenario.wall is not None:
            log.contact_force_n.append(wall_n)
            log.contact_force_estimate_n.append(coordinator.contact_force_estimate_n)
        if world.geom_owner:
            moved = world.hands_in_load() - world.hand_on_box_initial
            for i, grapple in enumerate(scenario.grapples_true_in_load):
                normal = grapple.rotation[:, 2]
                tangential = moved[i] - (moved[i] @ normal) * normal
                extra.slip_m[i] = max(extra.slip_m[i], float(np.linalg.norm(tangential)))
                if extra.slip_m[i] > SLIP_THRESHOLD_M and extra.slip_time_s[i] is None:
                    extra.slip_time_s[i] = (tick + 1) * dt
    coordinator.collect_truth()
    log.loop_wall_s = time.perf_counter() - started
    extra.cpu_s = time.process_time() - cpu_started
    if recorder is not None:
        recorder.close()
    log.query_wall_s = client.total_wait_s() - wait_before
    extra.friction_usage_max = usage if world.geom_owner else None
    extra.planned_effort_ratio = list(coordinator.planned_effort_ratio)
    if extra.stiffness_samples:
        extra.grasp_stiffness_n_per_m = float(np.median(extra.stiffness_samples))
    return coordinator, log, extra


def mujoco_report_fields(
    world_spec: MujocoScenario, extra: MujocoLog, log: RunLog, duration_s: float
) -> dict[str, Any]:
    """The MuJoCo world's additions to the run report (see report.schema.json)."""
    scenario = world_spec.scenario
    names = scenario.arm_names
    scene = world_spec.scene
    wall_s = log.loop_wall_s
    slipped = [m > SLIP_THRESHOLD_M for m in extra.slip_m]
    return {
        "engine": "mujoco",
        "robots": dict(zip(names, scene.robots, strict=True)),
        "effort": {
            "peak_ratio": dict(zip(names, extra.effort_ratio_max, strict=True)),
            "peak_joint": dict(zip(names, extra.effort_ratio_joint, strict=True)),
            "saturated_ticks": dict(zip(names, extra.saturated_ticks, strict=True)),
            "service_peak_ratio": dict(zip(names, extra.planned_effort_ratio, strict=True)),
            "limits": "URDF effort limits; the ratio is the demand's, before the drives limit it",
        },
        "real_time_factor": duration_s / wall_s if wall_s > 0 else 0.0,
        "wall_time_s": wall_s,
        "cpu_time_s": extra.cpu_s,
        "grasp": {
            "kind": scene.grasp.kind,
            "hand_stiffness": list(HAND_STIFFNESS),
            "hand_damping": list(HAND_DAMPING),
            "weld_time_constant_s": scene.grasp.weld_time_constant_s
            if scene.grasp.kind == "weld"
            else None,
            "weld_stiffness_measured_n_per_m": extra.grasp_stiffness_n_per_m,
            "friction": scene.grasp.friction if scene.grasp.kind == "palm" else None,
            "planned_friction": (scenario.limits or {}).get("friction", {}).get("mu"),
            "wall_friction": scene.grasp.wall_friction if scene.wall is not None else None,
        },
        "slip": {
            "threshold_m": SLIP_THRESHOLD_M,
            "max_m": dict(zip(names, extra.slip_m, strict=True)),
            "first_time_s": dict(zip(names, extra.slip_time_s, strict=True)),
            "slipped": any(slipped),
            "friction_usage_max": extra.friction_usage_max,
            "friction_usage_max_time_s": extra.friction_usage_time_s,
        },
        "errors": world_spec.errors.describe(),
        "effort_series": {
            name: [row[i] for row in extra.effort_series] for i, name in enumerate(names)
        },
    }
