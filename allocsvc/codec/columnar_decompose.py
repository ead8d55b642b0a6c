"""Columnar ``decompose`` batches: measured wrenches of K problems split at once (physical split).

Arrays (``schemas/columnar.md``): ``grapple_positions`` (K, n, 3) and ``com`` (K, 3) in task
coordinates [m], optional ``cost_diagonal`` (K, n, 6) in task axes, ``measured`` (K, n, 6) and
optional ``nominal`` (K, n, 6) in solve's convention (arm on load, grapple origin, task axes)
[N, N m]. The answer: ``coactive`` and ``counteractive`` (K, n, 6) and ``net_wrench`` (K, 6) =
B·φ at the CoM. The split is the physical (C-orthogonal) one, the default of a JSON decompose:
φ⁻ = (I − D·B)(φ − φ_nom), in null B. B comes from the core's grasp blocks (eq. 9–11), D·y from
the batched kernel (eq. 24b: D·y is the optimal distribution of the net wrench y).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .npz import ColumnarError, check_names

DECOMPOSE_INPUTS: tuple[str, ...] = (
    "grapple_positions",
    "com",
    "cost_diagonal",
    "measured",
    "nominal",
)
DECOMPOSE_REQUIRED: tuple[str, ...] = ("grapple_positions", "com", "measured")
DECOMPOSE_OUTPUTS: tuple[str, ...] = ("coactive", "counteractive", "net_wrench")
DECOMPOSE_ENTRIES_PER_ARM = 21
"""Numbers per arm of a decompose request: position 3, costs 6, measured 6, nominal 6."""


def check_decompose_names(arrays: dict[str, Any]) -> None:
    """Refuse an unknown or a missing array of a columnar decompose request (named)."""
    check_names(arrays, DECOMPOSE_INPUTS, DECOMPOSE_REQUIRED)


def decompose_columnar(arrays: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The physical split of every problem's measured wrenches (`DECOMPOSE_OUTPUTS`); the
    caller applies the problem and arm caps first (`allocsvc.codec.columnar.check_caps`).

    Raises
    ------
    ColumnarError
        For a bad array (named: name, dtype, shape, a non-finite value, a cost not > 0).
    """
    from ..core.grasp import grasp_blocks
    from ..kernels.batched import check_batch, solve_batch

    check_decompose_names(arrays)
    for name, array in arrays.items():
        if not (np.issubdtype(array.dtype, np.floating) or np.issubdtype(array.dtype, np.integer)):
            raise ColumnarError(f"{name} must hold real numbers, not {array.dtype}", name)
    positions = arrays["grapple_positions"]
    k = positions.shape[0] if positions.ndim else 0
    try:
        pos, com, _, cost = check_batch(
            positions, arrays["com"], np.zeros((k, 6)), arrays.get("cost_diagonal")
        )
    except ValueError as exc:
        message = str(exc)
        blamed = next((n for n in DECOMPOSE_INPUTS if message.startswith(n)), None)
        raise ColumnarError(message, blamed) from None
    n = pos.shape[1]
    wrenches = {}
    for name in ("measured", "nominal"):
        if name in arrays:
            array = np.ascontiguousarray(arrays[name], dtype=np.float64)
            if array.shape != (k, n, 6):
                raise ColumnarError(
                    f"{name} must have shape (K, n, 6) = ({k}, {n}, 6), not {array.shape}", name
                )
            wrenches[name] = array
    for name, array in (("grapple_positions", pos), ("com", com), *wrenches.items()):
        bad = np.flatnonzero(~np.isfinite(array.reshape(k, -1)).all(axis=1))
        if bad.size:
            raise ColumnarError(f"problem {int(bad[0])}: {name} is not finite", name)
    measured = wrenches["measured"]
    blocks = grasp_blocks(pos.reshape(-1, 3), np.repeat(com, n, axis=0)).reshape(k, n, 6, 6)

    def net(phi: np.ndarray) -> np.ndarray:
        """B·φ per problem (K, 6) at the CoM, task axes."""
        return np.einsum("kiab,kib->ka", blocks, phi)

    deviation = measured - wrenches["nominal"] if "nominal" in wrenches else measured
    with np.errstate(all="ignore"):
        projected, _ = solve_batch(pos, com, net(deviation), cost)  # D·B·(φ − φ_nom)
        counteractive = deviation - projected
        coactive = measured - counteractive
        net_wrench = net(measured)
    bad = np.flatnonzero(~np.isfinite(coactive.reshape(k, -1)).all(axis=1))
    if bad.size:
        raise ColumnarError(
            f"problem {int(bad[0])}: the wrenches overflow the floating-point range", "measured"
        )
    return {"coactive": coactive, "counteractive": counteractive, "net_wrench": net_wrench}
