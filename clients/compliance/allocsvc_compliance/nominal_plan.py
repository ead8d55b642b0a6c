"""The nominal command of a whole run from one ``plan`` reply, interpolated at the control rate.

The service's ``plan`` answers at the sample times it was asked (`PLAN_RATE_HZ`); the loop needs
the nominal every tick (1 kHz). Between two samples a and b, h = t_b − t_a apart:

- the hand's position is the quintic Hermite interpolant of (p, v, a) at both ends — it passes
  through every sample with the service's velocity and acceleration there, and reproduces the
  plan's quintic-to-septic time laws to well below a micrometre at 10 ms spacing;
- its rotation is R_a · exp(θ(s)), with θ(s) the same quintic Hermite interpolant of the
  rotation vector relative to R_a (θ = 0 at a, log(R_aᵀ R_b) at b, the ends' angular velocities
  and accelerations in R_a's axes as its derivatives); ω = R_a θ̇, ω̇ = R_a θ̈ (exact to first
  order in |θ|, a few milliradians per sample);
- the nominal wrench is linear between samples (its rate is the slope).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .spatial import (
    FloatArray,
    Pose,
    rotation_from_quat,
    rotation_from_rotvec,
    rotvec_from_rotation,
)

PLAN_RATE_HZ = 100.0
"""Samples per second of the run's one ``plan`` query (interpolated per tick in between)."""

PLAN_TIMEOUT_S = 60.0
"""Longest wait for the run's plan [s]: hundreds of samples, each with inverse kinematics and
an allocation (a QP where limits bind), cross-checked, can take seconds on a busy machine."""

_HERMITE_BASIS = np.array(
    [  # rows: p_a, h v_a, h² a_a, h² a_b, h v_b, p_b; columns: s⁰ … s⁵
        [1.0, 0.0, 0.0, -10.0, 15.0, -6.0],
        [0.0, 1.0, 0.0, -6.0, 8.0, -3.0],
        [0.0, 0.0, 0.5, -1.5, 1.5, -0.5],
        [0.0, 0.0, 0.0, 0.5, -1.0, 0.5],
        [0.0, 0.0, 0.0, -4.0, 7.0, -3.0],
        [0.0, 0.0, 0.0, 10.0, -15.0, 6.0],
    ]
)
"""Quintic Hermite basis: the interpolant is Σ_rows end-value × Σ_k basis[row, k] s^k."""

_POWERS = np.arange(6)
_FIRST_FACTORS = np.arange(6)
_SECOND_FACTORS = np.arange(6) * np.arange(-1, 5)
"""d/ds s^k = k s^(k−1), d²/ds² s^k = k (k − 1) s^(k−2): the factors of the powers."""


class NominalPlan:
    """Per arm: the plan's hand samples (base frame) and nominal wrenches, read per tick.

    Parameters
    ----------
    reply
        The ``plan`` reply (one object).
    arm_names
        The arms in the coordinator's order.

    Attributes
    ----------
    times_s
        (K,) sample times [s].
    wrenches
        (K, n, 6) nominal wrench per sample and arm, solve's convention [N], [N m].
    effort_ratio
        (n,) the largest effort ratio of each arm's samples (0 for an arm without a robot).
    """

    def __init__(self, reply: dict[str, Any], arm_names: tuple[str, ...]) -> None:
        by_name = {arm["name"]: arm for arm in reply["arms"]}
        arms = [by_name[name]["samples"] for name in arm_names]
        self.times_s = np.array([sample["t"] for sample in arms[0]], dtype=float)
        count = len(self.times_s)
        n = len(arm_names)
        self.positions = np.zeros((n, count, 3))
        self.rotations = np.zeros((n, count, 3, 3))
        self.twists = np.zeros((n, count, 6))
        self.accelerations = np.zeros((n, count, 6))
        self.wrenches = np.zeros((count, n, 6))
        self.effort_ratio = np.zeros(n)
        for i, samples in enumerate(arms):
            for k, sample in enumerate(samples):
                self.positions[i, k] = sample["pose"]["position"]
                self.rotations[i, k] = rotation_from_quat(np.array(sample["pose"]["orientation"]))
                self.twists[i, k] = sample["twist"]["linear"] + sample["twist"]["angular"]
                self.accelerations[i, k] = (
                    sample["acceleration"]["linear"] + sample["acceleration"]["angular"]
                )
                self.wrenches[k, i] = sample["wrench"]["force"] + sample["wrench"]["torque"]
                self.effort_ratio[i] = max(self.effort_ratio[i], sample.get("effort_ratio", 0.0))
        self._segment = -1
        self._last_segment = 0
        self._coefficients = np.zeros((n, 6, 6))

    @property
    def end_s(self) -> float:
        """The last sample's time [s]."""
        return float(self.times_s[-1])

    def _segment_of(self, time_s: float) -> int:
        times = self.times_s
        last = self._last_segment  # the loop asks for t, t + dt, …: mostly the same segment
        if times[last] <= time_s < times[last + 1]:
            return last
        if not times[0] - 1e-12 <= time_s <= times[-1] + 1e-12:
            raise RuntimeError(f"the plan does not cover t = {time_s:g} s")
        index = int(np.searchsorted(times, time_s, side="right")) - 1
        self._last_segment = min(max(index, 0), len(times) - 2)
        return self._last_segment

    def _prepare(self, segment: int) -> None:
        """The Hermite coefficients of `segment` for every arm (position | relative rotvec)."""
        a, b = segment, segment + 1
        h = self.times_s[b] - self.times_s[a]
        for i in range(self.positions.shape[0]):
            to_a = self.rotations[i, a].T
            ends = np.zeros((6, 6))
            ends[0, :3] = self.positions[i, a]
            ends[1, :3] = h * self.twists[i, a, :3]
            ends[2, :3] = h * h * self.accelerations[i, a, :3]
            ends[3, :3] = h * h * self.accelerations[i, b, :3]
            ends[4, :3] = h * self.twists[i, b, :3]
            ends[5, :3] = self.positions[i, b]
            ends[1, 3:] = h * to_a @ self.twists[i, a, 3:]
            ends[2, 3:] = h * h * to_a @ self.accelerations[i, a, 3:]
            ends[3, 3:] = h * h * to_a @ self.accelerations[i, b, 3:]
            ends[4, 3:] = h * to_a @ self.twists[i, b, 3:]
            ends[5, 3:] = rotvec_from_rotation(to_a @ self.rotations[i, b])
            self._coefficients[i] = _HERMITE_BASIS.T @ ends  # (power, dimension)
        self._segment = segment

    def hands(self, time_s: float) -> list[tuple[Pose, FloatArray, FloatArray]]:
        """Per arm: the nominal hand pose, twist and acceleration at `time_s`, base frame."""
        segment = self._segment_of(time_s)
        if segment != self._segment:
            self._prepare(segment)
        t_a = self.times_s[segment]
        h = self.times_s[segment + 1] - t_a
        s = (time_s - t_a) / h
        powers = s**_POWERS
        first = _FIRST_FACTORS * np.concatenate([[0.0], powers[:-1]]) / h
        second = _SECOND_FACTORS * np.concatenate([[0.0, 0.0], powers[:-2]])
        second = second / (h * h)
        hands = []
        for i in range(self.positions.shape[0]):
            coefficients = self._coefficients[i]
            value, rate, acceleration = (
                powers @ coefficients,
                first @ coefficients,
                second @ coefficients,
            )
            rotation_a = self.rotations[i, segment]
            pose = Pose(value[:3], rotation_a @ rotation_from_rotvec(value[3:]))
            twist = np.concatenate([rate[:3], rotation_a @ rate[3:]])
            hands.append(
                (pose, twist, np.concatenate([acceleration[:3], rotation_a @ acceleration[3:]]))
            )
        return hands

    def wrench(self, time_s: float) -> tuple[FloatArray, FloatArray]:
        """The nominal wrenches (n, 6) at `time_s` and their rate, linear between samples."""
        segment = self._segment_of(time_s)
        t_a, t_b = self.times_s[segment], self.times_s[segment + 1]
        rate = (self.wrenches[segment + 1] - self.wrenches[segment]) / (t_b - t_a)
        return self.wrenches[segment] + (time_s - t_a) * rate, rate
