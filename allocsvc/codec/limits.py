"""An arm's ``limits`` object → `ArmLimits`, with JSON Pointers to bad values.

The schema checks shapes and signs; this checks what a schema cannot (min ≤ max per component,
normal_max ≥ normal_min, finiteness) and attaches the frames: bounds in ``frame`` (grapple by
default, or task, or load) and friction always in the grapple frame, whose rotations the caller
passes in.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..allocation.limits.arm_limits import ArmLimits, FrictionLimits
from ..errors import AllocError, InvalidRequest

Array = NDArray[np.float64]

BOUND_FIELDS = ("force_min", "force_max", "torque_min", "torque_max")


def _number(value: Any, path: str, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InvalidRequest(f"{what} must be a number", path)
    try:
        number = float(value)
    except OverflowError:  # an integer beyond float64 (a library caller's)
        number = math.inf
    if not math.isfinite(number):
        raise InvalidRequest(f"{what} must be finite", path)
    return number


def _bound(values: Any, path: str, name: str) -> list[float | None]:
    """A 3-component bound; null components are unbounded."""
    if not isinstance(values, list) or len(values) != 3:
        raise InvalidRequest(f"{name} must be an array of 3 numbers (or nulls)", path)
    if all(v is None or (type(v) is float and math.isfinite(v)) for v in values):
        return values  # the usual JSON bound: no per-component messages to prepare
    return [
        None if v is None else _number(v, f"{path}/{k}", f"{name}[{k}]")
        for k, v in enumerate(values)
    ]


def _friction(obj: dict[str, Any], path: str) -> FrictionLimits:
    if not isinstance(obj, dict):
        raise InvalidRequest("friction must be an object", path)
    if "mu" not in obj:
        raise InvalidRequest("missing required field(s): mu", path + "/mu")
    normal_max = obj.get("normal_max")
    torsion_mu = obj.get("torsion_mu")
    facets = obj.get("facets", 4)
    patch = obj.get("patch") or {}
    if obj.get("model") == "surface" and not patch:
        raise InvalidRequest("a surface contact needs a patch", path + "/patch")
    if isinstance(facets, bool) or not isinstance(facets, int):
        if not (isinstance(facets, float) and facets.is_integer()):
            raise InvalidRequest("facets must be an integer >= 3", path + "/facets")
    try:
        return FrictionLimits(
            mu=_number(obj["mu"], path + "/mu", "mu"),
            normal_min=_number(obj.get("normal_min", 0.0), path + "/normal_min", "normal_min"),
            normal_max=None
            if normal_max is None
            else _number(normal_max, path + "/normal_max", "normal_max"),
            model=obj.get("model", "cone"),
            facets=int(facets),
            torsion_mu=None
            if torsion_mu is None
            else _number(torsion_mu, path + "/torsion_mu", "torsion_mu"),
            **{
                name: _number(patch[name], f"{path}/patch/{name}", name)
                for name in ("half_length", "half_width")
                if name in patch
            },
        )
    except AllocError as error:
        if error.path is not None and error.path.startswith(path):
            raise
        raise error.at(path) from None


def decode_arm_limits(
    limits: dict[str, Any] | None,
    rotation_grapple_to_task: Array,
    rotation_load_to_task: Array,
    path: str,
) -> ArmLimits | None:
    """The limits of arm `index`, or None when absent.

    Parameters
    ----------
    limits
        The arm's ``limits`` object (already schema-validated), or None.
    rotation_grapple_to_task
        R of the arm's grapple frame in the task frame (the grapple axes).
    rotation_load_to_task
        R_L, the load frame in the task frame (the load axes).
    path
        JSON Pointer of the limits object, e.g. ``/arms/0/limits``.

    Raises
    ------
    InvalidRequest
        With a JSON Pointer to the offending value, e.g. ``/arms/0/limits/force_max/2`` when
        force_max[2] < force_min[2], ``/arms/0/limits/friction/mu`` when μ < 0.
    """
    if limits is None:
        return None
    if not isinstance(limits, dict):
        raise InvalidRequest("limits must be an object", path)
    rotation_grapple = np.asarray(rotation_grapple_to_task, dtype=float)
    frame = limits.get("frame", "grapple")
    if frame == "grapple":
        rotation_frame = rotation_grapple
    elif frame == "load":
        rotation_frame = np.asarray(rotation_load_to_task, dtype=float)
    elif frame == "task":
        rotation_frame = np.eye(3)
    else:
        raise InvalidRequest("frame must be grapple, task or load", path + "/frame")
    bounds = {
        name: _bound(limits[name], f"{path}/{name}", name)
        for name in BOUND_FIELDS
        if limits.get(name) is not None
    }
    norms = {
        name: _number(limits[name], f"{path}/{name}", name)
        for name in ("force_norm_max", "torque_norm_max")
        if limits.get(name) is not None
    }
    friction = (
        None
        if limits.get("friction") is None
        else _friction(limits["friction"], path + "/friction")
    )
    try:
        arm_limits = ArmLimits(
            rotation_frame_to_task=rotation_frame,
            rotation_grapple_to_task=rotation_grapple,
            frame=frame,
            friction=friction,
            **bounds,  # type: ignore[arg-type]
            **norms,  # type: ignore[arg-type]
        )
    except AllocError as error:
        raise error.at(path) from None
    return arm_limits
