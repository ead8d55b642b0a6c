"""The contact wrench cone of a rectangular surface contact, as linear rows.

A hand that presses a flat rectangular pad of half length X (along x_G) and half width Y
(along y_G) onto the load, with Coulomb friction μ, can apply exactly the wrenches that four
point contacts at the pad's corners (±X, ±Y, 0) can, each corner force with f_z ≥ 0,
|f_x| ≤ μ f_z and |f_y| ≤ μ f_z (grapple axes). Caron, Pham & Nakamura (2015, "Stability of
surface contacts for humanoid robots: closed-form formulae of the contact wrench cone for
rectangular support areas") give that set as inequalities on the wrench w = [f; τ] at the pad's
centre (the grapple origin), grapple axes:

    |f_x| ≤ μ f_z,  |f_y| ≤ μ f_z                          (friction)
    |τ_x| ≤ Y f_z,  |τ_y| ≤ X f_z                          (centre of pressure in the pad)
    τ_min ≤ τ_z ≤ τ_max                                     (yaw)
    τ_min = −μ(X + Y) f_z + |Y f_x − μ τ_x| + |X f_y − μ τ_y|
    τ_max = +μ(X + Y) f_z − |Y f_x + μ τ_x| − |X f_y + μ τ_y|

Each absolute value splits into its two signs: 4 + 4 + 8 = 16 rows, U w ≤ 0. f_z ≥ 0 follows
from them (and is the friction model's ``normal_min`` row anyway).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]

SURFACE_ROW_NAMES = ("surface_friction",) * 4 + ("surface_cop",) * 4 + ("surface_yaw",) * 8
"""The limit name of each row of `surface_rows`, in order."""


def surface_rows(mu: float, half_length: float, half_width: float) -> Array:
    """U (16 × 6) with U · [f; τ] ≤ 0 ⇔ the wrench is in the pad's contact wrench cone.

    Parameters
    ----------
    mu
        Coulomb coefficient μ ≥ 0 [-].
    half_length, half_width
        X and Y, the pad's half extents along x_G and y_G [m], ≥ 0.
    """
    x, y = half_length, half_width
    rows = [
        [1.0, 0.0, -mu, 0.0, 0.0, 0.0],
        [-1.0, 0.0, -mu, 0.0, 0.0, 0.0],
        [0.0, 1.0, -mu, 0.0, 0.0, 0.0],
        [0.0, -1.0, -mu, 0.0, 0.0, 0.0],
        [0.0, 0.0, -y, 1.0, 0.0, 0.0],
        [0.0, 0.0, -y, -1.0, 0.0, 0.0],
        [0.0, 0.0, -x, 0.0, 1.0, 0.0],
        [0.0, 0.0, -x, 0.0, -1.0, 0.0],
    ]
    yaw = -mu * (x + y)
    for s1 in (1.0, -1.0):
        for s2 in (1.0, -1.0):
            # τ_min ≤ τ_z: s1 (Y f_x − μ τ_x) + s2 (X f_y − μ τ_y) − μ(X+Y) f_z − τ_z ≤ 0
            rows.append([s1 * y, s2 * x, yaw, -s1 * mu, -s2 * mu, -1.0])
            # τ_z ≤ τ_max: s1 (Y f_x + μ τ_x) + s2 (X f_y + μ τ_y) − μ(X+Y) f_z + τ_z ≤ 0
            rows.append([s1 * y, s2 * x, yaw, s1 * mu, s2 * mu, 1.0])
    # Order: friction, CoP, then the yaw rows (as SURFACE_ROW_NAMES).
    return np.array(rows, dtype=float)
