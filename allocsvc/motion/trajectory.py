"""The load's trajectory: load-frame states along time, from waypoints or from samples.

Reference point and axes (docs/design.md §3): a trajectory state is the pose of the load frame L in
the task frame R, the velocity of L's origin and L's angular velocity ω, and the ordinary
(classical) acceleration of L's origin and ω̇ — all in task axes.

Waypoints are joined in cumulative form (Kim, Kim & Shin 1995 style, with interpolating basis
functions): with segment motions Δ_k from waypoint k−1 to k and the C³ step functions β_k of
`timelaw`,

- ``decoupled``: p(t) = p_0 + Σ_k β_k(t)·(p_k − p_{k−1}),  R(t) = R_0 · Π_k exp(β_k(t)·ω_k),
  ω_k = log(R_{k−1}ᵀ R_k) — straight line for the origin and slerp for the rotation;
- ``screw``: L(t) = L_0 · Π_k exp6(β_k(t)·ξ_k), ξ_k = log6(L_{k−1}⁻¹ L_k) — a screw motion.

β_k(t_j) = [j ≥ k] makes the curve pass through every waypoint. Between two stops a segment
is exactly its primitive (line + slerp, or screw); without a stop neighbouring primitives blend
near the waypoint, which is what passing through it without stopping requires. Each segment
turns by the shortest rotation (< π): insert a waypoint to turn further.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from .timelaw import Ends, StepBasis, step_basis

Array = NDArray[np.float64]

Interpolation = Literal["decoupled", "screw"]

SMALL_ANGLE = 1e-6
"""Below this rotation angle [rad] the exp maps use their Taylor series."""


@dataclass(frozen=True)
class LoadFrameStates:
    """Load-frame states at K times, task axes (module docstring), shapes (K, …).

    Attributes
    ----------
    times_s
        t [s], shape (K,).
    rotations_load_to_task
        R_L, shape (K, 3, 3).
    positions_in_task
        Origin of L in R [m], shape (K, 3).
    velocities_in_task
        Velocity of L's origin [m/s], shape (K, 3).
    angular_velocities_in_task
        ω [rad/s], shape (K, 3).
    accelerations_in_task
        Ordinary acceleration of L's origin [m/s²], shape (K, 3).
    angular_accelerations_in_task
        ω̇ [rad/s²], shape (K, 3).
    """

    times_s: Array
    rotations_load_to_task: Array
    positions_in_task: Array
    velocities_in_task: Array
    angular_velocities_in_task: Array
    accelerations_in_task: Array
    angular_accelerations_in_task: Array

    def __len__(self) -> int:
        return int(self.times_s.size)

    def transform_load_to_task(self, index: int) -> pin.SE3:
        """L(t_index) as a pin.SE3."""
        return pin.SE3(self.rotations_load_to_task[index], self.positions_in_task[index])

    def select(self, indices: Sequence[int] | NDArray[np.int_]) -> LoadFrameStates:
        """The states at `indices` (indices into the K samples)."""
        index = np.asarray(indices, dtype=int).reshape(-1)
        return LoadFrameStates(
            times_s=self.times_s[index],
            rotations_load_to_task=self.rotations_load_to_task[index],
            positions_in_task=self.positions_in_task[index],
            velocities_in_task=self.velocities_in_task[index],
            angular_velocities_in_task=self.angular_velocities_in_task[index],
            accelerations_in_task=self.accelerations_in_task[index],
            angular_accelerations_in_task=self.angular_accelerations_in_task[index],
        )


@dataclass(frozen=True)
class Waypoint:
    """A pose the load frame passes through.

    Attributes
    ----------
    time_s
        t [s].
    transform_load_to_task
        L(t).
    stop
        True: the load is at rest there (velocity and acceleration zero).
    """

    time_s: float
    transform_load_to_task: pin.SE3
    stop: bool = False


def _exp3(rotation_vectors: Array) -> Array:
    """Batched exp of so(3): rotation matrices of rotation vectors (K, 3) [rad]."""
    theta = np.linalg.norm(rotation_vectors, axis=1)
    small = theta < SMALL_ANGLE
    safe = np.where(small, 1.0, theta)
    a = np.where(small, 1.0 - theta**2 / 6.0, np.sin(safe) / safe)
    b = np.where(small, 0.5 - theta**2 / 24.0, (1.0 - np.cos(safe)) / safe**2)
    k = _skews(rotation_vectors)
    return np.asarray(np.eye(3)[None] + a[:, None, None] * k + b[:, None, None] * (k @ k))


def _exp6(twists: Array) -> tuple[Array, Array]:
    """Batched exp6 of se(3) [linear; angular] (K, 6): rotations (K, 3, 3), translations (K, 3).

    The same map as ``pin.exp6`` (tested), vectorised over K.
    """
    v, w = twists[:, :3], twists[:, 3:]
    theta = np.linalg.norm(w, axis=1)
    small = theta < SMALL_ANGLE
    safe = np.where(small, 1.0, theta)
    b = np.where(small, 0.5 - theta**2 / 24.0, (1.0 - np.cos(safe)) / safe**2)
    c = np.where(small, 1.0 / 6.0 - theta**2 / 120.0, (safe - np.sin(safe)) / safe**3)
    k = _skews(w)
    left_jacobian = np.eye(3)[None] + b[:, None, None] * k + c[:, None, None] * (k @ k)
    return _exp3(w), np.einsum("kij,kj->ki", left_jacobian, v)


def _skews(vectors: Array) -> Array:
    x, y, z = vectors[:, 0], vectors[:, 1], vectors[:, 2]
    zero = np.zeros_like(x)
    return np.stack(
        [
            np.stack([zero, -z, y], axis=1),
            np.stack([z, zero, -x], axis=1),
            np.stack([-y, x, zero], axis=1),
        ],
        axis=1,
    )


def _rotate_transposed(rotations: Array, vectors: Array) -> Array:
    """Rᵀ·v batched."""
    return np.einsum("kji,kj->ki", rotations, vectors)


class WaypointTrajectory:
    """A C³ load-frame trajectory through waypoints (module docstring).

    Parameters
    ----------
    waypoints
        At least two, times strictly increasing.
    interpolation
        ``decoupled`` (straight line + slerp) or ``screw`` (exp6/log6).
    ends
        ``rest``: at rest at the first and last waypoint; ``free``: one-sided estimates there.
    """

    def __init__(
        self,
        waypoints: Sequence[Waypoint],
        interpolation: Interpolation = "decoupled",
        ends: Ends = "rest",
    ) -> None:
        if len(waypoints) < 2:
            raise ValueError("a waypoint trajectory needs at least two waypoints")
        if interpolation not in ("decoupled", "screw"):
            raise ValueError(f"unknown interpolation {interpolation!r}")
        self.interpolation: Interpolation = interpolation
        self.waypoints: tuple[Waypoint, ...] = tuple(waypoints)
        self.basis: StepBasis = step_basis(
            [w.time_s for w in waypoints], [w.stop for w in waypoints], ends
        )
        n = len(waypoints)
        transforms = [w.transform_load_to_task for w in waypoints]
        self._rotations = np.array([tr.rotation for tr in transforms])
        self._positions = np.array([tr.translation for tr in transforms])
        # Segment motions Δ_1 … Δ_N, padded with zero steps after N so that every segment
        # composes `steps_per_segment` steps onto the waypoint before its first varying step.
        self._steps = np.zeros((n + 1 + self.basis.steps_per_segment, 6))
        for k in range(1, n):
            if interpolation == "screw":
                self._steps[k] = pin.log6(transforms[k - 1].actInv(transforms[k])).vector
            else:
                self._steps[k, :3] = transforms[k].translation - transforms[k - 1].translation
                self._steps[k, 3:] = pin.log3(transforms[k - 1].rotation.T @ transforms[k].rotation)

    @property
    def start_s(self) -> float:
        """t_0 [s]."""
        return float(self.basis.knots_s[0])

    @property
    def end_s(self) -> float:
        """t_N [s]."""
        return float(self.basis.knots_s[-1])

    def evaluate(self, times_s: ArrayLike) -> LoadFrameStates:
        """Load-frame states at `times_s` [s], each in [t_0, t_N].

        Raises
        ------
        ValueError
            If a time lies outside [t_0, t_N].
        """
        t = np.atleast_1d(np.asarray(times_s, dtype=float))
        first = self.basis.first_step(self.basis.segment_of(t))
        base = first - 1  # every step up to `base` is complete (β = 1) on this segment
        rotation = self._rotations[base].copy()
        position = self._positions[base].copy()
        # Body-frame twist of the composed motion and its derivative (origin velocity, ω).
        body_twist = np.zeros((t.size, 6))
        body_twist_rate = np.zeros((t.size, 6))
        linear_velocity = np.zeros((t.size, 3))
        linear_acceleration = np.zeros((t.size, 3))
        for offset in range(self.basis.steps_per_segment):
            beta, beta_rate, beta_rate2 = self.basis.evaluate(t, first + offset)
            step = self._steps[first + offset]
            if self.interpolation == "screw":
                rotation_e, translation_e = _exp6(beta[:, None] * step)
            else:
                rotation_e, translation_e = (
                    _exp3(beta[:, None] * step[:, 3:]),
                    np.zeros((t.size, 3)),
                )
                linear_velocity += beta_rate[:, None] * step[:, :3]
                linear_acceleration += beta_rate2[:, None] * step[:, :3]
                position += beta[:, None] * step[:, :3]
            body_twist, body_twist_rate = _compose_rates(
                body_twist,
                body_twist_rate,
                rotation_e,
                translation_e,
                beta_rate,
                beta_rate2,
                step,
                self.interpolation == "screw",
            )
            if self.interpolation == "screw":
                position = position + np.einsum("kij,kj->ki", rotation, translation_e)
            rotation = rotation @ rotation_e
        omega = np.einsum("kij,kj->ki", rotation, body_twist[:, 3:])
        omega_rate = np.einsum("kij,kj->ki", rotation, body_twist_rate[:, 3:])
        if self.interpolation == "screw":
            linear_velocity = np.einsum("kij,kj->ki", rotation, body_twist[:, :3])
            # d/dt (R v_b) = R (ω_b × v_b + v̇_b): the ordinary acceleration of the origin.
            linear_acceleration = np.einsum(
                "kij,kj->ki",
                rotation,
                np.cross(body_twist[:, 3:], body_twist[:, :3]) + body_twist_rate[:, :3],
            )
        return LoadFrameStates(
            times_s=t,
            rotations_load_to_task=rotation,
            positions_in_task=position,
            velocities_in_task=linear_velocity,
            angular_velocities_in_task=omega,
            accelerations_in_task=linear_acceleration,
            angular_accelerations_in_task=omega_rate,
        )


def _compose_rates(
    twist_a: Array,
    twist_rate_a: Array,
    rotation_e: Array,
    translation_e: Array,
    beta_rate: Array,
    beta_rate2: Array,
    step: Array,
    screw: bool,
) -> tuple[Array, Array]:
    """Body twist and its rate of A·E with E = exp(β·ξ), from those of A.

    V = Ad_{E⁻¹}·V_A + β̇ξ and V̇ = Ad_{E⁻¹}·V̇_A − ad_{β̇ξ}(Ad_{E⁻¹}·V_A) + β̈ξ, because
    d/dt Ad_{E⁻¹} = −ad_{E⁻¹Ė}·Ad_{E⁻¹} and E⁻¹Ė = β̇ξ (ξ constant). In the decoupled
    form only the angular part composes (the origin moves on its own line).
    """
    xi = step if screw else np.concatenate([np.zeros_like(step[:, :3]), step[:, 3:]], axis=1)
    moved = _adjoint_inverse(rotation_e, translation_e, twist_a)
    moved_rate = _adjoint_inverse(rotation_e, translation_e, twist_rate_a)
    rate_xi = beta_rate[:, None] * xi
    twist = moved + rate_xi
    twist_rate = moved_rate - _ad(rate_xi, moved) + beta_rate2[:, None] * xi
    return twist, twist_rate


def _adjoint_inverse(rotation: Array, translation: Array, twist: Array) -> Array:
    """Ad_{E⁻¹}·V for E = (R, p): [Rᵀ(v − p × ω); Rᵀω] batched."""
    v, w = twist[:, :3], twist[:, 3:]
    return np.concatenate(
        [
            _rotate_transposed(rotation, v - np.cross(translation, w)),
            _rotate_transposed(rotation, w),
        ],
        axis=1,
    )


def _ad(a: Array, b: Array) -> Array:
    """Motion cross product ad_a(b) = [ω_a × v_b + v_a × ω_b; ω_a × ω_b] batched."""
    return np.concatenate(
        [
            np.cross(a[:, 3:], b[:, :3]) + np.cross(a[:, :3], b[:, 3:]),
            np.cross(a[:, 3:], b[:, 3:]),
        ],
        axis=1,
    )


def sample_times(start_s: float, end_s: float, rate_hz: float) -> Array:
    """t_0 + k/rate for k = 0, 1, … up to t_N, plus t_N itself if the grid misses it [s].

    A grid time within 1e-9 s of t_N is taken as t_N (no sliver sample before the end).
    """
    count = int(np.floor((end_s - start_s) * rate_hz + 1e-9))
    times = start_s + np.arange(count + 1) / rate_hz
    if end_s - times[-1] > 1e-9:
        return np.append(times, end_s)
    times[-1] = end_s
    return times


def sample_count(start_s: float, end_s: float, rate_hz: float) -> int:
    """How many times `sample_times` returns, without building them."""
    count = int(np.floor((end_s - start_s) * rate_hz + 1e-9)) + 1
    last = start_s + (count - 1) / rate_hz
    return count + (1 if end_s - last > 1e-9 else 0)


def states_from_samples(
    times_s: ArrayLike,
    transforms_load_to_task: Sequence[pin.SE3],
    twists_in_task: Sequence[Array | None],
    accelerations_in_task: Sequence[Array | None],
    fill: Literal["interpolate", "zero"] = "interpolate",
    interpolation: Interpolation = "decoupled",
    ends: Ends = "free",
) -> LoadFrameStates:
    """Load-frame states at exactly the sample times, given derivatives where they are given.

    Omitted twists and accelerations are the derivatives of the `WaypointTrajectory` through
    the samples (``interpolate``; zero for a single sample) or zero (``zero``).

    Parameters
    ----------
    times_s
        Sample times [s], strictly increasing.
    transforms_load_to_task
        L at each sample.
    twists_in_task, accelerations_in_task
        Per sample [v_origin [m/s]; ω [rad/s]] and [a_origin [m/s²]; ω̇ [rad/s²]], task axes,
        or None where omitted.
    """
    t = np.asarray(times_s, dtype=float)
    k = t.size
    rotations = np.array([tr.rotation for tr in transforms_load_to_task]).reshape(k, 3, 3)
    positions = np.array([tr.translation for tr in transforms_load_to_task]).reshape(k, 3)
    twists = np.zeros((k, 6))
    accelerations = np.zeros((k, 6))
    missing = any(x is None for x in twists_in_task) or any(
        x is None for x in accelerations_in_task
    )
    if missing and fill == "interpolate" and k >= 2:
        interpolated = WaypointTrajectory(
            [Waypoint(float(ti), tr) for ti, tr in zip(t, transforms_load_to_task, strict=True)],
            interpolation,
            ends,
        ).evaluate(t)
        twists[:, :3] = interpolated.velocities_in_task
        twists[:, 3:] = interpolated.angular_velocities_in_task
        accelerations[:, :3] = interpolated.accelerations_in_task
        accelerations[:, 3:] = interpolated.angular_accelerations_in_task
    for i in range(k):
        if twists_in_task[i] is not None:
            twists[i] = np.asarray(twists_in_task[i], dtype=float)
        if accelerations_in_task[i] is not None:
            accelerations[i] = np.asarray(accelerations_in_task[i], dtype=float)
    return LoadFrameStates(
        times_s=t,
        rotations_load_to_task=rotations,
        positions_in_task=positions,
        velocities_in_task=twists[:, :3],
        angular_velocities_in_task=twists[:, 3:],
        accelerations_in_task=accelerations[:, :3],
        angular_accelerations_in_task=accelerations[:, 3:],
    )
