"""Requests to and replies from allocsvc, in its wire contract v1 (docs/design.md §4).

Pure data transforms (numpy ↔ JSON objects), no I/O. Stacking: φ = col_i(f_i, t_i) in
`Scenario.arm_names` order, every wrench the arm's on the load at its grapple origin, task axes.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .scenarios import GRAVITY_IN_TASK, Scenario
from .spatial import FloatArray, Pose, cross3
from .trajectory import LoadSample


def _vec(values: FloatArray) -> list[float]:
    return [float(v) for v in values]


def _arms(
    scenario: Scenario, with_limits: bool, robots: list[dict[str, Any]] | None = None
) -> list[dict[str, Any]]:
    arms = []
    for i, (name, grapple, cost) in enumerate(
        zip(
            scenario.arm_names,
            scenario.grapples_model_in_load,
            np.broadcast_to(scenario.cost_diagonal, (scenario.arm_count, 6)),
            strict=True,
        )
    ):
        arm: dict[str, Any] = {
            "name": name,
            "grapple": grapple.to_wire(),
            "cost": {"diagonal": _vec(cost)},
            "cost_frame": "task",
        }
        if with_limits and scenario.limits is not None:
            arm["limits"] = scenario.limits
        if robots is not None:
            arm["robot"] = robots[i]
        arms.append(arm)
    return arms


def task_wrench(scenario: Scenario, load_in_task: Pose) -> dict[str, list[float]]:
    """What the load must exert on the environment, at the CoM, task axes [N], [N m]."""
    if scenario.wall is None:
        return {"force": [0.0, 0.0, 0.0], "torque": [0.0, 0.0, 0.0]}
    wall = scenario.wall
    force = scenario.contact_force_n * np.asarray(wall.normal_in_task)
    lever = load_in_task.rotation @ (wall.contact_point_in_load - scenario.load_assumed.com_in_load)
    return {"force": _vec(force), "torque": _vec(cross3(lever, force))}


def solve_request(
    scenario: Scenario,
    sample: LoadSample,
    request_id: str,
    robots: list[dict[str, Any]] | None = None,
) -> dict[str, Any]:
    """The nominal force distribution for a planned load state (limits included).

    The load's twist and acceleration are its CoM's (docs/design.md §3), transferred from the
    load-frame origin of `sample`. With `robots` (one wire ``robot`` object per arm) the service
    also returns each arm's joint torques and holds them within the effort limits.
    """
    com_velocity, com_acceleration = sample.com_motion(scenario.load_assumed.com_in_load)
    load = {
        **scenario.load_assumed.to_wire(),
        "pose": sample.load_in_task.to_wire(),
        "twist": {"linear": _vec(com_velocity), "angular": _vec(sample.angular_velocity_in_task)},
        "acceleration": {
            "linear": _vec(com_acceleration),
            "angular": _vec(sample.angular_acceleration_in_task),
        },
    }
    return {
        "id": request_id,
        "load": load,
        "gravity": _vec(GRAVITY_IN_TASK),
        "task_wrench": task_wrench(scenario, sample.load_in_task),
        "arms": _arms(scenario, with_limits=True, robots=robots),
    }


def plan_request(
    scenario: Scenario,
    rate_hz: float,
    until_s: float,
    request_id: str,
    robots: list[dict[str, Any]] | None = None,
) -> dict[str, Any]:
    """One ``plan`` for the whole run: the load's planned samples at `rate_hz` from 0 to at
    least `until_s` [s], every arm at its *modelled* base and grapple (limits included).

    The reply gives, per arm and sample, the nominal hand motion (eq. 2: pose, twist and
    acceleration in the arm's base frame) and the nominal wrench of the same allocation as
    ``solve``; with `robots`, also IK joint states and joint torques within the effort limits.
    The commanded contact force enters as the constant ``task_wrench`` (the plan's load does
    not turn in the wall scenario). The plan is asked without the service's cross-check
    (``options.cross_check`` false, as for a batch): it is hundreds of solves, each answer
    solver-certified all the same, and re-solving every sample with a second solver would
    multiply the plan's time several times over (friction cones especially) before the loop
    can start.
    """
    count = int(np.ceil(until_s * rate_hz - 1e-9)) + 1
    samples = []
    for k in range(count):
        sample = scenario.trajectory.sample(k / rate_hz)
        samples.append(
            {
                "t": k / rate_hz,
                "pose": sample.load_in_task.to_wire(),
                "twist": {
                    "linear": _vec(sample.velocity_in_task),
                    "angular": _vec(sample.angular_velocity_in_task),
                },
                "acceleration": {
                    "linear": _vec(sample.acceleration_in_task),
                    "angular": _vec(sample.angular_acceleration_in_task),
                },
            }
        )
    arms = _arms(scenario, with_limits=True, robots=robots)
    for arm, base in zip(arms, scenario.bases_model_in_task, strict=True):
        arm["base"] = base.to_wire()
    start = scenario.trajectory.sample(0.0).load_in_task
    return {
        "id": request_id,
        "trajectory": {"samples": samples},
        "load": scenario.load_assumed.to_wire(),
        "gravity": _vec(GRAVITY_IN_TASK),
        "task_wrench": task_wrench(scenario, start),
        "arms": arms,
        "options": {"cross_check": False},
    }


def distribution_request(scenario: Scenario, load_in_task: Pose, request_id: str) -> dict[str, Any]:
    """A closed-form solve at `load_in_task` asking only for D (``return_distribution``).

    D depends on the geometry and the costs alone, so the dynamics are left at their defaults.
    """
    return {
        "id": request_id,
        "load": {**scenario.load_assumed.to_wire(), "pose": load_in_task.to_wire()},
        "arms": _arms(scenario, with_limits=False),
        "options": {"method": "closed_form", "return_distribution": True},
    }


def robot_object(
    urdf: str, frame: str, base_in_task: Pose, q: FloatArray, dq: FloatArray
) -> dict[str, Any]:
    """A wire ``robot`` object: URDF text, the frame held at the grapple, base, joint state."""
    return {
        "urdf": urdf,
        "frame": frame,
        "base": base_in_task.to_wire(),
        "q": _vec(q),
        "dq": _vec(dq),
        "enforce_effort_limit": True,
    }


def decompose_request(
    arm_names: tuple[str, ...],
    grapples_in_load: tuple[Pose, ...],
    cost_diagonal: FloatArray,
    com_in_load: FloatArray,
    load_in_task: Pose,
    measured: FloatArray,
    nominal: FloatArray,
    request_id: str,
) -> dict[str, Any]:
    """Physical split of `measured` (n, 6) relative to `nominal` (n, 6), solve's convention."""
    costs = np.broadcast_to(cost_diagonal, (len(arm_names), 6))
    return {
        "id": request_id,
        "load": {"com": _vec(com_in_load), "pose": load_in_task.to_wire()},
        "arms": [
            {"name": n, "grapple": g.to_wire(), "cost": {"diagonal": _vec(c)}, "cost_frame": "task"}
            for n, g, c in zip(arm_names, grapples_in_load, costs, strict=True)
        ],
        "measured": [named_wrench(n, w) for n, w in zip(arm_names, measured, strict=True)],
        "nominal": [named_wrench(n, w) for n, w in zip(arm_names, nominal, strict=True)],
        "split": "physical",
    }


def named_wrench(name: str, wrench: FloatArray) -> dict[str, Any]:
    """``{"name", "force", "torque"}`` of a 6-vector."""
    return {"name": name, "force": _vec(wrench[:3]), "torque": _vec(wrench[3:])}


def arm_wrenches(
    reply: dict[str, Any], names: tuple[str, ...], member: str | None = None
) -> FloatArray:
    """(n, 6) wrenches of a solve reply's ``arms`` (or of ``arms[i][member]`` for decompose)."""
    by_name = {arm["name"]: arm if member is None else arm[member] for arm in reply["arms"]}
    return np.array([by_name[n]["force"] + by_name[n]["torque"] for n in names], dtype=float)


def distribution(reply: dict[str, Any], arm_count: int) -> FloatArray:
    """D (6n × 6) of a solve reply made with ``return_distribution``."""
    matrix = np.asarray(reply["distribution"], dtype=float)
    if matrix.shape != (6 * arm_count, 6):
        raise ValueError(f"distribution has shape {matrix.shape}, expected ({6 * arm_count}, 6)")
    return matrix


def counteractive_projector(d_matrix: FloatArray, cost_matrix: FloatArray) -> FloatArray:
    """P⁻ = I − D (Dᵀ C D)⁻¹ Dᵀ C: the physical (C-orthogonal) counter-active projector.

    With D = C⁻¹ Bᵀ M⁻¹ (eq. 19b/24b) one has Dᵀ C D = M⁻¹ and (Dᵀ C D)⁻¹ Dᵀ C = B, so this is
    I − D·B — decompose's physical split — built from the service's D and the client's own C,
    without the client knowing B.
    """
    dtc = d_matrix.T @ cost_matrix
    return np.eye(d_matrix.shape[0]) - d_matrix @ np.linalg.solve(dtc @ d_matrix, dtc)
