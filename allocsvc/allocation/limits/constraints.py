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
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ...kernels import limit_rows
from ...kernels.limit_rows import kernel as limit_kernel
from ...kernels.programs import kernel as program_kernel
from ...solvers.quadratic_program import SecondOrderCone
from ...tolerances import ACTIVE_TOLERANCE, FAST_PATH_TOLERANCE
from .arm_limits import ArmLimits, FrictionLimits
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
    `limit_constraints` hands to `LimitRowBuilder.packed_rows` as (m × 6) coefficients on that arm's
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
        return self.names_at(np.flatnonzero(slacks <= tolerance).tolist())

    def names_at(self, positions: Sequence[int]) -> tuple[tuple[str, ...], ...]:
        """Per arm, the names of the limits at `positions` (ascending, rows then cones), each
        name once per arm."""
        labels = self._labels if self.cone_labels else self.linear_labels  # no concatenation
        return label_names(labels, positions, self.n_arms)


def label_names(
    labels: Sequence[Label], positions: Sequence[int], n_arms: int
) -> tuple[tuple[str, ...], ...]:
    """Per arm, the names of the (arm, name) `labels` at `positions` (ascending), each name
    once per arm."""
    names: list[list[str]] = [[] for _ in range(n_arms)]
    for index in positions:
        arm, name = labels[index]
        arm_names = names[arm]
        if name not in arm_names:
            arm_names.append(name)
    return tuple(tuple(arm_names) for arm_names in names)


def violation_of(slacks: Array) -> float:
    """max(0, −min slack) [N or N m]; inf when a slack is NaN (a NaN's min is NaN, and
    max(0, NaN) would be 0: "no violation", whatever the other slacks say)."""
    if not slacks.size:
        return 0.0
    smallest = float(slacks.min())
    return math.inf if math.isnan(smallest) else max(0.0, -smallest)


_NO_BLOCKS = np.zeros((0, limit_rows.BLOCK_FIELDS))
_IDENTITY9 = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)
_FRICTION_MODELS = {
    "cone": limit_rows.MODEL_CONE,
    "pyramid": limit_rows.MODEL_PYRAMID,
    "pyramid_outer": limit_rows.MODEL_PYRAMID_OUTER,
    "surface": limit_rows.MODEL_SURFACE,
}
_ABSENT = (math.inf, math.inf, math.inf)
_ABSENT_BELOW = (-math.inf, -math.inf, -math.inf)
_NO_LIMITS = (0.0,) * limit_rows.SPEC_FIELDS
_NO_FRICTION = (0.0,) * (limit_rows.SPEC_FRAME - limit_rows.SPEC_HAS_FRICTION)


def spec_row(
    frame: Sequence[float] | float | None,
    bounds: tuple[Sequence[float] | None, ...] | None,
    force_norm_max: float | None = None,
    torque_norm_max: float | None = None,
    friction: tuple[Any, ...] | None = None,
) -> list[float]:
    """One arm's spec row for the compiled row builder (`limit_rows.SPEC_*`, SPEC_FIELDS
    numbers): the one place checked limit members become the kernel's numbers.

    `frame`: a `limit_rows.FRAME_*` code (R_F from the request kernel's outputs), anything
    else for rotations given beside the spec (`FRAME_GIVEN`). `bounds`, the norms and
    `friction` as `LimitRowBuilder.add_arm` takes them; `bounds` None: an arm without limits.
    """
    if bounds is None:
        return list(_NO_LIMITS)
    force_min, force_max, torque_min, torque_max = bounds
    spec = [1.0]
    spec += _ABSENT_BELOW if force_min is None else force_min
    spec += _ABSENT if force_max is None else force_max
    spec += _ABSENT_BELOW if torque_min is None else torque_min
    spec += _ABSENT if torque_max is None else torque_max
    spec.append(math.inf if force_norm_max is None else force_norm_max)
    spec.append(math.inf if torque_norm_max is None else torque_norm_max)
    if friction is None:
        spec += _NO_FRICTION
    else:
        mu, normal_min, normal_max, model, facets, torsion_mu, _, _ = friction
        spec += (
            1.0, mu, normal_min, math.inf if normal_max is None else normal_max,
            float(_FRICTION_MODELS[model]), float(facets),
            math.inf if torsion_mu is None else torsion_mu,
        )  # fmt: skip
    spec.append(frame if isinstance(frame, float) else limit_rows.FRAME_GIVEN)
    return spec


def spec_has_cones(spec: Sequence[float]) -> bool:
    """True if the arm of spec row `spec` needs a second-order cone (an exact friction cone, a
    force or torque norm bound)."""
    return spec[limit_rows.SPEC_HAS] != 0.0 and (
        spec[limit_rows.SPEC_FORCE_NORM_MAX] != math.inf
        or spec[limit_rows.SPEC_TORQUE_NORM_MAX] != math.inf
        or (
            spec[limit_rows.SPEC_HAS_FRICTION] != 0.0
            and spec[limit_rows.SPEC_MODEL] == limit_rows.MODEL_CONE
        )
    )


def surface_block(friction: tuple[Any, ...]) -> Array:
    """A surface pad's rows (`surface.surface_rows`, grapple axes) as a row block of the
    compiled row builder, named `SURFACE_ROW_NAMES`; `friction`: a surface contact's fields
    (`friction_fields`)."""
    mu, _, _, _, _, _, half_length, half_width = friction
    pad = surface_rows(mu, half_length, half_width)
    block = np.zeros((pad.shape[0], limit_rows.BLOCK_FIELDS))
    block[:, :6] = pad
    block[:, limit_rows.BLOCK_AXES] = limit_rows.BLOCK_GRAPPLE
    return block


def _no_blocks(n_arms: int) -> NDArray[np.int64]:
    """The block starts of n arms without row blocks (zeros; shared, read only by the kernel)."""
    starts = _NO_BLOCK_STARTS.get(n_arms)
    if starts is None:
        starts = _NO_BLOCK_STARTS.setdefault(n_arms, np.zeros(n_arms + 1, dtype=np.int64))
    return starts


_NO_BLOCK_STARTS: dict[int, NDArray[np.int64]] = {}


class LimitRowBuilder:
    """Packs every arm's limits for the compiled row builder (`allocsvc.kernels.limit_rows`
    `build_limit_rows`): the one place a limit becomes rows and cones — `limit_constraints`
    from `ArmLimits`, the codec's decoder straight from a request's ``limits``.

    Arms are added in φ's order (`add_arm`), each with the rotations of its bound frame and its
    grapple (row-major, task axes) and its checked members; `build` makes the rows, `standing`
    the rows and the closed form's standing against them in one compiled call.
    """

    def __init__(self, n_arms: int, request: tuple[Array, Array] | None = None) -> None:
        """`request`: the request kernel's arm rows of this request and its summary row, when
        arms are added with a `limit_rows.FRAME_*` code for their rotations (`add_arm`)."""
        self.n_arms = n_arms
        self.request = request
        self.spec: list[float] = []
        self.rotations: list[float] = []
        self.capacity = 0
        """Room for the rows (`limit_rows.row_capacity`), set when the arrays are packed."""
        self.blocks: list[Array] = []
        self.block_start = [0]
        self.block_names: list[str] = []
        self.has_cones = False
        """True once an arm added needs a second-order cone (an exact friction cone, a norm)."""

    def add_arm(
        self,
        frame_rotation: Sequence[float] | float | None,
        grapple_rotation: Sequence[float] | None,
        bounds: tuple[Sequence[float] | None, ...] | None,
        force_norm_max: float | None = None,
        torque_norm_max: float | None = None,
        friction: tuple[Any, ...] | None = None,
        effort: tuple[Array, Array, tuple[str, ...]] | None = None,
    ) -> None:
        """Add the next arm.

        Parameters
        ----------
        frame_rotation, grapple_rotation
            R_F and R_G, 9 numbers row-major (task axes); None for identity. Or R_F as a
            `limit_rows.FRAME_*` code (grapple, load or task): both are then taken from the
            request kernel's outputs (the builder's `request`), and `grapple_rotation` is unused.
        bounds
            force_min, force_max, torque_min, torque_max: 3 components each (±inf where
            unbounded) or None; None for an arm without limits (then only `effort` counts).
        force_norm_max, torque_norm_max
            [N], [N m] or None.
        friction
            `FrictionLimits`' fields in their order (`friction_fields`), or None.
        effort
            A row block on this arm in task axes (`EffortLimits.rows`: rows m × 6, rhs m, names).
        """
        if self.request is None:
            assert not isinstance(frame_rotation, float)
            self.rotations += _IDENTITY9 if frame_rotation is None else frame_rotation
            self.rotations += _IDENTITY9 if grapple_rotation is None else grapple_rotation
        row = spec_row(frame_rotation, bounds, force_norm_max, torque_norm_max, friction)
        self.add_spec(row, friction, effort)

    def add_spec(
        self,
        row: Sequence[float],
        friction: tuple[Any, ...] | None,
        effort: tuple[Array, Array, tuple[str, ...]] | None = None,
    ) -> None:
        """Add the next arm by its spec row (`spec_row`; for a builder without a `request`,
        its rotations must be added as `add_arm` adds them), its friction fields (a surface
        pad's rows come from them) and its effort rows (see `add_arm`)."""
        self.spec += row
        if spec_has_cones(row):
            self.has_cones = True
        if friction is not None and friction[3] == "surface":
            self._block(surface_block(friction), SURFACE_ROW_NAMES)
        self._effort(effort)
        self.block_start.append(len(self.block_names))

    def _effort(self, effort: tuple[Array, Array, tuple[str, ...]] | None) -> None:
        """Add the current arm's effort rows (see `add_arm`) as a task-axes block."""
        if effort is None:
            return
        rows, rhs, names = effort
        block = np.zeros((len(names), limit_rows.BLOCK_FIELDS))
        block[:, :6] = rows
        block[:, limit_rows.BLOCK_RHS] = rhs
        self._block(block, names)

    def _block(self, block: Array, names: Sequence[str]) -> None:
        self.blocks.append(block)
        self.block_names += names

    def _arrays(self) -> tuple[Any, ...]:
        """The kernel's inputs (spec, rotations unless of a request, blocks, block starts) and
        its outputs (rows, float and int buffers)."""
        n = self.n_arms
        spec = np.fromiter(self.spec, float, len(self.spec)).reshape(n, limit_rows.SPEC_FIELDS)
        blocks = np.concatenate(self.blocks) if self.blocks else _NO_BLOCKS
        starts = np.array(self.block_start, dtype=np.int64) if self.blocks else _no_blocks(n)
        self.capacity = limit_rows.row_capacity(spec, blocks.shape[0])
        floats, ints = limit_rows.buffer_sizes(self.capacity, self._cones)
        inputs: tuple[Any, ...] = (spec, blocks, starts)
        if self.request is None:
            rotations = np.fromiter(self.rotations, float, len(self.rotations))
            inputs = (spec, rotations.reshape(n, limit_rows.ROTATION_FIELDS), blocks, starts)
        return (
            *inputs,
            np.empty((self.capacity, 6)),
            np.empty(floats),
            np.empty(ints, dtype=np.int64),
        )

    @property
    def _cones(self) -> int:
        return self.n_arms * limit_rows.CONES_PER_ARM

    def build(self) -> LimitConstraints:
        """The rows and cones of every arm added (`build_limit_rows`, compiled)."""
        arrays = self._arrays()
        if self.request is None:
            m, k = limit_kernel("pack_limit_rows")(*arrays)
        else:
            m, k = limit_kernel("request_limit_rows")(*arrays[:-3], *self.request, *arrays[-3:])
        return self._constraints(arrays, m, k)

    def standing(
        self,
    ) -> tuple[tuple[tuple[str, ...], ...] | None, Callable[[], LimitConstraints]]:
        """The request's closed form φ's standing against the rows (`verification.fast_path`'s
        test, in the same compiled call that builds them): per arm its active limits when φ
        keeps every limit, else None; and what builds the `LimitConstraints` when they are
        needed. φ and h are the request kernel's, so only a builder of a `request` stands."""
        request = self.request
        assert request is not None, "standing needs the request kernel's rows"
        arrays = self._arrays()
        inputs, outputs = arrays[:-3], arrays[-3:]
        m, k, _, count = limit_kernel("request_limit_standing")(
            *inputs, *request, FAST_PATH_TOLERANCE, ACTIVE_TOLERANCE, *outputs
        )
        if count < 0:
            return None, lambda: self._constraints(arrays, m, k)
        build = lambda: self._constraints(arrays, m, k)  # noqa: E731
        if not count:
            return ((),) * self.n_arms, build
        ints = arrays[-1].tolist()
        _, _, _, _, cone_ints, active = limit_rows.buffer_sections(self.capacity, self._cones)
        names = self._names
        per_arm: list[list[str]] = [[] for _ in range(self.n_arms)]
        for position in ints[active : active + count]:
            if position < m:
                arm, code = ints[position], ints[self.capacity + position]
            else:
                cone = cone_ints + position - m
                arm = ints[cone + 2 * self._cones]
                code = ints[cone + 3 * self._cones]
            name = names[code]
            if name not in per_arm[arm]:
                per_arm[arm].append(name)
        return tuple(tuple(arm_names) for arm_names in per_arm), build

    @property
    def _names(self) -> tuple[str, ...]:
        return limit_rows.NAMES + tuple(self.block_names)

    def _constraints(self, arrays: tuple[Any, ...], m: int, k: int) -> LimitConstraints:
        rows, floats, ints = arrays[-3:]
        capacity, cones = self.capacity, self._cones
        bounds, directions, matrices, _, cone_ints, _ = limit_rows.buffer_sections(capacity, cones)
        names = self._names
        row_arm = ints[:m]
        linear = dict(
            n_arms=self.n_arms,
            arm_rows=rows[:m] if m else _NO_ROWS,
            row_arm=row_arm,
            g=floats[:m],
            linear_labels=tuple(
                zip(
                    row_arm.tolist(),
                    [names[c] for c in ints[capacity : capacity + m].tolist()],
                    strict=True,
                )
            ),
        )
        if not k:  # the usual box or pyramid: the empty cone fields' defaults
            return LimitConstraints(**linear)  # type: ignore[arg-type]
        cone_arm = ints[cone_ints + 2 * cones : cone_ints + 2 * cones + k]
        codes = ints[cone_ints + 3 * cones : cone_ints + 3 * cones + k]
        return LimitConstraints(
            **linear,  # type: ignore[arg-type]
            cone_matrices=floats[matrices : matrices + 9 * k].reshape(k, 3, 3),
            cone_parts=ints[cone_ints : cone_ints + k],
            cone_sizes=ints[cone_ints + cones : cone_ints + cones + k],
            cone_directions=floats[directions : directions + 3 * k].reshape(k, 3),
            cone_bounds=floats[bounds : bounds + k],
            cone_arm=cone_arm,
            cone_labels=tuple(
                zip(cone_arm.tolist(), [names[c] for c in codes.tolist()], strict=True)
            ),
        )


def limit_constraints(limits: Sequence[ArmLimits | None]) -> LimitConstraints:
    """Rows and cones of every arm's limits (see the module table), on φ ∈ R^{6n}.

    Parameters
    ----------
    limits
        One entry per arm, in φ's order; None for an arm without limits.
    """
    builder = LimitRowBuilder(len(limits))
    for arm_limits in limits:
        if arm_limits is None:
            builder.add_arm(None, None, None)
            continue
        friction = arm_limits.friction
        builder.add_arm(
            arm_limits.rotation_frame_to_task.reshape(-1).tolist(),
            arm_limits.rotation_grapple_to_task.reshape(-1).tolist(),
            (
                _listed(arm_limits.force_min),
                _listed(arm_limits.force_max),
                _listed(arm_limits.torque_min),
                _listed(arm_limits.torque_max),
            ),
            arm_limits.force_norm_max,
            arm_limits.torque_norm_max,
            None if friction is None else friction_fields(friction),
            None if arm_limits.effort is None else arm_limits.effort.rows(),
        )
    return builder.build()


def friction_fields(
    friction: FrictionLimits,
) -> tuple[float, float, float | None, str, int, float | None, float | None, float | None]:
    """`FrictionLimits`' fields in the order `LimitRowBuilder.add_arm` takes them."""
    return (
        friction.mu, friction.normal_min, friction.normal_max, friction.model,
        int(friction.facets), friction.torsion_mu, friction.half_length, friction.half_width,
    )  # fmt: skip


def _listed(bound: Array | None) -> list[float] | None:
    return None if bound is None else bound.tolist()  # type: ignore[no-any-return]
