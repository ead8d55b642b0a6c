"""``decompose`` requests: split measured wrenches into co-active and counter-active parts."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..core.distribution import distribution_blocks
from ..core.split import euclidean_split, physical_split
from ..errors import InvalidRequest, OutOfRange
from .envelope import check_envelope, envelope
from .geometry import decode_geometry, decode_wrench, encode_wrench
from .schemas import validator

_validate_decompose = validator("decompose.request.schema.json")


def _stack_by_name(items: list[dict[str, Any]], names: tuple[str, ...], path: str) -> np.ndarray:
    """φ (6n,) in the order of `names` from a list of ``{name, force, torque}``."""
    by_name: dict[str, np.ndarray] = {}
    for index, item in enumerate(items):
        name = item["name"]
        if name not in names:
            raise InvalidRequest(
                f"arm {name!r} is not among the request's arms", f"{path}/{index}/name"
            )
        if name in by_name:
            raise InvalidRequest(f"arm {name!r} appears twice", f"{path}/{index}/name")
        by_name[name] = decode_wrench(item, f"{path}/{index}")
    missing = [name for name in names if name not in by_name]
    if missing:
        raise InvalidRequest(f"no wrench given for arm(s) {', '.join(missing)}", path)
    return np.concatenate([by_name[name] for name in names])


def handle_decompose(request: Any) -> dict[str, Any]:
    """Decode, split, encode one decompose request."""
    check_envelope(request)
    _validate_decompose(request)
    geometry = decode_geometry(request, need_dynamics=False)
    names = geometry.arm_names
    measured = _stack_by_name(request["measured"], names, "/measured")
    nominal = None
    if request.get("nominal") is not None:
        nominal = _stack_by_name(request["nominal"], names, "/nominal")
    grasp = np.concatenate(list(geometry.grasp_blocks), axis=1)
    try:
        blocks = distribution_blocks(geometry.grasp_blocks, geometry.cost_blocks)
    except OutOfRange as error:  # D depends on the arms only: their lever arms and costs
        raise error.at("/arms") from None
    distribution = blocks.reshape(-1, 6)
    split_name = request.get("split", "physical")
    splitter = physical_split if split_name == "physical" else euclidean_split
    with np.errstate(all="ignore"):
        split = splitter(measured, grasp, distribution, nominal)
        scale = float(np.max(np.abs(split.counteractive), initial=0.0))
        norm = scale * float(np.linalg.norm(split.counteractive / scale)) if scale > 0 else 0.0
    if not (
        np.all(np.isfinite(split.coactive)) and np.all(np.isfinite(split.net)) and np.isfinite(norm)
    ):
        raise InvalidRequest("the wrenches overflow the floating-point range", "/measured")
    reply = envelope(request)
    reply["split"] = split_name
    reply["arms"] = [
        {
            "name": name,
            "coactive": encode_wrench(split.coactive[6 * i : 6 * i + 6]),
            "counteractive": encode_wrench(split.counteractive[6 * i : 6 * i + 6]),
        }
        for i, name in enumerate(names)
    ]
    reply["net_wrench"] = encode_wrench(split.net)
    reply["counteractive_norm"] = norm
    reply["warnings"] = []
    return reply
