"""Seeded random limited problems where the limits bind, and an independent cvxpy formulation.

Problems are built around a strictly feasible φ_f (each arm pushing into the load, inside its
friction cone, inside its bounds), with h = B φ_f: so they are feasible, while the closed form
D h (which carries no squeeze) typically is not — the limits bind.

The cvxpy reference states every limit from the `ArmLimits` fields directly — rotations applied
to cvxpy expressions, the pyramid as a convex hull of its edge rays (V-representation, where
allocsvc uses facets) — so it shares no code with `allocsvc.allocation.limits.constraints`.
"""

from __future__ import annotations

import math
from dataclasses import replace

import cvxpy as cp
import numpy as np
from numpy.typing import NDArray

from allocsvc.allocation.limits import ArmLimits, FrictionLimits
from allocsvc.core.distribution import distribution_blocks
from allocsvc.core.grasp import grasp_blocks
from allocsvc.core.problem import AllocationProblem

Array = NDArray[np.float64]

KINDS = (
    "force_box_grapple",
    "force_box_task",
    "force_box_load",
    "torque_box",
    "force_norm",
    "torque_norm",
    "cone",
    "pyramid",
    "pyramid_outer",
    "torsion",
    "normal_max",
    "mixed",
)
"""One family per constraint kind (plus one mixing them all)."""

CONE_KINDS = frozenset({"force_norm", "torque_norm", "cone", "torsion", "normal_max", "mixed"})
"""Families whose exact program has a second-order cone."""

REFERENCE_SETTINGS = {"tol_gap_abs": 1e-10, "tol_gap_rel": 1e-10, "tol_feas": 1e-10}
"""Clarabel under cvxpy, tightened so that the reference is more accurate than what it checks."""


def rotation_towards(rng: np.random.Generator, z_axis: Array) -> Array:
    """A rotation whose third column is z_axis (normalised), spun randomly about it."""
    z = z_axis / np.linalg.norm(z_axis)
    helper = np.array([0.0, 0.0, 1.0]) if abs(z[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    spin = rng.uniform(-math.pi, math.pi)
    x, y = math.cos(spin) * x + math.sin(spin) * y, -math.sin(spin) * x + math.cos(spin) * y
    return np.stack([x, y, z], axis=1)


def random_rotation(rng: np.random.Generator) -> Array:
    """A uniformly random rotation matrix."""
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q = q @ np.diag(np.sign(np.diag(r)))
    return q if np.linalg.det(q) > 0 else -q


def _arm_limits(
    rng: np.random.Generator,
    kind: str,
    wrench: Array,
    rotation_grapple: Array,
    rotation_load: Array,
) -> ArmLimits:
    """Limits of one family that `wrench` (task axes) satisfies with margin."""
    force, torque = wrench[:3], wrench[3:]
    frame = {"force_box_task": "task", "force_box_load": "load"}.get(kind, "grapple")
    rotation = {"task": np.eye(3), "load": rotation_load, "grapple": rotation_grapple}[frame]
    base = ArmLimits(
        rotation_frame_to_task=rotation, rotation_grapple_to_task=rotation_grapple, frame=frame
    )
    f_frame, t_frame = rotation.T @ force, rotation.T @ torque
    f_grapple, t_grapple = rotation_grapple.T @ force, rotation_grapple.T @ torque
    normal = float(f_grapple[2])
    tangential = float(np.linalg.norm(f_grapple[:2]))
    margin = rng.uniform(1.05, 1.3)
    # μ with φ_f strictly inside even the inscribed 4-facet pyramid: ‖f_t‖∞-ish margin.
    mu = margin * math.sqrt(2.0) * tangential / normal
    if kind.startswith("force_box"):
        spread = np.abs(f_frame) * 0.1 + 1.0
        return replace(base, force_min=f_frame - spread, force_max=f_frame + spread)
    if kind == "torque_box":
        spread = np.abs(t_frame) * 0.1 + 0.2
        return replace(base, torque_min=t_frame - spread, torque_max=t_frame + spread)
    if kind == "force_norm":
        return replace(base, force_norm_max=float(np.linalg.norm(force)) * 1.02 + 0.01)
    if kind == "torque_norm":
        return replace(base, torque_norm_max=float(np.linalg.norm(torque)) * 1.02 + 0.01)
    if kind in ("cone", "pyramid", "pyramid_outer"):
        facets = int(rng.integers(3, 9))
        if kind == "pyramid":
            mu = margin * tangential / (normal * math.cos(math.pi / facets))
        return replace(base, friction=FrictionLimits(mu=mu, model=kind, facets=facets))  # type: ignore[arg-type]
    if kind == "torsion":
        gamma = margin * abs(float(t_grapple[2])) / normal + 1e-3
        return replace(base, friction=FrictionLimits(mu=mu, torsion_mu=gamma))
    if kind == "normal_max":
        return replace(
            base,
            friction=FrictionLimits(
                mu=mu, normal_min=0.2 * normal, normal_max=normal * rng.uniform(1.02, 1.1)
            ),
        )
    if kind == "mixed":
        spread = np.abs(t_frame) * 0.2 + 0.5
        gamma = margin * abs(float(t_grapple[2])) / normal + 1e-3
        return replace(
            base,
            torque_min=t_frame - spread,
            torque_max=t_frame + spread,
            force_norm_max=float(np.linalg.norm(force)) * 1.5,
            friction=FrictionLimits(mu=mu, normal_max=normal * 1.5, torsion_mu=gamma, model="cone"),
        )
    raise ValueError(kind)


def random_limited_problem(
    rng: np.random.Generator, n_arms: int, kind: str, internal: bool = False
) -> tuple[AllocationProblem, Array]:
    """A feasible problem of family `kind` and the strictly feasible φ_f it was built around.

    Arms sit around the CoM (0.2–0.5 m), their grapple +z pointing at the CoM (into the load);
    costs are random diagonal (torques weighted more); φ_f pushes 20–80 N into the load with
    tangential forces and torques of a few N and N m.
    """
    angles = 2 * math.pi * np.arange(n_arms) / n_arms + rng.uniform(-0.3, 0.3, n_arms)
    radius = rng.uniform(0.2, 0.5, n_arms)
    positions = np.stack(
        [radius * np.cos(angles), radius * np.sin(angles), rng.uniform(-0.1, 0.1, n_arms)], 1
    )
    com = rng.normal(size=3) * 0.02
    rotation_load = random_rotation(rng)
    wrenches = []
    limits = []
    for i in range(n_arms):
        rotation_grapple = rotation_towards(rng, com - positions[i])
        f_grapple = np.array([*rng.normal(size=2) * 6.0, rng.uniform(20.0, 80.0)])
        t_grapple = rng.normal(size=3) * 1.0
        wrench = np.concatenate([rotation_grapple @ f_grapple, rotation_grapple @ t_grapple])
        wrenches.append(wrench)
        limits.append(_arm_limits(rng, kind, wrench, rotation_grapple, rotation_load))
    phi_f = np.concatenate(wrenches)
    blocks = grasp_blocks(positions, com)
    costs = np.stack(
        [np.diag(rng.uniform(0.5, 2.0, 6) * np.array([1, 1, 1, 5, 5, 5])) for _ in range(n_arms)]
    )
    if kind in ("force_norm", "torque_norm"):
        # A norm bound binds when the closed form loads an arm more than φ_f does: let φ_f be
        # the equal-cost distribution of a random h and make the real costs differ per arm.
        h0 = np.concatenate([rng.normal(size=3) * 20.0, rng.normal(size=3) * 3.0])
        phi_f = (distribution_blocks(blocks, np.stack([np.eye(6)] * n_arms)) @ h0).reshape(-1)
        costs = costs * rng.uniform(0.1, 3.0, n_arms)[:, None, None]
        limits = [
            _arm_limits(
                rng, kind, phi_f[6 * i : 6 * i + 6], lim.rotation_grapple_to_task, rotation_load
            )
            for i, lim in enumerate(limits)
        ]
    h = np.einsum("nij,nj->i", blocks, phi_f.reshape(-1, 6))
    squeeze = rng.normal(size=6 * n_arms) * 3.0 if internal else None
    problem = AllocationProblem(
        grasp_blocks=blocks,
        cost_blocks=costs,
        required_wrench=h,
        arm_names=tuple(f"arm{i}" for i in range(n_arms)),
        internal_wrench=squeeze,
        limits=tuple(limits),
    )
    return problem, phi_f


def _pyramid_rays(friction: FrictionLimits) -> Array:
    """Edge rays (per unit f_n) of the pyramid in grapple (x, y): V-representation.

    allocsvc puts facet normals at 2πj/k; the edges then lie at (2j + 1)π/k, on the cone for the
    inscribed pyramid and at radius μ / cos(π/k) for the circumscribed one.
    """
    k = friction.facets
    radius = friction.mu if friction.model == "pyramid" else friction.mu / math.cos(math.pi / k)
    alpha = (2 * np.arange(k) + 1) * math.pi / k
    return radius * np.stack([np.cos(alpha), np.sin(alpha)], axis=1)


def cvxpy_limit_constraints(phi: cp.Variable, problem: AllocationProblem) -> list[cp.Constraint]:
    """Every limit of `problem` as cvxpy constraints on phi, straight from the ArmLimits fields."""
    constraints: list[cp.Constraint] = []
    for i, limits in enumerate(problem.limits or ()):
        if limits is None:
            continue
        f = phi[6 * i : 6 * i + 3]
        t = phi[6 * i + 3 : 6 * i + 6]
        rotation = limits.rotation_frame_to_task
        f_frame, t_frame = rotation.T @ f, rotation.T @ t
        for expr, low, high in (
            (f_frame, limits.force_min, limits.force_max),
            (t_frame, limits.torque_min, limits.torque_max),
        ):
            for k in range(3):
                if high is not None and np.isfinite(high[k]):
                    constraints.append(expr[k] <= high[k])
                if low is not None and np.isfinite(low[k]):
                    constraints.append(expr[k] >= low[k])
        if limits.force_norm_max is not None:
            constraints.append(cp.norm(f, 2) <= limits.force_norm_max)
        if limits.torque_norm_max is not None:
            constraints.append(cp.norm(t, 2) <= limits.torque_norm_max)
        friction = limits.friction
        if friction is None:
            continue
        grapple = limits.rotation_grapple_to_task
        f_grapple, t_grapple = grapple.T @ f, grapple.T @ t
        normal = f_grapple[2]
        constraints.append(normal >= friction.normal_min)
        if friction.normal_max is not None:
            constraints.append(normal <= friction.normal_max)
        if friction.model == "cone":
            constraints.append(cp.norm(f_grapple[:2], 2) <= friction.mu * normal)
        else:
            rays = _pyramid_rays(friction)
            weights = cp.Variable(len(rays), nonneg=True)
            constraints.append(f_grapple[:2] == rays.T @ weights)
            constraints.append(cp.sum(weights) == normal)
        if friction.torsion_mu is not None:
            constraints.append(cp.abs(t_grapple[2]) <= friction.torsion_mu * normal)
    return constraints


def _cost(phi: cp.Variable, problem: AllocationProblem) -> cp.Expression:
    shift = phi if problem.internal_wrench is None else phi - problem.internal_wrench
    return cp.quad_form(shift, cp.psd_wrap(problem.cost))


def cvxpy_reference(problem: AllocationProblem) -> Array | None:
    """min (φ − φ_int)ᵀC(φ − φ_int) s.t. Bφ = h and the limits, in cvxpy; None if infeasible."""
    phi = cp.Variable(6 * problem.n_arms)
    constraints = [problem.grasp @ phi == problem.required_wrench]
    constraints += cvxpy_limit_constraints(phi, problem)
    reference = cp.Problem(cp.Minimize(_cost(phi, problem)), constraints)
    reference.solve(solver=cp.CLARABEL, **REFERENCE_SETTINGS)
    if reference.status not in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE):
        return None
    return np.asarray(phi.value, dtype=float)


def cvxpy_closest_distance(problem: AllocationProblem) -> float:
    """min ‖Bφ − h‖₂ over the limits [N, N m], in cvxpy (the distance is well conditioned)."""
    phi = cp.Variable(6 * problem.n_arms)
    miss = problem.grasp @ phi - problem.required_wrench
    closest = cp.Problem(cp.Minimize(cp.norm(miss, 2)), cvxpy_limit_constraints(phi, problem))
    closest.solve(solver=cp.CLARABEL, **REFERENCE_SETTINGS)
    return float(closest.value)


def cvxpy_cheapest_at(problem: AllocationProblem, wrench: Array, band: float) -> Array:
    """The cheapest φ within the limits with |Bφ − wrench| ≤ band componentwise, in cvxpy."""
    phi = cp.Variable(6 * problem.n_arms)
    constraints = cvxpy_limit_constraints(phi, problem)
    constraints.append(cp.abs(problem.grasp @ phi - wrench) <= band)
    cheapest = cp.Problem(cp.Minimize(_cost(phi, problem)), constraints)
    cheapest.solve(solver=cp.CLARABEL, **REFERENCE_SETTINGS)
    return np.asarray(phi.value, dtype=float)


def closest_wrench_gap(problem: AllocationProblem, phi: Array, radius: float) -> float:
    """First-order optimality gap of φ for min ½‖Bφ − h‖² over the limits, in cvxpy.

    With u = h − Bφ, φ is a minimiser iff uᵀB(φ' − φ) ≤ 0 for every feasible φ'. Returns
    max uᵀB(φ' − φ) / (‖u‖ · radius) over feasible φ' with ‖φ' − φ‖∞ ≤ radius (a neighbourhood
    suffices: the problem is convex), so 0 at the optimum and a small fraction if w = Bφ slid
    along the boundary of the achievable set.
    """
    remainder = problem.required_wrench - problem.grasp @ phi
    other = cp.Variable(6 * problem.n_arms)
    constraints = cvxpy_limit_constraints(other, problem)
    constraints.append(cp.abs(other - phi) <= radius)
    direction = problem.grasp.T @ remainder
    gap = cp.Problem(cp.Maximize(direction @ (other - phi)), constraints)
    gap.solve(solver=cp.CLARABEL, **REFERENCE_SETTINGS)
    return float(gap.value) / (float(np.linalg.norm(remainder)) * radius)


def arm_slacks(limits: ArmLimits, wrench: Array) -> dict[str, float]:
    """Slack of every named limit of one arm at its wrench (task axes) [N, N m], from the fields.

    Names as allocsvc reports them (``force_max.x`` …, ``friction_cone``, ``friction_pyramid``,
    ``normal_min``, ``torsion`` …); the pyramid's slack is measured against its edge rays.
    """
    f, t = wrench[:3], wrench[3:]
    out: dict[str, float] = {}
    rotation = limits.rotation_frame_to_task
    for quantity, value, low, high in (
        ("force", rotation.T @ f, limits.force_min, limits.force_max),
        ("torque", rotation.T @ t, limits.torque_min, limits.torque_max),
    ):
        for k, axis in enumerate("xyz"):
            if high is not None and np.isfinite(high[k]):
                out[f"{quantity}_max.{axis}"] = float(high[k] - value[k])
            if low is not None and np.isfinite(low[k]):
                out[f"{quantity}_min.{axis}"] = float(value[k] - low[k])
    if limits.force_norm_max is not None:
        out["force_norm_max"] = limits.force_norm_max - float(np.linalg.norm(f))
    if limits.torque_norm_max is not None:
        out["torque_norm_max"] = limits.torque_norm_max - float(np.linalg.norm(t))
    friction = limits.friction
    if friction is not None:
        grapple = limits.rotation_grapple_to_task
        fg, tg = grapple.T @ f, grapple.T @ t
        out["normal_min"] = float(fg[2] - friction.normal_min)
        if friction.normal_max is not None:
            out["normal_max"] = float(friction.normal_max - fg[2])
        if friction.model == "cone":
            out["friction_cone"] = float(friction.mu * fg[2] - np.linalg.norm(fg[:2]))
        else:
            # Distance to the nearest face of the polygon spanned by the edge rays at height f_n.
            rays = _pyramid_rays(friction) * fg[2]
            k = len(rays)
            slacks = []
            for j in range(k):
                a, b = rays[j], rays[(j + 1) % k]
                edge = b - a
                inward = np.array([-edge[1], edge[0]]) / np.linalg.norm(edge)
                slacks.append(float(inward @ (fg[:2] - a)))
            out["friction_pyramid"] = min(slacks)
        if friction.torsion_mu is not None:
            out["torsion"] = float(friction.torsion_mu * fg[2] - abs(tg[2]))
    return out


def margins(problem: AllocationProblem, phi: Array) -> dict[str, float]:
    """The smallest slack of every limit kind at φ, computed directly from the fields [N, N m].

    Negative means violated. Independent of allocsvc's rows: rotations and norms applied here.
    """
    out: dict[str, float] = {}

    def put(name: str, value: float) -> None:
        out[name] = min(out.get(name, math.inf), value)

    for i, limits in enumerate(problem.limits or ()):
        if limits is None:
            continue
        f, t = phi[6 * i : 6 * i + 3], phi[6 * i + 3 : 6 * i + 6]
        rotation = limits.rotation_frame_to_task
        for name, value, low, high in (
            ("force", rotation.T @ f, limits.force_min, limits.force_max),
            ("torque", rotation.T @ t, limits.torque_min, limits.torque_max),
        ):
            if high is not None:
                put(f"{name}_max", float(np.min(high - value)))
            if low is not None:
                put(f"{name}_min", float(np.min(value - low)))
        if limits.force_norm_max is not None:
            put("force_norm_max", limits.force_norm_max - float(np.linalg.norm(f)))
        if limits.torque_norm_max is not None:
            put("torque_norm_max", limits.torque_norm_max - float(np.linalg.norm(t)))
        friction = limits.friction
        if friction is None:
            continue
        grapple = limits.rotation_grapple_to_task
        fg, tg = grapple.T @ f, grapple.T @ t
        put("normal_min", float(fg[2] - friction.normal_min))
        if friction.normal_max is not None:
            put("normal_max", float(friction.normal_max - fg[2]))
        # The true cone holds for the exact and the inscribed models.
        if friction.model != "pyramid_outer":
            put("friction_cone", float(friction.mu * fg[2] - np.linalg.norm(fg[:2])))
        else:
            put(
                "friction_outer",
                float(friction.mu * fg[2] / math.cos(math.pi / friction.facets))
                - float(np.linalg.norm(fg[:2])),
            )
        if friction.torsion_mu is not None:
            put("torsion", float(friction.torsion_mu * fg[2] - abs(tg[2])))
    return out
