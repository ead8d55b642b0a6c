"""Seeded random poses, mounts and waypoint trajectories for the motion tests."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from allocsvc.core.spatial import rotation_from_quaternion
from allocsvc.motion.hands import ArmMount
from allocsvc.motion.trajectory import Interpolation, Waypoint, WaypointTrajectory


def random_pose(rng: np.random.Generator, scale_m: float = 1.0) -> pin.SE3:
    """A pose with a uniformly random rotation and a position in [−scale, scale]³ [m]."""
    quaternion = rng.normal(size=4)
    quaternion /= np.linalg.norm(quaternion)
    return pin.SE3(rotation_from_quaternion(quaternion), rng.uniform(-scale_m, scale_m, 3))


def random_mount(rng: np.random.Generator, name: str) -> ArmMount:
    """An arm with random base, grapple and hand-in-grapple transforms."""
    return ArmMount(
        name=name,
        transform_base_to_task=random_pose(rng, 2.0),
        transform_grapple_to_load=random_pose(rng, 0.5),
        transform_hand_to_grapple=random_pose(rng, 0.1),
    )


def random_trajectory(
    rng: np.random.Generator,
    n_waypoints: int = 5,
    interpolation: Interpolation = "decoupled",
    stops: bool = False,
) -> WaypointTrajectory:
    """Waypoints at random increasing times; consecutive rotations differ by < 90° per step.

    Rotation steps well below π keep every segment's shortest rotation unambiguous.
    """
    times = np.concatenate([[0.0], np.cumsum(rng.uniform(0.3, 1.5, n_waypoints - 1))])
    transform = random_pose(rng)
    waypoints = []
    for index, t in enumerate(times):
        stop = stops and index not in (0, n_waypoints - 1) and bool(rng.integers(2))
        waypoints.append(Waypoint(float(t), transform, stop))
        axis = rng.normal(size=3)
        step = pin.SE3(
            pin.exp3(axis / np.linalg.norm(axis) * rng.uniform(0.1, 1.5)),
            rng.uniform(-0.5, 0.5, 3),
        )
        transform = transform * step
    return WaypointTrajectory(waypoints, interpolation)


def times_away_from_knots(
    trajectory: WaypointTrajectory, count: int, margin_s: float, rng: np.random.Generator
) -> np.ndarray:
    """Random times at least `margin_s` from every knot (finite differences stay in one piece)."""
    knots = trajectory.basis.knots_s
    out: list[float] = []
    while len(out) < count:
        t = float(rng.uniform(knots[0] + margin_s, knots[-1] - margin_s))
        if np.min(np.abs(knots - t)) > margin_s:
            out.append(t)
    return np.array(out)
