"""Per-arm limits on the wrench an arm applies to the load: bounds, norms, friction.

Every limit constrains φ_i = [f_i; t_i], the wrench arm i applies TO THE LOAD at its grapple
origin, which allocsvc carries in task axes. A limit is stated in its own frame and rotated:

- component bounds in ``frame`` (grapple G_i, load L or task R): f^F = R_Fᵀ f, t^F = R_Fᵀ t;
- norm bounds are frame-free (‖f‖ ≤ F, ‖t‖ ≤ T);
- friction always in the grapple frame G_i: the contact normal is +z_G and the arm pushes INTO
  the load, so the normal force is f_n = z_Gᵀ f > 0 (f is the force on the load), the tangential
  force f_t = (x_Gᵀ f, y_Gᵀ f), and the torsional moment τ_n = z_Gᵀ t.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ...errors import InvalidRequest
from .effort import EffortLimits, frozen_copy

Array = NDArray[np.float64]

BoundFrame = Literal["grapple", "task", "load"]
FrictionModel = Literal["cone", "pyramid", "pyramid_outer", "surface"]

BOUND_FIELDS = ("force_min", "force_max", "torque_min", "torque_max")
"""The component bounds of a limits object, in the order of the rows they give."""

AXES = ("x", "y", "z")
"""Component suffixes of the bound names (``force_max.x`` …), along the bound frame's axes."""


@dataclass(frozen=True)
class FrictionLimits:
    """A unilateral frictional contact at the grapple origin, in grapple axes.

    Attributes
    ----------
    mu
        Coulomb coefficient μ ≥ 0 [-]: ‖f_t‖ ≤ μ·f_n.
    normal_min
        Lower bound on the normal force f_n = z_Gᵀ f [N], ≥ 0 (0: the arm may not pull).
    normal_max
        Upper bound on f_n [N], or None.
    model
        ``cone`` — the exact second-order cone; ``pyramid`` — the inscribed polyhedral pyramid
        with `facets` faces (it lies inside the cone, so the true cone always holds);
        ``pyramid_outer`` — the circumscribed pyramid (contains the cone; may exceed it by a
        factor 1/cos(π/facets));
        ``surface`` — a rectangular pad (`half_length` × `half_width`) pressed onto the load: the
        contact wrench cone of four corner point contacts with pyramid friction
        (`allocsvc.allocation.limits.surface`), which also bounds the torque.
    facets
        Number of faces of a pyramid (≥ 3); ignored by the cone.
    torsion_mu
        Torsional friction γ ≥ 0 [m]: |τ_n| ≤ γ·f_n; None for no torsional limit.
    half_length, half_width
        The pad's half extents along x_G and y_G [m] (model ``surface`` only).
    """

    mu: float
    normal_min: float = 0.0
    normal_max: float | None = None
    model: FrictionModel = "cone"
    facets: int = 4
    torsion_mu: float | None = None
    half_length: float | None = None
    half_width: float | None = None

    def __post_init__(self) -> None:
        """Reject values no contact can have (paths relative to the friction object)."""
        check_friction(
            self.mu, self.normal_min, self.normal_max, self.model, self.facets, self.torsion_mu,
            self.half_length, self.half_width,
        )  # fmt: skip


MAX_FRICTION_FACETS = 256
"""Most faces a friction pyramid may have. Each face is a row of the arm's limits (built,
checked and handed to the solver per request), so an unbounded count lets one small request
occupy a worker for minutes and gigabytes; beyond this the pyramid differs from the cone by
less than 1 − cos(π/256) ≈ 8e-5 of the friction, and ``model: cone`` is the exact cone."""


def check_friction(
    mu: float,
    normal_min: float,
    normal_max: float | None,
    model: str,
    facets: float,
    torsion_mu: float | None,
    half_length: float | None,
    half_width: float | None,
) -> None:
    """Reject friction values no contact can have (`FrictionLimits`' fields), with paths
    relative to the friction object: the one check of the library's `FrictionLimits` and of the
    codec's limits decoder.

    Raises
    ------
    InvalidRequest
        The first value that breaks its rule, e.g. ``/normal_max`` below ``normal_min``.
    """
    if not (math.isfinite(mu) and mu >= 0.0):
        raise InvalidRequest("mu must be a finite number >= 0 [-]", "/mu")
    if not (math.isfinite(normal_min) and normal_min >= 0.0):
        raise InvalidRequest("normal_min must be a finite number >= 0 [N]", "/normal_min")
    if normal_max is not None:
        if not math.isfinite(normal_max):
            raise InvalidRequest("normal_max must be finite [N]", "/normal_max")
        if normal_max < normal_min:
            raise InvalidRequest(
                f"normal_max ({normal_max:g} N) is below normal_min ({normal_min:g} N)",
                "/normal_max",
            )
    if model not in ("cone", "pyramid", "pyramid_outer", "surface"):
        raise InvalidRequest("model must be cone, pyramid, pyramid_outer or surface", "/model")
    if model == "surface":
        for name, value in (("half_length", half_length), ("half_width", half_width)):
            if value is None or not (math.isfinite(value) and value >= 0.0):
                raise InvalidRequest(
                    f"a surface contact needs patch.{name}, a finite number >= 0 [m]",
                    f"/patch/{name}",
                )
    if int(facets) != facets or not 3 <= facets <= MAX_FRICTION_FACETS:
        raise InvalidRequest(
            f"facets must be an integer from 3 to {MAX_FRICTION_FACETS}", "/facets"
        )
    if torsion_mu is not None and not (math.isfinite(torsion_mu) and torsion_mu >= 0.0):
        raise InvalidRequest("torsion_mu must be a finite number >= 0 [m]", "/torsion_mu")


def _bound(values: ArrayLike | None, fill: float, name: str) -> list[float] | None:
    """A 3-component bound with ±inf for unbounded (null) components, or None when absent."""
    if values is None:
        return None
    items = values if isinstance(values, list) else np.asarray(values, dtype=object).reshape(-1)
    components = [fill if v is None else float(v) for v in items]
    if len(components) != 3:
        raise InvalidRequest(f"{name} must have 3 components", f"/{name}")
    for k, value in enumerate(components):
        if math.isnan(value) or value == -fill:
            raise InvalidRequest(
                f"{name} components must be finite numbers or null", f"/{name}/{k}"
            )
    return components


Bound = list[float] | None
"""A 3-component bound, ±inf where unbounded, or None when absent."""


def checked_bounds(
    force_min: ArrayLike | None,
    force_max: ArrayLike | None,
    torque_min: ArrayLike | None,
    torque_max: ArrayLike | None,
) -> tuple[Bound, Bound, Bound, Bound]:
    """The four component bounds with ±inf for null components, checked (no NaN, no bound on
    the wrong infinity, min ≤ max per component), paths relative to the limits object: the one
    check of the library's `ArmLimits` and of the codec's limits decoder.

    Raises
    ------
    InvalidRequest
        e.g. ``/force_max/2`` when force_max[2] < force_min[2].
    """
    bounds = (
        _bound(force_min, -math.inf, "force_min"),
        _bound(force_max, math.inf, "force_max"),
        _bound(torque_min, -math.inf, "torque_min"),
        _bound(torque_max, math.inf, "torque_max"),
    )
    for low, high, lower, upper in (
        (bounds[0], bounds[1], "force_min", "force_max"),
        (bounds[2], bounds[3], "torque_min", "torque_max"),
    ):
        if low is not None and high is not None:
            for k in range(3):
                if low[k] > high[k]:
                    raise InvalidRequest(
                        f"{upper}[{k}] ({high[k]:g}) is below {lower}[{k}] ({low[k]:g})",
                        f"/{upper}/{k}",
                    )
    return bounds


def check_norm_bound(name: str, value: float | None) -> None:
    """A norm bound (``force_norm_max``, ``torque_norm_max``) is None or finite and > 0."""
    if value is not None and not (math.isfinite(value) and value > 0.0):
        raise InvalidRequest(f"{name} must be a finite number > 0", f"/{name}")


_IDENTITY = frozen_copy(np.eye(3))


@dataclass(frozen=True)
class ArmLimits:
    """The limits of one arm, with the rotations that relate their frames to task axes.

    Attributes
    ----------
    rotation_grapple_to_task
        R_G, axes of the grapple frame in task axes (3 × 3): friction applies to R_Gᵀ f, R_Gᵀ t;
        default identity.
    frame
        The frame of the component bounds: ``grapple`` (default), ``task`` or ``load``.
    rotation_frame_to_task
        R_F, axes of the bound frame in task axes (3 × 3): bounds apply to R_Fᵀ f and R_Fᵀ t.
        Default (None): R_G for ``grapple``, identity for ``task``; required for ``load``.
    force_min, force_max
        Bounds on the force components along the bound frame's axes [N], shape (3,), −inf/+inf
        for an unbounded component; None when not given.
    torque_min, torque_max
        Bounds on the torque components about the grapple origin, bound-frame axes [N m].
    force_norm_max
        ‖f‖ ≤ force_norm_max [N], > 0; None for none.
    torque_norm_max
        ‖t‖ ≤ torque_norm_max [N m], > 0; None for none.
    friction
        The contact model, or None for a rigid grasp.
    effort
        The joint effort limits of the arm's robot (rows on φ_i), or None.

    The arrays are held as read-only float64 copies of what was given: the limits' fingerprint
    (the stream cache's key) is computed once, so they cannot change after it.

    Raises
    ------
    InvalidRequest
        For a bound whose minimum exceeds its maximum, a non-positive norm bound, or a bad
        friction value, with a JSON Pointer relative to the limits object.
    """

    rotation_grapple_to_task: Array = field(default_factory=lambda: np.eye(3))
    frame: BoundFrame = "grapple"
    rotation_frame_to_task: Array = None  # type: ignore[assignment]  # resolved in __post_init__
    force_min: Array | None = None
    force_max: Array | None = None
    torque_min: Array | None = None
    torque_max: Array | None = None
    force_norm_max: float | None = None
    torque_norm_max: float | None = None
    friction: FrictionLimits | None = None
    effort: EffortLimits | None = None

    def __post_init__(self) -> None:
        """Normalise the bounds (None components → ±inf) and check them."""
        set_ = object.__setattr__
        if self.frame not in ("grapple", "task", "load"):
            raise InvalidRequest("frame must be grapple, task or load", "/frame")
        # Copies, read-only: the fingerprint is computed once (the stream cache's key), so an
        # array edited in place later would leave the cache serving the old limits.
        grapple = frozen_copy(self.rotation_grapple_to_task)
        set_(self, "rotation_grapple_to_task", grapple)
        if self.rotation_frame_to_task is None:
            if self.frame == "load":
                raise InvalidRequest("bounds in the load frame need its rotation", "/frame")
            set_(self, "rotation_frame_to_task", grapple if self.frame == "grapple" else _IDENTITY)
        else:
            set_(self, "rotation_frame_to_task", frozen_copy(self.rotation_frame_to_task))
        bounds = checked_bounds(self.force_min, self.force_max, self.torque_min, self.torque_max)
        for name, bound in zip(BOUND_FIELDS, bounds, strict=True):
            set_(self, name, None if bound is None else frozen_copy(bound))
        check_norm_bound("force_norm_max", self.force_norm_max)
        check_norm_bound("torque_norm_max", self.torque_norm_max)

    @property
    def is_empty(self) -> bool:
        """True if no member constrains anything."""
        return (
            all(
                b is None or not np.any(np.isfinite(b))
                for b in (self.force_min, self.force_max, self.torque_min, self.torque_max)
            )
            and self.force_norm_max is None
            and self.torque_norm_max is None
            and self.friction is None
            and self.effort is None
        )

    @property
    def needs_cones(self) -> bool:
        """True if an exact formulation needs a second-order cone (norm bounds, exact cone)."""
        return (
            self.force_norm_max is not None
            or self.torque_norm_max is not None
            or (self.friction is not None and self.friction.model == "cone")
        )

    def fingerprint(self) -> bytes:
        """Bytes that identify these limits exactly (a cache key component); computed once."""
        cached: bytes | None = self.__dict__.get("_fingerprint")
        if cached is None:
            cached = self._compute_fingerprint()
            object.__setattr__(self, "_fingerprint", cached)
        return cached

    def _compute_fingerprint(self) -> bytes:
        parts: list[bytes] = [self.frame.encode()]
        parts.append(self.rotation_frame_to_task.tobytes())
        parts.append(self.rotation_grapple_to_task.tobytes())
        for bound in (self.force_min, self.force_max, self.torque_min, self.torque_max):
            parts.append(b"-" if bound is None else bound.tobytes())
        parts.append(repr((self.force_norm_max, self.torque_norm_max, self.friction)).encode())
        if self.effort is not None:
            parts.append(self.effort.fingerprint())
        return b"|".join(parts)
