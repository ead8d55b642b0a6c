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
from functools import cached_property

import numpy as np
from numpy.typing import NDArray

from ...kernels.programs import kernel as program_kernel
from ...solvers.quadratic_program import SecondOrderCone
from .arm_limits import AXES, ArmLimits, FrictionLimits
from .effort import EffortLimits
from .surface import SURFACE_ROW_NAMES, surface_rows

Array = NDArray[np.float64]

Label = tuple[int, str]
"""(arm index, limit name) of one row or cone."""


_NO_ROWS = np.zeros((0, 6))
_NO_CONE_MATRICES = np.zeros((0, 3, 3))
_NO_CONE_DIRECTIONS = np.zeros((0, 3))
_NO_CONE_BOUNDS = np.zeros(0)
_NO_INDICES = np.zeros(0, dtype=np.int64)
"""The empty fields of constraints without rows or without cones, shared: they have no
element to write (and stay writable, so the slack kernel sees the one array type it is
compiled for)."""


@dataclass(frozen=True)
class LimitConstraints:
    """All limits of one problem as constraints on φ ∈ R^{6n}, packed per arm.

    Every row and cone acts on one arm's φ_a = [f_a; t_a] only, so each is stored as its 6
    (or 3) coefficients on that arm: the packed form the slack kernel reads
    (`allocsvc.kernels.program_rows.limit_slacks`), with no AllocationProblem and no dense
    matrix. The dense G and the `SecondOrderCone` objects a solver's program needs are built
    from it on first use.

    Any block of rows G·φ ≤ g on one arm joins the same way: a member of `ArmLimits` that
    `limit_constraints` hands to `_Builder.packed_rows` as (m × 6) coefficients on that arm's
    φ_a (task axes), m right-hand sides and m names — as the robot's effort rows
    (`EffortLimits.rows`) do. The slacks (`slacks_into`, one compiled pass), the closed form's
    fast path (`allocsvc.allocation.limits.verification.fast_path(constraints, φ, h)`, on the
    request kernel's φ with no AllocationProblem), the active limits and every solver's
    program then treat the block like every other limit.

    Attributes
    ----------
    n_arms
        Number of arms n.
    arm_rows, row_arm, g
        Linear rows: row r is arm_rows[r]·φ_{row_arm[r]} ≤ g[r], shapes (m, 6), (m,) int64 and
        (m,) [N or N m]; rows have norm ≥ 1.
    linear_labels
        (arm, name) of each row.
    cone_matrices, cone_parts, cone_sizes, cone_directions, cone_bounds, cone_arm
        Cone c: ‖M_c·φ_a[p : p + 3]‖ ≤ d_cᵀ·f_a + b_c with a = cone_arm[c], p = cone_parts[c]
        (0: the force, 3: the torque), M_c = cone_matrices[c] (3 × 3, its first
        cone_sizes[c] rows used, the others zero), d_c = cone_directions[c] (on the force).
    cone_labels
        (arm, name) of each cone.
    """

    n_arms: int
    arm_rows: Array
    row_arm: NDArray[np.int64]
    g: Array
    linear_labels: tuple[Label, ...]
    cone_matrices: Array = field(default_factory=lambda: _NO_CONE_MATRICES)
    cone_parts: NDArray[np.int64] = field(default_factory=lambda: _NO_INDICES)
    cone_sizes: NDArray[np.int64] = field(default_factory=lambda: _NO_INDICES)
    cone_directions: Array = field(default_factory=lambda: _NO_CONE_DIRECTIONS)
    cone_bounds: Array = field(default_factory=lambda: _NO_CONE_BOUNDS)
    cone_arm: NDArray[np.int64] = field(default_factory=lambda: _NO_INDICES)
    cone_labels: tuple[Label, ...] = field(default=())

    @property
    def has_linear(self) -> bool:
        """True if there is at least one linear row."""
        return self.arm_rows.shape[0] > 0

    @property
    def has_cones(self) -> bool:
        """True if an exact formulation needs a conic solver."""
        return self.cone_bounds.shape[0] > 0

    @cached_property
    def G(self) -> Array:  # noqa: N802 - the matrix's name in G·φ ≤ g
        """The rows as one dense (m, 6n) matrix [-], for a solver's program."""
        m = self.arm_rows.shape[0]
        dense = np.zeros((m, 6 * self.n_arms))
        columns = 6 * self.row_arm[:, None] + np.arange(6)
        dense[np.arange(m)[:, None], columns] = self.arm_rows
        return dense

    @cached_property
    def cones(self) -> tuple[SecondOrderCone, ...]:
        """‖M·φ + c‖ ≤ aᵀ·φ + d on the whole φ, one per cone, for a solver's program."""
        size = 6 * self.n_arms
        out = []
        for c in range(self.cone_bounds.shape[0]):
            rows = int(self.cone_sizes[c])
            start = 6 * int(self.cone_arm[c])
            part = start + int(self.cone_parts[c])
            matrix = np.zeros((rows, size))
            matrix[:, part : part + 3] = self.cone_matrices[c, :rows]
            direction = np.zeros(size)
            direction[start : start + 3] = self.cone_directions[c]
            out.append(
                SecondOrderCone(matrix, np.zeros(rows), direction, float(self.cone_bounds[c]))
            )
        return tuple(out)

    @cached_property
    def _labels(self) -> tuple[Label, ...]:
        return self.linear_labels + self.cone_labels

    def slacks_into(self, phi: Array, out: Array) -> float:
        """Every slack, rows then cones, into `out` (size m + k); returns the smallest (inf when
        there is none, NaN when one is NaN) [N or N m]. φ: float64, C-contiguous, size 6n."""
        return float(
            program_kernel("limit_slacks", variables=phi.shape[0])(
                self.arm_rows,
                self.g,
                self.row_arm,
                self.cone_matrices,
                self.cone_parts,
                self.cone_directions,
                self.cone_bounds,
                self.cone_arm,
                phi,
                out,
            )
        )

    def slacks(self, phi: Array) -> tuple[Array, Array]:
        """Slack of every row (g − G·φ) and every cone (aᵀφ + d − ‖Mφ + c‖); ≥ 0 holds.

        Units: [N] or [N m], like the limit the row states.
        """
        both = self.all_slacks(phi)
        m = self.arm_rows.shape[0]
        return both[:m], both[m:]

    def all_slacks(self, phi: Array) -> Array:
        """Every slack, rows then cones, in the order of the labels [N or N m]."""
        out = np.empty(self.arm_rows.shape[0] + self.cone_bounds.shape[0])
        self.slacks_into(np.ascontiguousarray(phi, dtype=float), out)
        return out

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
        labels = self._labels
        for index in np.flatnonzero(slacks <= tolerance).tolist():
            arm, name = labels[index]
            if name not in names[arm]:
                names[arm].append(name)
        return tuple(tuple(arm_names) for arm_names in names)


def violation_of(slacks: Array) -> float:
    """max(0, −min slack) [N or N m]; inf when a slack is NaN (a NaN's min is NaN, and
    max(0, NaN) would be 0: "no violation", whatever the other slacks say)."""
    if not slacks.size:
        return 0.0
    smallest = float(slacks.min())
    return math.inf if math.isnan(smallest) else max(0.0, -smallest)


class _Builder:
    """Accumulates packed rows and cones for one problem."""

    def __init__(self, n_arms: int) -> None:
        self.n_arms = n_arms
        self.rows: list[Array] = []
        self.row_arm: list[int] = []
        self.rhs: list[float] = []
        self.labels: list[Label] = []
        self.cone_matrices: list[Array] = []
        self.cone_parts: list[int] = []
        self.cone_sizes: list[int] = []
        self.cone_directions: list[Array] = []
        self.cone_bounds: list[float] = []
        self.cone_arm: list[int] = []
        self.cone_labels: list[Label] = []

    def row(
        self, arm: int, force: Array | None, torque: Array | None, rhs: float, name: str
    ) -> None:
        """Add (force, torque)·φ_arm ≤ rhs."""
        row = np.zeros(6)
        if force is not None:
            row[:3] = force
        if torque is not None:
            row[3:] = torque
        self.rows.append(row)
        self.row_arm.append(arm)
        self.rhs.append(rhs)
        self.labels.append((arm, name))

    def packed_rows(self, arm: int, rows: Array, rhs: Array, names: Sequence[str]) -> None:
        """Add the block rows·φ_arm ≤ rhs: rows (m × 6) on the arm's φ_a = [f; t] in task axes,
        rhs (m) [N or N m], one name per row."""
        self.rows.extend(np.asarray(rows, dtype=float))
        self.row_arm.extend([arm] * len(names))
        self.rhs.extend(np.asarray(rhs, dtype=float).tolist())
        self.labels.extend((arm, name) for name in names)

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
        matrix = np.zeros((3, 3))
        matrix[: matrix_on_part.shape[0]] = matrix_on_part
        self.cone_matrices.append(matrix)
        self.cone_parts.append(part)
        self.cone_sizes.append(matrix_on_part.shape[0])
        self.cone_directions.append(
            np.zeros(3) if direction_on_force is None else np.asarray(direction_on_force, float)
        )
        self.cone_bounds.append(float(bound))
        self.cone_arm.append(arm)
        self.cone_labels.append((arm, name))

    def coefficients(self, arm: int, row: list[float], rhs: float, name: str) -> None:
        """Add row·φ_arm ≤ rhs, the row's 6 coefficients as a list."""
        self.rows.append(row)  # type: ignore[arg-type]  # np.array in `build` stacks it
        self.row_arm.append(arm)
        self.rhs.append(rhs)
        self.labels.append((arm, name))

    def bounds(self, arm: int, limits: ArmLimits) -> None:
        axes = limits.rotation_frame_to_task.T.tolist()  # axes[k]: the bound frame's axis k
        zero = [0.0, 0.0, 0.0]
        for quantity, low, high in (
            ("force", limits.force_min, limits.force_max),
            ("torque", limits.torque_min, limits.torque_max),
        ):
            if low is None and high is None:
                continue
            highs = [math.inf] * 3 if high is None else high.tolist()
            lows = [-math.inf] * 3 if low is None else low.tolist()
            for k in range(3):
                e = axes[k]
                if math.isfinite(highs[k]):
                    row = e + zero if quantity == "force" else zero + e
                    self.coefficients(arm, row, highs[k], f"{quantity}_max.{AXES[k]}")
                if math.isfinite(lows[k]):
                    minus = [-v for v in e]
                    row = minus + zero if quantity == "force" else zero + minus
                    self.coefficients(arm, row, -lows[k], f"{quantity}_min.{AXES[k]}")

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
        self.packed_rows(arm, rows, rhs, names)

    def build(self) -> LimitConstraints:
        rows = np.array(self.rows, dtype=float) if self.rows else _NO_ROWS
        linear = dict(
            n_arms=self.n_arms,
            arm_rows=rows,
            row_arm=np.array(self.row_arm, dtype=np.int64),
            g=np.array(self.rhs, dtype=float),
            linear_labels=tuple(self.labels),
        )
        if not self.cone_bounds:  # the usual box or pyramid: the empty cone fields' defaults
            return LimitConstraints(**linear)  # type: ignore[arg-type]
        return LimitConstraints(
            **linear,  # type: ignore[arg-type]
            cone_matrices=np.array(self.cone_matrices),
            cone_parts=np.array(self.cone_parts, dtype=np.int64),
            cone_sizes=np.array(self.cone_sizes, dtype=np.int64),
            cone_directions=np.array(self.cone_directions),
            cone_bounds=np.array(self.cone_bounds, dtype=float),
            cone_arm=np.array(self.cone_arm, dtype=np.int64),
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
