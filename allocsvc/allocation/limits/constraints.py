"""Limits as constraints on the stacked φ: linear rows G·φ ≤ g and second-order cones.

One row or cone per limit member, each labelled with its arm and a name (``force_max.x``,
``friction_cone`` …). The same object builds the program, verifies an answer, decides the fast
path and reports the active limits, so the four can never disagree about what a limit means.

Rows (per arm, φ_i = [f; t] in task axes, R_F the bound frame, (x, y, z) = columns of R_G):

==================  ==========================================  ======================
name                constraint                                  kind
==================  ==========================================  ======================
force_max.k         (R_F e_k)ᵀ f ≤ max_k                        linear
force_min.k         −(R_F e_k)ᵀ f ≤ −min_k                      linear
torque_max/min.k    the same on t                               linear
normal_min          −zᵀ f ≤ −normal_min                         linear
normal_max          zᵀ f ≤ normal_max                           linear
friction_pyramid    (cos θ_j x + sin θ_j y)ᵀ f ≤ μ c zᵀ f       linear, one per facet
torsion             ±zᵀ t ≤ γ zᵀ f                              linear, two rows
friction_cone       ‖(xᵀ f, yᵀ f)‖ ≤ μ zᵀ f                      SOC
force_norm_max      ‖f‖ ≤ F                                     SOC
torque_norm_max     ‖t‖ ≤ T                                     SOC
surface_friction    |f_x|, |f_y| ≤ μ f_z of a pad (grapple axes)  linear, 4 rows (`surface`)
surface_cop         |τ_x| ≤ Y f_z, |τ_y| ≤ X f_z                linear, 4 rows
surface_yaw         τ_min ≤ τ_z ≤ τ_max                         linear, 8 rows
effort:<joint>:max  A_j φ_i ≤ limit_j − τ₀_j (normalised)        linear (`effort`)
effort:<joint>:min  −A_j φ_i ≤ limit_j + τ₀_j (normalised)       linear
==================  ==========================================  ======================

with θ_j = 2πj/k and c = cos(π/k) for the inscribed pyramid (its vertices lie on the cone, so
it is inside the cone), c = 1 for the circumscribed one (its faces touch the cone).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ...solvers.quadratic_program import SecondOrderCone
from .arm_limits import AXES, ArmLimits, FrictionLimits
from .effort import EffortLimits
from .surface import SURFACE_ROW_NAMES, surface_rows

Array = NDArray[np.float64]

Label = tuple[int, str]
"""(arm index, limit name) of one row or cone."""


@dataclass(frozen=True)
class LimitConstraints:
    """All limits of one problem as constraints on φ ∈ R^{6n}.

    Attributes
    ----------
    n_arms
        Number of arms n.
    G, g
        Linear rows G·φ ≤ g, shapes (m, 6n) and (m,) [N or N m]; rows have norm ≥ 1.
    linear_labels
        (arm, name) of each row.
    cones
        ‖M·φ + c‖ ≤ aᵀ·φ + d, one per cone limit.
    cone_labels
        (arm, name) of each cone.
    """

    n_arms: int
    G: Array
    g: Array
    linear_labels: tuple[Label, ...]
    cones: tuple[SecondOrderCone, ...] = field(default=())
    cone_labels: tuple[Label, ...] = field(default=())

    def __post_init__(self) -> None:
        """Stack the cones once, so that their slacks are a few array operations."""
        size = self.G.shape[1]
        cones = self.cones
        stack = object.__setattr__
        stack(self, "_labels", self.linear_labels + self.cone_labels)
        if not cones:
            return
        stack(self, "_cone_matrix", np.vstack([c.matrix for c in cones]))
        stack(self, "_cone_offset", np.concatenate([c.offset for c in cones]))
        stack(self, "_cone_direction", np.stack([c.direction for c in cones]).reshape(-1, size))
        stack(self, "_cone_bound", np.array([c.bound for c in cones], dtype=float))
        sizes = [c.matrix.shape[0] for c in cones]
        stack(self, "_cone_starts", np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(int))

    @property
    def has_linear(self) -> bool:
        """True if there is at least one linear row."""
        return self.G.shape[0] > 0

    @property
    def has_cones(self) -> bool:
        """True if an exact formulation needs a conic solver."""
        return bool(self.cones)

    def slacks(self, phi: Array) -> tuple[Array, Array]:
        """Slack of every row (g − G·φ) and every cone (aᵀφ + d − ‖Mφ + c‖); ≥ 0 holds.

        Units: [N] or [N m], like the limit the row states.
        """
        linear = self.g - self.G @ phi
        if not self.cones:
            return linear, np.zeros(0)
        inside = self._cone_matrix @ phi + self._cone_offset  # type: ignore[attr-defined]
        norms = np.sqrt(np.add.reduceat(inside * inside, self._cone_starts))  # type: ignore[attr-defined]
        conic = self._cone_direction @ phi + self._cone_bound - norms  # type: ignore[attr-defined]
        return linear, conic

    def all_slacks(self, phi: Array) -> Array:
        """Every slack, rows then cones, in the order of the labels [N or N m]."""
        linear, conic = self.slacks(phi)
        return np.concatenate([linear, conic]) if conic.size else linear

    def max_violation(self, phi: Array) -> float:
        """max(0, −slack) over every row and cone [N or N m]: 0 when every limit holds."""
        return violation_of(self.all_slacks(phi))

    def active(self, phi: Array, tolerance: float) -> tuple[tuple[str, ...], ...]:
        """Per arm, the names of the limits whose slack is at most `tolerance` [N or N m].

        A name appears once per arm (a pyramid or torsion limit has several rows), in the order
        the limits are listed in the module table.
        """
        return self.active_of(self.all_slacks(phi), tolerance)

    def active_of(self, slacks: Array, tolerance: float) -> tuple[tuple[str, ...], ...]:
        """`active` for slacks already computed by `all_slacks`."""
        names: list[list[str]] = [[] for _ in range(self.n_arms)]
        labels: tuple[Label, ...] = self._labels  # type: ignore[attr-defined]
        for index in np.flatnonzero(slacks <= tolerance):
            arm, name = labels[index]
            if name not in names[arm]:
                names[arm].append(name)
        return tuple(tuple(arm_names) for arm_names in names)


def violation_of(slacks: Array) -> float:
    """max(0, −min slack) [N or N m]."""
    return max(0.0, -float(slacks.min())) if slacks.size else 0.0


class _Builder:
    """Accumulates rows and cones for one problem."""

    def __init__(self, n_arms: int) -> None:
        self.size = 6 * n_arms
        self.n_arms = n_arms
        self.rows: list[Array] = []
        self.rhs: list[float] = []
        self.labels: list[Label] = []
        self.cones: list[SecondOrderCone] = []
        self.cone_labels: list[Label] = []

    def row(
        self, arm: int, force: Array | None, torque: Array | None, rhs: float, name: str
    ) -> None:
        """Add (force, torque)·φ_arm ≤ rhs."""
        row = np.zeros(self.size)
        if force is not None:
            row[6 * arm : 6 * arm + 3] = force
        if torque is not None:
            row[6 * arm + 3 : 6 * arm + 6] = torque
        self.rows.append(row)
        self.rhs.append(rhs)
        self.labels.append((arm, name))

    def cone(
        self,
        arm: int,
        matrix_on_part: Array,
        part: int,
        direction_on_force: Array | None,
        bound: float,
        name: str,
    ) -> None:
        """Add ‖matrix·φ_arm[part] ‖ ≤ direction·f_arm + bound (part 0: force, 3: torque)."""
        matrix = np.zeros((matrix_on_part.shape[0], self.size))
        start = 6 * arm + part
        matrix[:, start : start + 3] = matrix_on_part
        direction = np.zeros(self.size)
        if direction_on_force is not None:
            direction[6 * arm : 6 * arm + 3] = direction_on_force
        self.cones.append(
            SecondOrderCone(matrix, np.zeros(matrix.shape[0]), direction, float(bound))
        )
        self.cone_labels.append((arm, name))

    def bounds(self, arm: int, limits: ArmLimits) -> None:
        axes = limits.rotation_frame_to_task
        for quantity, low, high in (
            ("force", limits.force_min, limits.force_max),
            ("torque", limits.torque_min, limits.torque_max),
        ):
            for k in range(3):
                e = axes[:, k]
                pair = (e, None) if quantity == "force" else (None, e)
                if high is not None and math.isfinite(high[k]):
                    self.row(arm, pair[0], pair[1], float(high[k]), f"{quantity}_max.{AXES[k]}")
                if low is not None and math.isfinite(low[k]):
                    neg = (None if pair[0] is None else -e, None if pair[1] is None else -e)
                    self.row(arm, neg[0], neg[1], -float(low[k]), f"{quantity}_min.{AXES[k]}")

    def friction(self, arm: int, friction: FrictionLimits, grapple_axes: Array) -> None:
        x, y, z = grapple_axes[:, 0], grapple_axes[:, 1], grapple_axes[:, 2]
        self.row(arm, -z, None, -friction.normal_min, "normal_min")
        if friction.normal_max is not None:
            self.row(arm, z, None, friction.normal_max, "normal_max")
        mu = friction.mu
        if friction.model == "surface":
            assert friction.half_length is not None and friction.half_width is not None
            rows = surface_rows(mu, friction.half_length, friction.half_width)
            for row, name in zip(rows, SURFACE_ROW_NAMES, strict=True):
                self.row(arm, grapple_axes @ row[:3], grapple_axes @ row[3:], 0.0, name)
        elif friction.model == "cone":
            self.cone(arm, np.stack([x, y]), 0, mu * z, 0.0, "friction_cone")
        else:
            k = int(friction.facets)
            # Inscribed: the facet's apothem is μ f_n cos(π/k), so its vertices lie on the cone.
            apothem = math.cos(math.pi / k) if friction.model == "pyramid" else 1.0
            for j in range(k):
                theta = 2.0 * math.pi * j / k
                u = math.cos(theta) * x + math.sin(theta) * y
                self.row(arm, u - mu * apothem * z, None, 0.0, "friction_pyramid")
        if friction.torsion_mu is not None:
            gamma = friction.torsion_mu
            self.row(arm, -gamma * z, z, 0.0, "torsion")
            self.row(arm, -gamma * z, -z, 0.0, "torsion")

    def norms(self, arm: int, limits: ArmLimits) -> None:
        if limits.force_norm_max is not None:
            self.cone(arm, np.eye(3), 0, None, limits.force_norm_max, "force_norm_max")
        if limits.torque_norm_max is not None:
            self.cone(arm, np.eye(3), 3, None, limits.torque_norm_max, "torque_norm_max")

    def effort(self, arm: int, effort: EffortLimits) -> None:
        rows, rhs, names = effort.rows()
        block = np.zeros((rows.shape[0], self.size))
        block[:, 6 * arm : 6 * arm + 6] = rows
        self.rows.extend(block)
        self.rhs.extend(rhs.tolist())
        self.labels.extend((arm, name) for name in names)

    def build(self) -> LimitConstraints:
        g_matrix = np.array(self.rows) if self.rows else np.zeros((0, self.size))
        return LimitConstraints(
            n_arms=self.n_arms,
            G=g_matrix,
            g=np.array(self.rhs, dtype=float),
            linear_labels=tuple(self.labels),
            cones=tuple(self.cones),
            cone_labels=tuple(self.cone_labels),
        )


def limit_constraints(limits: Sequence[ArmLimits | None]) -> LimitConstraints:
    """Rows and cones of every arm's limits (see the module table), on φ ∈ R^{6n}.

    Parameters
    ----------
    limits
        One entry per arm, in φ's order; None for an arm without limits.
    """
    builder = _Builder(len(limits))
    for arm, arm_limits in enumerate(limits):
        if arm_limits is None:
            continue
        builder.bounds(arm, arm_limits)
        if arm_limits.friction is not None:
            builder.friction(arm, arm_limits.friction, arm_limits.rotation_grapple_to_task)
        builder.norms(arm, arm_limits)
        if arm_limits.effort is not None:
            builder.effort(arm, arm_limits.effort)
    return builder.build()
