"""The C² time law of waypoint trajectories: local piecewise-quintic Hermite step functions.

A trajectory through knots t_0 < … < t_N is written in cumulative form (see `trajectory`):
the pose is the first waypoint followed by the N segment motions, segment k scaled by β_k(t).
β_k is the interpolant of the step data y_j = [j ≥ k] — it is 0 before knot k−1, 1 after knot
k, so the curve passes through every waypoint — built from quintic Hermite pieces whose knot
velocities and accelerations are the 3-point finite differences of the data (exact for
quadratics, one-sided at free ends). A quintic Hermite piece matches value, first and second
derivative at both ends, so every β_k is C²; the finite differences are local, so β_k varies
only on the three segments around segment k (evaluation is O(1) per time, setup O(N)).

At a stop knot and at a rest end, velocity and acceleration are set to zero. Between two
stops a segment is exactly its primitive with the minimum-jerk law 10s³ − 15s⁴ + 6s⁵.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]

Ends = Literal["rest", "free"]

# Coefficients of the quintic Hermite piece q(s) = Σ_p c_p s^p on s ∈ [0, 1] in terms of
# (y0, V0, A0, y1, V1, A1) with V = h·v and A = h²·a (rows: c_0 … c_5).
_HERMITE = np.array(
    [
        [1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [0.0, 1.0, 0.0, 0.0, 0.0, 0.0],
        [0.0, 0.0, 0.5, 0.0, 0.0, 0.0],
        [-10.0, -6.0, -1.5, 10.0, -4.0, 0.5],
        [15.0, 8.0, 1.5, -15.0, 7.0, -1.0],
        [-6.0, -3.0, -0.5, 6.0, -3.0, 0.5],
    ]
)

STEP_OFFSETS = (-1, 0, 1, 2)
"""Steps k = j + r, r in these offsets, whose β_k has non-zero derivatives at knot j."""


def hermite_quintic(s: Array, h: Array, data: Array, order: int) -> Array:
    """Derivative `order` (0, 1, 2) in time of the quintic Hermite pieces at local parameter s.

    Parameters
    ----------
    s
        Local parameter (t − t_j)/h ∈ [0, 1], shape (K,).
    h
        Segment duration [s], shape (K,).
    data
        (y0, v0, a0, y1, v1, a1) per time in physical units (v per second, a per second²),
        shape (K, 6).
    order
        0: value, 1: first derivative [1/s], 2: second derivative [1/s²].
    """
    scaled = data * np.stack([np.ones_like(h), h, h * h, np.ones_like(h), h, h * h], axis=1)
    coeffs = scaled @ _HERMITE.T  # (K, 6): c_0 … c_5
    powers = np.arange(6)
    factor = np.ones(6)
    for r in range(order):
        factor = factor * np.clip(powers - r, 0, None)
    exponents = np.clip(powers - order, 0, None)
    basis = factor[None, :] * s[:, None] ** exponents[None, :]
    return np.asarray(np.sum(coeffs * basis, axis=1) / h**order, dtype=float)


@dataclass(frozen=True)
class StepBasis:
    """The step functions β_k, k = 1 … N, of a knot sequence (module docstring).

    Attributes
    ----------
    knots_s
        t_0 < … < t_N [s], shape (N + 1,).
    velocities, accelerations
        β̇_{j+r}(t_j) [1/s] and β̈_{j+r}(t_j) [1/s²] for r in `STEP_OFFSETS`, shape (N + 1, 4);
        every other step has zero derivatives at knot j.
    """

    knots_s: Array
    velocities: Array
    accelerations: Array

    @property
    def n_segments(self) -> int:
        """N, the number of segments (steps)."""
        return int(self.knots_s.size - 1)

    def segment_of(self, times_s: Array) -> Array:
        """Index j of the segment [t_j, t_{j+1}] holding each time (the last one holds t_N)."""
        index = np.searchsorted(self.knots_s, times_s, side="right") - 1
        return np.clip(index, 0, self.n_segments - 1)

    def evaluate(self, times_s: ArrayLike, offset: int) -> tuple[Array, Array, Array]:
        """β_k, β̇_k [1/s], β̈_k [1/s²] for k = j + offset, j the segment of each time.

        Only offsets 0, 1, 2 vary on segment j; steps below are 1, above are 0 there.

        Raises
        ------
        ValueError
            If a time lies outside [t_0, t_N].
        """
        t = np.atleast_1d(np.asarray(times_s, dtype=float))
        if t.size and (t.min() < self.knots_s[0] or t.max() > self.knots_s[-1]):
            raise ValueError("time outside the trajectory's span")
        j = self.segment_of(t)
        h = self.knots_s[j + 1] - self.knots_s[j]
        s = np.clip((t - self.knots_s[j]) / h, 0.0, 1.0)
        r0 = STEP_OFFSETS.index(offset)  # k = j + offset seen from knot j
        r1 = STEP_OFFSETS.index(offset - 1)  # the same k seen from knot j + 1
        data = np.stack(
            [
                np.full_like(t, 1.0 if offset <= 0 else 0.0),
                self.velocities[j, r0],
                self.accelerations[j, r0],
                np.full_like(t, 1.0 if offset <= 1 else 0.0),
                self.velocities[j + 1, r1],
                self.accelerations[j + 1, r1],
            ],
            axis=1,
        )
        return (
            hermite_quintic(s, h, data, 0),
            hermite_quintic(s, h, data, 1),
            hermite_quintic(s, h, data, 2),
        )


def derivative_stencils(
    knots_s: ArrayLike, stops: ArrayLike | None = None, ends: Ends = "rest"
) -> tuple[Array, Array, Array]:
    """3-point finite-difference stencils for the knot velocities and accelerations.

    v_j = Σ_c wv[j, c]·y[idx[j, c]] and a_j = Σ_c wa[j, c]·y[idx[j, c]] are exact for
    quadratics; central at interior knots, one-sided at free ends, zero at stops and rest ends.

    Returns
    -------
    idx, wv, wa
        Shapes (N + 1, 3): knot indices, velocity weights [1/s], acceleration weights [1/s²].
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
    idx = np.zeros((n + 1, 3), dtype=int)
    wv = np.zeros((n + 1, 3))
    wa = np.zeros((n + 1, 3))
    for j in range(n + 1):
        if j in (0, n):
            if n == 1:  # two knots: the chord, no curvature
                idx[j] = (0, 1, 1)
                wv[j] = (-1.0 / (t[1] - t[0]), 1.0 / (t[1] - t[0]), 0.0)
            else:
                lo = 0 if j == 0 else n - 2
                idx[j] = (lo, lo + 1, lo + 2)
                wv[j], wa[j] = _quadratic_weights(t[lo : lo + 3], t[j])
        else:
            idx[j] = (j - 1, j, j + 1)
            wv[j], wa[j] = _quadratic_weights(t[j - 1 : j + 2], t[j])
        if stop[j]:
            wv[j] = 0.0
            wa[j] = 0.0
    return idx, wv, wa


def _quadratic_weights(nodes: Array, at: float) -> tuple[Array, Array]:
    """Weights of the first and second derivative at `at` of the quadratic through 3 nodes."""
    x0, x1, x2 = nodes
    # Derivatives of the Lagrange basis polynomials ℓ_i(x) = Π_{m≠i} (x − x_m)/(x_i − x_m).
    denominators = np.array([(x0 - x1) * (x0 - x2), (x1 - x0) * (x1 - x2), (x2 - x0) * (x2 - x1)])
    others = [(x1, x2), (x0, x2), (x0, x1)]
    first = np.array([(2 * at - a - b) for a, b in others]) / denominators
    second = 2.0 / denominators
    return first, second


def step_basis(
    knots_s: ArrayLike, stops: ArrayLike | None = None, ends: Ends = "rest"
) -> StepBasis:
    """The C² step functions β_k of knots t_0 < … < t_N (module docstring).

    Parameters
    ----------
    knots_s
        Waypoint times [s], strictly increasing, at least two.
    stops
        Per knot: True to stop there (v = a = 0); interior knots only matter.
    ends
        ``rest``: v = a = 0 at t_0 and t_N; ``free``: one-sided finite differences there.
    """
    t = np.asarray(knots_s, dtype=float)
    idx, wv, wa = derivative_stencils(t, stops, ends)
    n = t.size - 1
    j = np.arange(n + 1)[:, None, None]
    k = j + np.asarray(STEP_OFFSETS)[None, :, None]
    # y_i of step k is [i ≥ k]; steps outside 1 … N do not exist (their rows are zero).
    step_values = (idx[:, None, :] >= k).astype(float)
    exists = ((k >= 1) & (k <= n)).astype(float)[:, :, 0]
    velocities = np.einsum("jrc,jc->jr", step_values, wv) * exists
    accelerations = np.einsum("jrc,jc->jr", step_values, wa) * exists
    return StepBasis(knots_s=t, velocities=velocities, accelerations=accelerations)
