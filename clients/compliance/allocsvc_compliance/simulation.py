"""The simulated world and the lock-step loop: load, grasp springs, wall, robots, coordinator.

One tick k (t = k·dt, dt = 1 ms by default):

1. the world evaluates the grasp springs from the load state and the hands (``Base_true ·
   H_i``): the true wrenches on the load and the wrist-sensor readings;
2. the coordinator reads the robot states (hand poses, and the sensor readings of the previous
   tick — one tick of measurement latency) and returns the commands for t + dt, querying the
   service on query ticks;
3. the world integrates the load over dt (symplectic Euler, `rigid_body`);
4. every robot steps by dt with its new sensor reading and command (`VirtualRobot.step`).

Wall-clock time is measured around the whole loop (the loop rate) and around the queries.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .controller import ControlOptions, Coordinator
from .effector import EffectorState, IdealEffector, VirtualRobot
from .grasp import GraspWrenches, grasp_wrenches, net_wrench_at_com
from .rigid_body import RigidLoad
from .scenarios import GRAVITY_IN_TASK, Scenario
from .service_client import ServiceClient
from .spatial import FloatArray, cross3, rotation_angle_rad
from .wire import decompose_request


class World:
    """The true physics: the load, the real grapple and base frames, the wall."""

    def __init__(self, scenario: Scenario) -> None:
        self.scenario = scenario
        self.load = RigidLoad.at_pose(scenario.load, scenario.trajectory.sample(0.0).load_in_task)
        self.contact_force_n = 0.0

    def grasp(self, states: list[EffectorState]) -> GraspWrenches:
        """Grasp-spring wrenches for the current load state and the robots' hands."""
        s = self.scenario
        load_pose = self.load.pose()
        com = self.load.com_in_task
        omega = self.load.angular_velocity_in_task
        hand_p, hand_r, hand_v, grapple_p, grapple_r, grapple_v = [], [], [], [], [], []
        for base, grapple, state in zip(
            s.bases_true_in_task, s.grapples_true_in_load, states, strict=True
        ):
            hand = base @ state.hand_in_base
            hand_p.append(hand.position)
            hand_r.append(hand.rotation)
            twist = state.twist_in_base
            hand_v.append(np.concatenate([base.rotation @ twist[:3], base.rotation @ twist[3:]]))
            g = load_pose @ grapple
            grapple_p.append(g.position)
            grapple_r.append(g.rotation)
            grapple_v.append(
                np.concatenate(
                    [self.load.com_velocity_in_task + cross3(omega, g.position - com), omega]
                )
            )
        return grasp_wrenches(
            s.grasp,
            np.array(hand_p),
            np.array(hand_r),
            np.array(hand_v),
            np.array(grapple_p),
            np.array(grapple_r),
            np.array(grapple_v),
        )

    def step(self, wrenches: GraspWrenches, dt_s: float) -> None:
        """Integrate the load over `dt_s` [s] under the grasp wrenches, gravity and the wall."""
        com = self.load.com_in_task
        force, torque = net_wrench_at_com(
            wrenches.on_load_in_task, wrenches.grapple_positions_in_task, com
        )
        wall = self.scenario.wall
        if wall is not None:
            pose = self.load.pose()
            point = pose.transform_point(wall.contact_point_in_load)
            velocity = self.load.com_velocity_in_task + cross3(
                self.load.angular_velocity_in_task, point - com
            )
            self.contact_force_n = wall.contact_force_n(point, velocity)
            wall_force, wall_torque = wall.reaction_on_load(self.contact_force_n, point, com)
            force, torque = force + wall_force, torque + wall_torque
        self.load.step(force, torque, GRAVITY_IN_TASK, dt_s)


@dataclass
class RunLog:
    """Time series of one run (1 kHz unless said).

    Attributes
    ----------
    time_s
        Tick times [s].
    counteractive_local_force_n
        ‖(f⁻_1 … f⁻_n)‖ of the φ⁻ the law used (service on query ticks, P⁻ between) [N].
    position_error_m, orientation_error_rad
        True load frame vs the commanded load pose.
    contact_force_n, contact_force_estimate_n
        Wall force from the simulation and the coordinator's estimate [N] (wall only).
    loop_wall_s, query_wall_s
        Wall-clock time of the loop, and the part of it spent blocked waiting for service
        replies [s].
    """

    time_s: list[float] = field(default_factory=list)
    counteractive_local_force_n: list[float] = field(default_factory=list)
    position_error_m: list[float] = field(default_factory=list)
    orientation_error_rad: list[float] = field(default_factory=list)
    contact_force_n: list[float] = field(default_factory=list)
    contact_force_estimate_n: list[float] = field(default_factory=list)
    loop_wall_s: float = 0.0
    query_wall_s: float = 0.0


def truth_request(
    scenario: Scenario, world: World, wrenches: GraspWrenches, nominal: FloatArray, tick: int
) -> dict[str, Any]:
    """A decompose item for the ground truth: true geometry, true wrenches (for the report)."""
    return decompose_request(
        scenario.arm_names,
        scenario.grapples_true_in_load,
        scenario.cost_diagonal,
        scenario.load.com_in_load,
        world.load.pose(),
        wrenches.on_load_in_task,
        nominal,
        f"truth-{tick}",
    )


def make_robots(
    scenario: Scenario, remote: dict[str, VirtualRobot] | None = None
) -> list[VirtualRobot]:
    """One robot per arm: in process, or the given remote proxy for that name."""
    remote = remote or {}
    return [remote.get(name) or IdealEffector(name) for name in scenario.arm_names]


def simulate(
    scenario: Scenario,
    client: ServiceClient,
    options: ControlOptions,
    duration_s: float,
    robots: list[VirtualRobot] | None = None,
) -> tuple[Coordinator, RunLog]:
    """Run `scenario` for `duration_s` [s] of simulated time; return the coordinator and log."""
    robots = robots if robots is not None else make_robots(scenario)
    world = World(scenario)
    coordinator = Coordinator(scenario, client, options)
    log = RunLog()
    dt = options.dt_s
    ticks = round(duration_s / dt)
    wait_before = client.total_wait_s()
    started = time.perf_counter()
    commands = coordinator.initial_commands()
    states = [
        robot.step(0.0, np.zeros(6), cmd) for robot, cmd in zip(robots, commands, strict=True)
    ]
    for tick in range(ticks):
        wrenches = world.grasp(states)
        truth = None
        if coordinator.is_query_tick(tick):
            truth = truth_request(
                scenario, world, wrenches, coordinator.nominal(tick * dt)[0], tick
            )
        commands = coordinator.update(tick, states, truth)
        log.time_s.append(tick * dt)
        log.counteractive_local_force_n.append(
            float(np.linalg.norm(coordinator.counteractive_local[:, :3]))
        )
        commanded = coordinator.commanded_sample(tick * dt).load_in_task
        pose = world.load.pose()
        log.position_error_m.append(float(np.linalg.norm(pose.position - commanded.position)))
        log.orientation_error_rad.append(
            float(rotation_angle_rad(pose.rotation @ commanded.rotation.T))
        )
        world.step(wrenches, dt)
        if scenario.wall is not None:
            log.contact_force_n.append(world.contact_force_n)
            log.contact_force_estimate_n.append(coordinator.contact_force_estimate_n)
        states = [
            robot.step(dt, sensor, cmd)
            for robot, sensor, cmd in zip(robots, wrenches.sensor_in_hand, commands, strict=True)
        ]
    coordinator.collect_truth()
    log.loop_wall_s = time.perf_counter() - started
    log.query_wall_s = client.total_wait_s() - wait_before
    return coordinator, log
