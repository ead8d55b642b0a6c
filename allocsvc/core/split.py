"""Co-active / counter-active splits of measured wrenches (§ IV.4 points 2–4, § V, eq. 25–28).

S⁺ = range D holds every optimal φ. Two splits of φ − φ_nom are offered:

- *physical* (C-orthogonal, the default): P = D·B projects onto S⁺ along null B; the
  counter-active part (I − D·B)(φ − φ_nom) lies in null B — pure squeezing that moves nothing.
- *euclidean* (the paper's): the counter-active part is the Euclidean orthogonal projection onto
  S⁻ = (S⁺)^⊥ = C·null B (a basis A with Dᵀ·A = 0, eq. 28). For C ≠ a·I it need not satisfy
  B·φ⁻ = 0.

The two coincide when C = a·I (eq. 25).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]


@dataclass(frozen=True)
class WrenchSplit:
    """φ = coactive + counteractive, each shape (6n,), task axes; `net` = B·φ at the CoM (6,)."""

    coactive: Array
    counteractive: Array
    net: Array


def physical_split(
    phi: ArrayLike, grasp: ArrayLike, distribution: ArrayLike, nominal: ArrayLike | None = None
) -> WrenchSplit:
    """C-orthogonal split: counteractive = (I − D·B)(φ − φ_nom), in null B.

    Parameters
    ----------
    phi
        Measured φ (6n,), arm on load at the grapple origins, task axes.
    grasp, distribution
        B (6, 6n) and D (6n, 6).
    nominal
        φ_nom (6n,), the squeeze the arms are meant to apply; default zero.
    """
    phi = np.asarray(phi, dtype=float)
    b = np.asarray(grasp, dtype=float)
    d = np.asarray(distribution, dtype=float)
    deviation = phi if nominal is None else phi - np.asarray(nominal, dtype=float)
    counter = deviation - d @ (b @ deviation)
    return WrenchSplit(coactive=phi - counter, counteractive=counter, net=b @ phi)


def euclidean_split(
    phi: ArrayLike, grasp: ArrayLike, distribution: ArrayLike, nominal: ArrayLike | None = None
) -> WrenchSplit:
    """The paper's split: counteractive = Euclidean projection of φ − φ_nom onto S⁻."""
    phi = np.asarray(phi, dtype=float)
    d = np.asarray(distribution, dtype=float)
    deviation = phi if nominal is None else phi - np.asarray(nominal, dtype=float)
    # Projector onto S⁺ = range D: D (DᵀD)⁻¹ Dᵀ.
    coactive_part = d @ np.linalg.solve(d.T @ d, d.T @ deviation)
    counter = deviation - coactive_part
    return WrenchSplit(coactive=phi - counter, counteractive=counter, net=np.asarray(grasp) @ phi)


def counteractive_basis(grasp: ArrayLike, cost: ArrayLike) -> Array:
    """Orthonormal basis A of S⁻ = C·null B, shape (6n, 6n − 6), with Dᵀ·A = 0 (eq. 27–28).

    Internal compliance drives Aᵀ·φ to zero (eq. 27). A is not unique: compare projectors A·Aᵀ.
    """
    b = np.asarray(grasp, dtype=float)
    c = np.asarray(cost, dtype=float)
    _, _, vt = np.linalg.svd(b)
    null_b = vt[6:].T
    q, _ = np.linalg.qr(c @ null_b)
    return np.asarray(q, dtype=float)
