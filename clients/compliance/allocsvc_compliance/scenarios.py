"""The three scenarios — ``carry``, ``squeeze``, ``wall`` — and their deliberate modelling errors.

Each scenario holds the *true* world (grapple frames in the load, base frames in the task frame)
and the controller's *model* of it. The model is the nominal design; the world is the design
moved by fixed-size errors in seeded random directions: base frames by `base_error_mm` and
`base_error_deg`, grapple frames by `grapple_error_mm` and `grapple_error_deg`. Hands commanded
from the model through eq. 2 therefore do not fit the real load: pure position control squeezes
it through the stiff grasp springs.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from .environment import Wall
from .grasp import GraspStiffness
from .rigid_body import LoadParameters
from .spatial import FloatArray, Pose, rotation_from_rotvec
from .trajectory import LoadTrajectory

SCENARIOS: tuple[str, ...] = ("carry", "squeeze", "wall")

GRAVITY_IN_TASK = np.array([0.0, 0.0, -9.81])
"""Task-frame gravity [m/s²] (the service's default too)."""


@dataclass(frozen=True)
class ModellingErrors:
    """Sizes of the deliberate kinematic modelling errors (directions are seeded-random).

    Attributes
    ----------
    base_error_mm, base_error_deg
        Translation [mm] and rotation [deg] of every true base frame off its model.
    grapple_error_mm, grapple_error_deg
        Same for every grapple frame in the load.
    seed
        Seed of the directions.
    """

    base_error_mm: float = 2.0
    base_error_deg: float = 0.2
    grapple_error_mm: float = 1.5
    grapple_error_deg: float = 0.2
    seed: int = 6

    def perturb(
        self, poses: list[Pose], mm: float, deg: float, rng: np.random.Generator
    ) -> list[Pose]:
        """`poses` each moved by `mm` [mm] and turned by `deg` [deg] in random directions."""
        moved = []
        for pose in poses:
            d_pos, d_rot = rng.normal(size=3), rng.normal(size=3)
            d_pos *= 1e-3 * mm / np.linalg.norm(d_pos)
            d_rot *= np.radians(deg) / np.linalg.norm(d_rot)
            moved.append(pose.perturbed(d_pos, d_rot))
        return moved


@dataclass(frozen=True)
class Scenario:
    """Everything the simulated world and the controller need for one run.

    Attributes
    ----------
    name
        One of `SCENARIOS`.
    load
        True inertial parameters (the controller uses the same: no dynamic model error).
    arm_names
        Names, in the stacking order of φ.
    grapples_true_in_load, grapples_model_in_load
        Grapple frames G_i in the load frame: the real ones and the controller's model.
    bases_true_in_task, bases_model_in_task
        Base frames of the arms in the task frame: real and modelled.
    trajectory
        Planned load-frame motion.
    grasp
        Grasp spring constants (known to the controller).
    cost_diagonal
        C_i = diag(...) of every arm, task axes [1/N², 1/(N m)²].
    limits
        Per-arm ``limits`` object for solve (friction), or None.
    wall
        The environment spring of the ``wall`` scenario, or None.
    contact_force_n
        Commanded force the load exerts on the wall [N] (wall only).
    settle_time_s
        Start of the window the figures are taken over [s].
    load_model
        The controller's model of the load when it differs from `load` (a parameter error),
        else None.
    robots
        Robot model per arm (the MuJoCo world), empty for ideal effectors.
    """

    name: str
    load: LoadParameters
    arm_names: tuple[str, ...]
    grapples_true_in_load: tuple[Pose, ...]
    grapples_model_in_load: tuple[Pose, ...]
    bases_true_in_task: tuple[Pose, ...]
    bases_model_in_task: tuple[Pose, ...]
    trajectory: LoadTrajectory
    grasp: GraspStiffness
    cost_diagonal: FloatArray
    limits: dict[str, Any] | None = None
    wall: Wall | None = None
    contact_force_n: float = 0.0
    settle_time_s: float = 0.5
    load_model: LoadParameters | None = None
    robots: tuple[str, ...] = ()

    @property
    def load_assumed(self) -> LoadParameters:
        """The load parameters the controller uses (`load_model`, else the true ones)."""
        return self.load_model if self.load_model is not None else self.load

    @property
    def arm_count(self) -> int:
        """n."""
        return len(self.arm_names)

    def describe_errors(self) -> dict[str, Any]:
        """Sizes of the modelling errors actually present (for the report) [mm], [deg]."""

        def sizes(true: tuple[Pose, ...], model: tuple[Pose, ...]) -> dict[str, float]:
            mm = [
                1e3 * float(np.linalg.norm(t.position - m.position))
                for t, m in zip(true, model, strict=True)
            ]
            deg = [
                float(
                    np.degrees(
                        np.arccos(np.clip((np.trace(t.rotation @ m.rotation.T) - 1) / 2, -1, 1))
                    )
                )
                for t, m in zip(true, model, strict=True)
            ]
            return {"max_mm": max(mm), "max_deg": max(deg)}

        return {
            "base": sizes(self.bases_true_in_task, self.bases_model_in_task),
            "grapple": sizes(self.grapples_true_in_load, self.grapples_model_in_load),
        }


def _bases_facing(grapples_in_task: list[Pose], reach_m: float, drop_m: float) -> list[Pose]:
    """A base frame per grapple, `reach_m` outward and `drop_m` below it, x axis towards it."""
    bases = []
    for grapple in grapples_in_task:
        outward = grapple.position.copy()
        outward[2] = 0.0
        outward /= np.linalg.norm(outward)
        position = grapple.position + reach_m * outward - np.array([0.0, 0.0, drop_m])
        yaw = np.arctan2(-outward[1], -outward[0])
        bases.append(Pose(position, rotation_from_rotvec([0.0, 0.0, yaw])))
    return bases


def _build(
    name: str,
    load: LoadParameters,
    grapples: list[Pose],
    trajectory: LoadTrajectory,
    errors: ModellingErrors,
    cost_diagonal: FloatArray,
    **extra: Any,
) -> Scenario:
    start = trajectory.start_in_task
    bases = _bases_facing([start @ g for g in grapples], reach_m=0.45, drop_m=0.25)
    return build_scenario(
        name, load, grapples, bases, trajectory, errors, cost_diagonal, GraspStiffness(), **extra
    )


def build_scenario(
    name: str,
    load: LoadParameters,
    grapples: list[Pose],
    bases: list[Pose],
    trajectory: LoadTrajectory,
    errors: ModellingErrors,
    cost_diagonal: FloatArray,
    grasp: GraspStiffness,
    rng: np.random.Generator | None = None,
    **extra: Any,
) -> Scenario:
    """A scenario whose true frames are the modelled `bases` and `grapples` moved by `errors`.

    The directions come from `rng` (default: a generator seeded with ``errors.seed``), bases
    first, then grapples; arms are named ``arm0``, ``arm1`` …
    """
    rng = rng if rng is not None else np.random.default_rng(errors.seed)
    true_bases = errors.perturb(bases, errors.base_error_mm, errors.base_error_deg, rng)
    true_grapples = errors.perturb(grapples, errors.grapple_error_mm, errors.grapple_error_deg, rng)
    names = tuple(f"arm{i}" for i in range(len(grapples)))
    return Scenario(
        name=name,
        load=load,
        arm_names=names,
        grapples_true_in_load=tuple(true_grapples),
        grapples_model_in_load=tuple(grapples),
        bases_true_in_task=tuple(true_bases),
        bases_model_in_task=tuple(bases),
        trajectory=trajectory,
        grasp=grasp,
        cost_diagonal=cost_diagonal,
        **extra,
    )


def make_scenario(name: str, errors: ModellingErrors | None = None) -> Scenario:
    """The named scenario with `errors` (default `ModellingErrors()`).

    - ``carry``: three arms 120° apart lift a 12 kg plate by 0.15 m while moving it 0.11 m
      sideways and turning it 30° about z and 6° about x (t = 0.3 … 1.3 s).
    - ``squeeze``: two arms hold a 6 kg box between their palms by friction (μ = 0.5, exact
      cone): solve's nominal *must* squeeze; the box is lifted 0.08 m (t = 0.3 … 1.3 s).
    - ``wall``: two arms press an 8 kg box against a wall (k_e = 20 kN/m) with 30 N while
      sliding it 0.10 m along the wall (t = 0.6 … 1.6 s); the contact direction is force-
      controlled at load level (external compliance), the others position-controlled.
    """
    errors = errors or ModellingErrors()
    if name == "carry":
        load = LoadParameters(12.0, np.diag([0.35, 0.45, 0.6]), np.array([0.02, -0.01, -0.03]))
        grapples = [
            Pose(0.3 * np.array([np.cos(a), np.sin(a), 0.0]), rotation_from_rotvec([0.0, 0.0, a]))
            for a in np.radians([0.0, 120.0, 240.0])
        ]
        trajectory = LoadTrajectory(
            Pose(np.array([0.0, 0.0, 0.8]), np.eye(3)),
            displacement_in_task=np.array([0.10, 0.05, 0.15]),
            rotation_in_task_rad=np.array([0.1, 0.0, np.radians(30.0)]),
            start_time_s=0.3,
            duration_s=1.0,
        )
        return _build(name, load, grapples, trajectory, errors, np.array([1, 1, 1, 10, 10, 10.0]))
    if name == "squeeze":
        load = LoadParameters(6.0, np.diag([0.05, 0.04, 0.05]), np.zeros(3))
        grapples = [  # grapple +z points into the box (the contact normal)
            Pose(np.array([0.0, 0.12, 0.0]), rotation_from_rotvec([np.pi / 2, 0.0, 0.0])),
            Pose(np.array([0.0, -0.12, 0.0]), rotation_from_rotvec([-np.pi / 2, 0.0, 0.0])),
        ]
        trajectory = LoadTrajectory(
            Pose(np.array([0.6, 0.0, 0.7]), np.eye(3)),
            displacement_in_task=np.array([0.0, 0.0, 0.08]),
            start_time_s=0.3,
            duration_s=1.0,
        )
        limits = {"friction": {"mu": 0.5, "model": "cone"}}
        return _build(
            name,
            load,
            grapples,
            trajectory,
            errors,
            np.array([1, 1, 1, 10, 10, 10.0]),
            limits=limits,
        )
    if name == "wall":
        load = LoadParameters(8.0, np.diag([0.08, 0.06, 0.1]), np.zeros(3))
        grapples = [
            Pose(np.array([0.0, 0.2, 0.0]), np.eye(3)),
            Pose(np.array([0.0, -0.2, 0.0]), np.eye(3)),
        ]
        start = Pose(np.array([0.5, 0.0, 0.8]), np.eye(3))
        contact = np.array([0.15, 0.0, 0.0])
        wall = Wall(
            normal_in_task=np.array([1.0, 0.0, 0.0]),
            offset_m=float(start.transform_point(contact)[0]) + 0.001,  # 1 mm gap at t = 0
            contact_point_in_load=contact,
        )
        trajectory = LoadTrajectory(
            start, displacement_in_task=np.array([0.0, 0.10, 0.0]), start_time_s=0.6, duration_s=1.0
        )
        return _build(
            name,
            load,
            grapples,
            trajectory,
            errors,
            np.array([1, 1, 1, 10, 10, 10.0]),
            wall=wall,
            contact_force_n=30.0,
        )
    raise ValueError(f"unknown scenario {name!r}; choose one of {', '.join(SCENARIOS)}")


def without_errors(scenario: Scenario) -> Scenario:
    """The scenario with a perfect model (the world equals the model)."""
    return replace(
        scenario,
        grapples_true_in_load=scenario.grapples_model_in_load,
        bases_true_in_task=scenario.bases_model_in_task,
    )


def grapple_positions(load_in_task: Pose, grapples_in_load: tuple[Pose, ...]) -> FloatArray:
    """(n, 3) grapple origins in the task frame [m]."""
    return np.array([load_in_task.transform_point(g.position) for g in grapples_in_load])
