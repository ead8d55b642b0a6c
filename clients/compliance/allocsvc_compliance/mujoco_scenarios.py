"""The MuJoCo world's scenarios (``carry``, ``squeeze``, ``wall``) and what the controller gets
wrong.

Each builds the same `Scenario` the coordinator runs on (true and modelled frames, the plan, the
load) plus the `SceneSpec` MuJoCo simulates, for real arms (``--robots ur5,ur5``) standing
around the load: every base outward of its grapple and below it (`RobotSpec.reach_m`,
`RobotSpec.rise_m`: 0.45 m and 0.25 m for a UR5), its x axis towards the load; the hand (tool
frame) holds the grapple with its z axis pointing into the load, x up. The initial joint
positions come from inverse kinematics on the true frames.

`WorldErrors` lists every error the controller lives with, each stated and seeded: kinematic
(base and grapple frames, as in the fast world), wrist-sensor noise and bias, a command delay,
the grasp stiffness it assumes, and the load's mass, CoM and inertia.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from .environment import Wall
from .grasp import GraspStiffness
from .mujoco_scene import Grasp, SceneSpec, WallGeometry
from .rigid_body import LoadParameters
from .robot_models import ArmModel, robot_spec
from .scenarios import GRAVITY_IN_TASK, ModellingErrors, Scenario, build_scenario
from .spatial import FloatArray, Pose, rotation_from_rotvec
from .trajectory import LoadTrajectory

HAND_STIFFNESS = (6000.0, 6000.0, 6000.0, 300.0, 300.0, 300.0)
"""Cartesian impedance K of every hand [N/m ×3, N m/rad ×3]: what a UR5 or a Panda realises
under torque control (several kN/m), not an industrial position servo."""

HAND_DAMPING = (200.0, 200.0, 200.0, 8.0, 8.0, 8.0)
"""Cartesian damping D of every hand [N s/m ×3, N m s/rad ×3]."""


@dataclass(frozen=True)
class WorldErrors:
    """Everything the controller does not know exactly (sizes stated, directions seeded).

    Attributes
    ----------
    kinematic
        Base and grapple frame errors (sizes [mm], [deg]) and the seed of all directions.
    sensor_noise_force_n, sensor_noise_torque_nm
        Standard deviation of the white noise on every wrist-sensor channel [N], [N m].
    sensor_bias_force_n, sensor_bias_torque_nm
        Size of each sensor's constant bias (random direction) [N], [N m].
    command_delay_ticks
        Ticks between the coordinator's command and the arm applying it (1 tick = 1 ms).
    stiffness_error
        The coordinator assumes the grasp stiffness (1 + e) K (K the commanded impedance) [-].
    mass_error, inertia_error
        Relative error of the modelled mass and inertia [-].
    com_error_mm
        Error of the modelled CoM (random direction) [mm].
    """

    kinematic: ModellingErrors = field(
        default_factory=lambda: ModellingErrors(
            base_error_mm=5.0, base_error_deg=0.2, grapple_error_mm=2.0, grapple_error_deg=0.2
        )
    )
    sensor_noise_force_n: float = 0.2
    sensor_noise_torque_nm: float = 0.01
    sensor_bias_force_n: float = 0.2
    sensor_bias_torque_nm: float = 0.01
    command_delay_ticks: int = 2
    stiffness_error: float = 0.3
    mass_error: float = 0.05
    inertia_error: float = 0.1
    com_error_mm: float = 5.0

    @property
    def seed(self) -> int:
        """The seed of every random direction and of the sensor noise."""
        return self.kinematic.seed

    def describe(self) -> dict[str, Any]:
        """The stated sizes, for the report."""
        k = self.kinematic
        return {
            "seed": k.seed,
            "base_error_mm": k.base_error_mm,
            "base_error_deg": k.base_error_deg,
            "grapple_error_mm": k.grapple_error_mm,
            "grapple_error_deg": k.grapple_error_deg,
            "sensor_noise_force_n": self.sensor_noise_force_n,
            "sensor_noise_torque_nm": self.sensor_noise_torque_nm,
            "sensor_bias_force_n": self.sensor_bias_force_n,
            "sensor_bias_torque_nm": self.sensor_bias_torque_nm,
            "command_delay_ticks": self.command_delay_ticks,
            "stiffness_error": self.stiffness_error,
            "mass_error": self.mass_error,
            "inertia_error": self.inertia_error,
            "com_error_mm": self.com_error_mm,
        }

    def scaled(self, factor: float) -> WorldErrors:
        """Every error size times `factor` (the delay stays)."""
        k = self.kinematic
        return replace(
            self,
            kinematic=replace(
                k,
                base_error_mm=factor * k.base_error_mm,
                base_error_deg=factor * k.base_error_deg,
                grapple_error_mm=factor * k.grapple_error_mm,
                grapple_error_deg=factor * k.grapple_error_deg,
            ),
            sensor_noise_force_n=factor * self.sensor_noise_force_n,
            sensor_noise_torque_nm=factor * self.sensor_noise_torque_nm,
            sensor_bias_force_n=factor * self.sensor_bias_force_n,
            sensor_bias_torque_nm=factor * self.sensor_bias_torque_nm,
            stiffness_error=factor * self.stiffness_error,
            mass_error=factor * self.mass_error,
            inertia_error=factor * self.inertia_error,
            com_error_mm=factor * self.com_error_mm,
        )


@dataclass(frozen=True)
class MujocoScenario:
    """A scenario of the MuJoCo world: the coordinator's view and the simulator's truth."""

    scenario: Scenario
    scene: SceneSpec
    errors: WorldErrors


def inward_grapple(angle_rad: float, radius_m: float) -> Pose:
    """A grapple on the load's side at `angle_rad` about z: z axis into the load, x axis up."""
    outward = np.array([np.cos(angle_rad), np.sin(angle_rad), 0.0])
    z_axis = -outward
    x_axis = np.array([0.0, 0.0, 1.0])
    return Pose(radius_m * outward, np.column_stack([x_axis, np.cross(z_axis, x_axis), z_axis]))


def _bases(grapples_in_task: list[Pose], robots: tuple[str, ...]) -> list[Pose]:
    bases = []
    for grapple, robot in zip(grapples_in_task, robots, strict=True):
        spec = robot_spec(robot)
        outward = grapple.position.copy()
        outward[2] = 0.0
        outward /= np.linalg.norm(outward)
        position = grapple.position + spec.reach_m * outward - np.array([0.0, 0.0, spec.rise_m])
        yaw = float(np.arctan2(-outward[1], -outward[0]))
        bases.append(Pose(position, rotation_from_rotvec([0.0, 0.0, yaw])))
    return bases


def _load_model(
    load: LoadParameters, errors: WorldErrors, rng: np.random.Generator
) -> LoadParameters:
    direction = rng.normal(size=3)
    direction /= np.linalg.norm(direction)
    return LoadParameters(
        mass_kg=load.mass_kg * (1.0 + errors.mass_error),
        inertia_in_load=load.inertia_in_load * (1.0 + errors.inertia_error),
        com_in_load=load.com_in_load + 1e-3 * errors.com_error_mm * direction,
    )


def box_inertia(mass_kg: float, half_size_m: FloatArray) -> FloatArray:
    """Inertia of a solid box about its centre [kg m²]."""
    a, b, c = (2.0 * np.asarray(half_size_m)) ** 2
    return mass_kg / 12.0 * np.diag([b + c, a + c, a + b])


def make_mujoco_scenario(
    name: str, robots: tuple[str, ...], errors: WorldErrors | None = None
) -> MujocoScenario:
    """The named MuJoCo scenario for `robots` (one per arm).

    - ``carry``: two or three arms (evenly around the load) weld-grasp a 6 kg box and lift it
      0.12 m while moving it (0.06, 0.04) m and turning it 20° about z and 5° about x
      (t = 0.3 … 1.3 s).
    - ``squeeze``: two arms hold a 3 kg box between palm pads by friction (true μ = 0.5; solve
      plans with μ = 0.3, a margin against slipping) and lift it 0.08 m off a table
      (t = 0.3 … 1.3 s).
    - ``wall``: two arms weld-grasp a 4 kg box, press it through a rounded bumper with 30 N
      against a frictionless wall and slide it 0.10 m along the wall (t = 0.6 … 1.6 s). (With
      friction 0.2 the contact chatters while it slides — stick-slip the controller is not
      designed for; `Grasp.wall_friction` sets it.)
    """
    errors = errors or WorldErrors()
    n = len(robots)
    wall_geometry: WallGeometry | None = None
    extra: dict[str, Any] = {}
    grasp = Grasp(kind="weld")
    if name == "carry":
        if n not in (2, 3):
            raise ValueError("carry needs 2 or 3 robots")
        half = np.array([0.2, 0.15, 0.06])
        load = LoadParameters(6.0, box_inertia(6.0, half), np.array([0.015, -0.01, -0.01]))
        angles = np.radians([0.0, 180.0]) if n == 2 else np.radians([0.0, 120.0, 240.0])
        grapples = [inward_grapple(float(a), 0.2) for a in angles]
        trajectory = LoadTrajectory(
            Pose(np.array([0.0, 0.0, 0.6]), np.eye(3)),
            displacement_in_task=np.array([0.06, 0.04, 0.12]),
            rotation_in_task_rad=np.radians([5.0, 0.0, 20.0]),
            start_time_s=0.3,
            duration_s=1.0,
        )
    elif name == "squeeze":
        if n != 2:
            raise ValueError("squeeze needs 2 robots")
        half = np.array([0.08, 0.12, 0.08])
        load = LoadParameters(3.0, box_inertia(3.0, half), np.zeros(3))
        grapples = [inward_grapple(np.pi / 2, 0.12), inward_grapple(-np.pi / 2, 0.12)]
        trajectory = LoadTrajectory(
            Pose(np.array([0.0, 0.0, 0.6]), np.eye(3)),
            displacement_in_task=np.array([0.0, 0.0, 0.08]),
            start_time_s=0.3,
            duration_s=1.0,
        )
        grasp = Grasp(kind="palm", friction=0.5)
        extra["limits"] = {"friction": {"mu": 0.3, "model": "cone"}}
    elif name == "wall":
        if n != 2:
            raise ValueError("wall needs 2 robots")
        half = np.array([0.1, 0.15, 0.08])
        load = LoadParameters(4.0, box_inertia(4.0, half), np.zeros(3))
        grapples = [inward_grapple(np.pi / 2, 0.15), inward_grapple(-np.pi / 2, 0.15)]
        start = Pose(np.array([0.0, 0.0, 0.6]), np.eye(3))
        contact = np.array([half[0] + 0.01, 0.0, 0.0])  # the bumper's tip, 1 cm out of the face
        normal = np.array([1.0, 0.0, 0.0])
        offset = float(start.transform_point(contact)[0]) + 0.001  # 1 mm gap at t = 0
        wall_geometry = WallGeometry(normal, offset, contact)
        extra["wall"] = Wall(normal_in_task=normal, offset_m=offset, contact_point_in_load=contact)
        extra["contact_force_n"] = 30.0
        trajectory = LoadTrajectory(
            start, displacement_in_task=np.array([0.0, 0.10, 0.0]), start_time_s=0.6, duration_s=1.0
        )
    else:
        raise ValueError(f"unknown scenario {name!r}; choose one of carry, squeeze, wall")
    start = trajectory.start_in_task
    rng = np.random.default_rng(errors.seed)
    assumed = (1.0 + errors.stiffness_error) * np.array(HAND_STIFFNESS)
    scenario = build_scenario(
        name,
        load,
        grapples,
        _bases([start @ g for g in grapples], robots),
        trajectory,
        errors.kinematic,
        np.array([1, 1, 1, 10, 10, 10.0]),
        GraspStiffness(
            translational_n_per_m=float(assumed[0]), rotational_nm_per_rad=float(assumed[3])
        ),
        rng,
        robots=robots,
        **extra,
    )
    scenario = replace(scenario, load_model=_load_model(load, errors, rng))
    arm_names = scenario.arm_names
    true_bases, true_grapples = scenario.bases_true_in_task, scenario.grapples_true_in_load
    q_initial = []
    for robot, base, grapple in zip(robots, true_bases, true_grapples, strict=True):
        target = base.inverse() @ start @ grapple
        q_initial.append(ArmModel(robot).inverse_kinematics(target))
    scene = SceneSpec(
        robots=robots,
        arm_names=arm_names,
        bases_in_task=tuple(true_bases),
        grapples_in_load=tuple(true_grapples),
        load_in_task=start,
        box_half_size_m=half,
        mass_kg=load.mass_kg,
        com_in_load=load.com_in_load,
        inertia_in_load=load.inertia_in_load,
        grasp=grasp,
        wall=wall_geometry,
        q_initial=tuple(q_initial),
        table=grasp.kind == "palm",
    )
    return MujocoScenario(scenario, scene, errors)


def gravity_in_model_base(scenario: Scenario, arm: int) -> FloatArray:
    """Task gravity in arm `arm`'s modelled base axes [m/s²] (what its controller assumes)."""
    return np.asarray(scenario.bases_model_in_task[arm].rotation.T @ GRAVITY_IN_TASK)
