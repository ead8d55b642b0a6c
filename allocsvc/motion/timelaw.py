"""The time law of waypoint trajectories: local, C³, piecewise degree-7 Hermite step functions.

A trajectory through knots t_0 < … < t_N is written in cumulative form (see `trajectory`):
the first waypoint followed by the N segment motions, segment k scaled by β_k(t). β_k is the
interpolant of the step data y_j = [j ≥ k] — 0 up to knot k−1, 1 from knot k on, so the curve
passes through every waypoint — made of degree-7 Hermite pieces that match value, velocity,
acceleration and jerk at both ends of each segment. The knot derivatives are those of the
polynomial through the `STENCIL_NODES` nearest knots (exact for quartics; a window that
cannot be centred is shifted inwards at the ends). Hence every β_k is C³ — continuous
accelerations and jerks, so the nominal wrenches of a plan are C¹ — and local: β_k varies
only on the few segments around segment k, so evaluation is O(1) per time and setup O(N).

At a stop knot and at a rest end, velocity, acceleration and jerk are zero. Between two stops
a segment follows exactly its primitive with the law 35s⁴ − 84s⁵ + 70s⁶ − 20s⁷ (zero velocity,
acceleration and jerk at both ends).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]
IntArray = NDArray[np.int_]

Ends = Literal["rest", "free"]

CONTINUITY = 3
"""Derivatives matched at every knot: 1 (velocity) … 3 (jerk); pieces have degree 7."""

STENCIL_NODES = 5
"""Knots whose interpolating polynomial gives a knot's derivatives (quartic: exact to jerk)."""


def _hermite_matrix(order: int) -> Array:
    """Coefficients c_p of q(s) = Σ c_p s^p as a matrix over the end data (scaled derivatives).

    The data are (q(0), q'(0), …, q^(order)(0), q(1), q'(1), …, q^(order)(1)); the rows of the
    constraint matrix evaluate derivative d of s^p at s = 0 and s = 1.
    """
    degree = 2 * order + 1
    constraints = np.zeros((degree + 1, degree + 1))
    for end, s in enumerate((0.0, 1.0)):
        for d in range(order + 1):
            for p in range(d, degree + 1):
                falling = math.perm(p, d)
                constraints[end * (order + 1) + d, p] = falling * s ** (p - d)
    return np.asarray(np.linalg.inv(constraints), dtype=float)


_HERMITE = _hermite_matrix(CONTINUITY)


def hermite_derivatives(s: Array, h: Array, data: Array, highest: int) -> list[Array]:
    """Time derivatives 0 … `highest` of the Hermite pieces at local parameter s.

    Parameters
    ----------
    s
        Local parameter (t − t_j)/h ∈ [0, 1], shape (K,).
    h
        Segment duration [s], shape (K,).
    data
        Per time, the value and the time derivatives 1 … `CONTINUITY` at the segment's start,
        then the same at its end, in physical units (per second^d), shape (K, 2·CONTINUITY + 2).
    highest
        Highest derivative returned: 0 value, 1 first derivative [1/s], 2 second [1/s²], … .
    """
    m = CONTINUITY + 1
    scale = np.ones_like(data)
    for d in range(1, m):  # a derivative d in s is h^d times the one in t
        scale[:, d] = scale[:, m + d] = scale[:, d - 1] * h
    coeffs = (data * scale) @ _HERMITE.T  # (K, degree + 1): c_0 … c_degree in s
    out: list[Array] = []
    for order in range(highest + 1):
        value = coeffs[:, -1].copy()  # Horner's rule in s
        for p in range(coeffs.shape[1] - 2, -1, -1):
            value = value * s + coeffs[:, p]
        out.append(np.asarray(value / h**order, dtype=float))
        coeffs = coeffs[:, 1:] * np.arange(1, coeffs.shape[1], dtype=float)[None, :]  # d/ds
    return out


def hermite(s: Array, h: Array, data: Array, order: int) -> Array:
    """Time derivative `order` of the Hermite pieces (see `hermite_derivatives`)."""
    return hermite_derivatives(s, h, data, order)[order]


@dataclass(frozen=True)
class StepBasis:
    """The step functions β_k, k = 1 … N, of a knot sequence (module docstring).

    Attributes
    ----------
    knots_s
        t_0 < … < t_N [s], shape (N + 1,).
    window_start
        First knot of each knot's stencil, shape (N + 1,).
    weights
        weights[j, d − 1, c]: derivative d ∈ 1 … `CONTINUITY` at knot j of the polynomial
        through knots window_start[j] + c [1/s^d], shape (N + 1, CONTINUITY, nodes); zero at
        stops and rest ends.
    """

    knots_s: Array
    window_start: IntArray
    weights: Array

    @property
    def n_segments(self) -> int:
        """N, the number of segments (steps)."""
        return int(self.knots_s.size - 1)

    @property
    def steps_per_segment(self) -> int:
        """How many consecutive steps may vary on one segment (the rest are 0 or 1 there)."""
        nodes = self.weights.shape[2]
        shift = int(np.max(np.diff(self.window_start))) if self.n_segments > 1 else 0
        return min(shift + nodes - 1, self.n_segments)

    def segment_of(self, times_s: Array) -> IntArray:
        """Index j of the segment [t_j, t_{j+1}] holding each time (the last holds t_N)."""
        index = np.searchsorted(self.knots_s, times_s, side="right") - 1
        return np.asarray(np.clip(index, 0, self.n_segments - 1), dtype=int)

    def first_step(self, segments: IntArray) -> IntArray:
        """The first step that may vary on each segment; every step before it is 1 there."""
        return np.asarray(self.window_start[segments] + 1, dtype=int)

    def knot_derivatives(self, knots: IntArray, steps: IntArray) -> Array:
        """Derivatives 1 … `CONTINUITY` of β_step at the given knots, shape (K, CONTINUITY).

        Zero for steps outside 1 … N, since derivative weights sum to zero.
        """
        nodes = self.window_start[knots][:, None] + np.arange(self.weights.shape[2])[None, :]
        step_values = (nodes >= steps[:, None]).astype(float)  # y_i = [i ≥ k]
        return np.asarray(np.einsum("kdc,kc->kd", self.weights[knots], step_values), dtype=float)

    def evaluate(self, times_s: ArrayLike, steps: ArrayLike) -> tuple[Array, Array, Array]:
        """β_k, β̇_k [1/s], β̈_k [1/s²] at each time, k the step given per time.

        Raises
        ------
        ValueError
            If a time lies outside [t_0, t_N].
        """
        t = np.atleast_1d(np.asarray(times_s, dtype=float))
        k = np.broadcast_to(np.asarray(steps, dtype=int), t.shape)
        if t.size and (t.min() < self.knots_s[0] or t.max() > self.knots_s[-1]):
            raise ValueError("time outside the trajectory's span")
        j = self.segment_of(t)
        h = self.knots_s[j + 1] - self.knots_s[j]
        s = np.clip((t - self.knots_s[j]) / h, 0.0, 1.0)
        data = np.concatenate(
            [
                (j >= k).astype(float)[:, None],
                self.knot_derivatives(j, k),
                (j + 1 >= k).astype(float)[:, None],
                self.knot_derivatives(j + 1, k),
            ],
            axis=1,
        )
        value, rate, rate2 = hermite_derivatives(s, h, data, 2)
        return value, rate, rate2


def derivative_weights(nodes_s: Array, at_s: float, order: int) -> Array:
    """Weights w[d − 1, c] with Σ_c w·y_c = derivative d at `at_s` of the polynomial through
    the nodes (d = 1 … order) [1/s^d]; exact for polynomials of degree < len(nodes)."""
    scale = float(np.max(np.abs(nodes_s - at_s))) or 1.0
    x = (nodes_s - at_s) / scale
    vandermonde = x[:, None] ** np.arange(x.size)[None, :]
    inverse = np.linalg.inv(vandermonde)  # row p: coefficient of x^p
    weights = np.zeros((order, x.size))
    for d in range(1, min(order, x.size - 1) + 1):
        weights[d - 1] = math.factorial(d) * inverse[d] / scale**d
    return weights


def step_basis(
    knots_s: ArrayLike, stops: ArrayLike | None = None, ends: Ends = "rest"
) -> StepBasis:
    """The C³ step functions β_k of knots t_0 < … < t_N (module docstring).

    Parameters
    ----------
    knots_s
        Waypoint times [s], strictly increasing, at least two.
    stops
        Per knot: True to stop there (velocity, acceleration, jerk zero).
    ends
        ``rest``: stop at t_0 and t_N; ``free``: shifted-window estimates there.

    Raises
    ------
    ValueError
        Fewer than two knots, or times not strictly increasing.
    """
    t = np.asarray(knots_s, dtype=float)
    n = t.size - 1
    if n < 1:
        raise ValueError("need at least two knots")
    if not np.all(np.diff(t) > 0.0):
        raise ValueError("knot times must increase strictly")
    stop = np.zeros(n + 1, dtype=bool) if stops is None else np.asarray(stops, dtype=bool).copy()
    if ends == "rest":
        stop[0] = stop[-1] = True
    nodes = min(STENCIL_NODES, n + 1)
    window_start = np.clip(np.arange(n + 1) - nodes // 2, 0, n + 1 - nodes).astype(int)
    weights = np.zeros((n + 1, CONTINUITY, nodes))
    for j in range(n + 1):
        if not stop[j]:
            window = t[window_start[j] : window_start[j] + nodes]
            weights[j] = derivative_weights(window, float(t[j]), CONTINUITY)
    return StepBasis(knots_s=t, window_start=window_start, weights=weights)
