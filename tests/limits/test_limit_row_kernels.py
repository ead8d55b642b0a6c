"""The compiled limit-row kernels (`allocsvc.kernels.limit_rows`) and the one-pass decoder.

The row builder and the standing check give the same bits compiled and interpreted; the
codec's one-pass decoder (`decode_limit_constraints`, JSON straight into rows) gives exactly
the rows, labels and cones of `limit_constraints` on the library's `ArmLimits` of the same
request; the standing check's verdict, scale and active limits are those of the rule written
out here with numpy (s = max(max|h|, max|φ|), a violation above 1e-10 s breaks, a slack within
1e-6 s is active).
"""

from __future__ import annotations

import numpy as np
import pytest

from allocsvc.allocation.limits import limit_constraints
from allocsvc.allocation.limits.verification import fast_path
from allocsvc.codec.limits import decode_arm_limits, decode_limit_constraints
from allocsvc.kernels import limit_rows, request_rows
from allocsvc.kernels.batched import HAVE_NUMBA
from allocsvc.tolerances import ACTIVE_TOLERANCE, FAST_PATH_TOLERANCE

from .test_limit_rows import _every_kind, _rotation


def _kernel_rows(grapples: np.ndarray, load: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A request kernel's arm rows and summary row holding these rotations (row-major)."""
    arm_out = np.zeros((grapples.shape[0], request_rows.ARM_OUT_FIELDS))
    start = request_rows.ARM_OUT_GRAPPLE_ROTATION
    arm_out[:, start : start + 9] = grapples
    summary = np.zeros(request_rows.OUT_FIELDS)
    summary[request_rows.OUT_LOAD_ROTATION : request_rows.OUT_LOAD_ROTATION + 9] = load
    return arm_out, summary


def _request_limits(rng: np.random.Generator) -> list[dict | None]:  # type: ignore[type-arg]
    """Seven arms' ``limits`` objects of every kind, in the three bound frames."""
    return [
        {
            "frame": "load",
            "force_max": [50.0, None, 80.0],
            "force_min": [-50.0, -60.0, None],
            "torque_max": [5.0, 5.0, 5.0],
            "friction": {
                "mu": 0.6,
                "normal_min": 1.0,
                "normal_max": 200.0,
                "model": "pyramid",
                "facets": 6,
                "torsion_mu": 0.02,
            },
        },
        {"force_norm_max": 90.0, "torque_norm_max": 8.0, "friction": {"mu": 0.4}},
        {
            "frame": "task",
            "torque_min": [-4.0, None, -3.0],
            "friction": {
                "mu": 0.5,
                "model": "surface",
                "patch": {"half_length": 0.05, "half_width": 0.03},
            },
        },
        None,
        {
            "force_max": [float(v) for v in rng.uniform(10, 90, 3)],
            "torque_min": [-1.0, -2.0, -3.0],
            "friction": {"mu": 0.3, "model": "pyramid_outer", "facets": 5},
        },
        {"frame": "load", "force_max": [10.0, None, 30.0], "torque_min": [-1.0, -2.0, -3.0]},
        {"force_min": [-5.0, -6.0, -7.0]},
    ]


@pytest.mark.parametrize("seed", range(4))
def test_the_one_pass_decoder_gives_the_rows_of_the_library_limits(seed: int) -> None:
    rng = np.random.default_rng(seed)
    limits = _request_limits(rng)
    grapples = np.stack([_rotation(rng).reshape(-1) for _ in limits])
    load = _rotation(rng).reshape(-1)
    decoded = decode_limit_constraints(
        [{"limits": lim} for lim in limits], *_kernel_rows(grapples, load)
    )
    library = limit_constraints(
        [
            decode_arm_limits(lim, grapples[i].reshape(3, 3), load.reshape(3, 3), "/x")
            for i, lim in enumerate(limits)
        ]
    )
    for field in ("arm_rows", "row_arm", "g", "cone_matrices", "cone_parts", "cone_sizes",
                  "cone_directions", "cone_bounds", "cone_arm"):  # fmt: skip
        np.testing.assert_array_equal(getattr(decoded, field), getattr(library, field), field)
    assert decoded.linear_labels == library.linear_labels
    assert decoded.cone_labels == library.cone_labels
    # arm 0: 7 bounds, normal_min/max, 6 facets, 2 torsion; arm 1: normal_min (a cone);
    # arm 2: 2 bounds, normal_min, 16 pad rows; arm 4: 6 bounds, normal_min, 5 facets; arms
    # 5 and 6 (bounds only, the decoder's shortcut): 5 and 3 bounds.
    assert decoded.arm_rows.shape[0] == (7 + 2 + 6 + 2) + 1 + (2 + 1 + 16) + (6 + 1 + 5) + 5 + 3
    assert decoded.cone_labels == (
        (1, "friction_cone"),
        (1, "force_norm_max"),
        (1, "torque_norm_max"),
    )


def test_the_one_pass_decoder_names_the_bad_value() -> None:
    identity = np.eye(3).reshape(-1)
    arms = [
        {"limits": {"force_max": [1.0, 2.0, 3.0]}},
        {"limits": {"force_min": [0, 0, 5], "force_max": [9, 9, 4]}},
    ]
    with pytest.raises(
        Exception, match=r"force_max\[2\] \(4\) is below force_min\[2\] \(5\)"
    ) as info:
        decode_limit_constraints(arms, np.stack([identity, identity]), identity)
    assert info.value.path == "/arms/1/limits/force_max/2"  # type: ignore[attr-defined]


def _kernel_arguments(constraints, phi: np.ndarray, h: np.ndarray) -> tuple:  # type: ignore[no-untyped-def, type-arg]
    size = constraints.arm_rows.shape[0] + constraints.cone_bounds.shape[0]
    return (
        constraints.arm_rows, constraints.g, constraints.row_arm, constraints.cone_matrices,
        constraints.cone_parts, constraints.cone_directions, constraints.cone_bounds,
        constraints.cone_arm, phi, h, FAST_PATH_TOLERANCE, ACTIVE_TOLERANCE, np.empty(size),
        np.empty(size, dtype=np.int64),
    )  # fmt: skip


@pytest.mark.skipif(not HAVE_NUMBA, reason="numba is not installed")
def test_compiled_and_interpreted_limit_kernels_give_the_same_bits(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    limit_rows.install()
    rng = np.random.default_rng(3)
    limits = _every_kind(rng)
    compiled = limit_constraints(limits)
    monkeypatch.setattr(limit_rows._kernels, "compiled", {})
    interpreted = limit_constraints(limits)
    monkeypatch.undo()
    for field in ("arm_rows", "row_arm", "g", "cone_matrices", "cone_directions", "cone_bounds"):
        assert getattr(compiled, field).tobytes() == getattr(interpreted, field).tobytes(), field
    assert compiled.linear_labels == interpreted.linear_labels
    standing = limit_rows.kernel("limit_standing", compiled=True)
    assert standing is not limit_rows.kernel("limit_standing", compiled=False)
    for _ in range(20):
        phi = rng.normal(size=24) * 10.0 ** rng.uniform(-3, 3)
        h = rng.normal(size=6) * 10.0 ** rng.uniform(-3, 3)
        results = []
        for function in (standing, limit_rows.kernel("limit_standing", compiled=False)):
            arguments = _kernel_arguments(compiled, phi, h)
            unit, count = function(*arguments)
            results.append(
                (unit, count, arguments[-2].tobytes(), arguments[-1][: max(count, 0)].tolist())
            )
        assert results[0] == results[1]


@pytest.mark.parametrize("seed", range(6))
def test_the_standing_check_is_the_fast_path_rule(seed: int) -> None:
    rng = np.random.default_rng(seed)
    constraints = limit_constraints(_every_kind(rng))
    h = rng.normal(size=6) * 30.0
    # A φ inside every limit: the slack kernel's own φ = 0 plus a squeeze, scaled until it holds.
    phi = np.zeros(24)
    phi[2::6] = 5.0  # push along every grapple-ish z a little: some limits hold, some may not
    for scale in (1.0, 1e-3, 0.0):
        candidate = phi * scale
        slacks = constraints.all_slacks(candidate)
        s = max(float(np.abs(h).max()), float(np.abs(candidate).max())) or 1.0
        breaks = bool(np.isnan(slacks).any()) or max(0.0, -float(slacks.min())) > 1e-10 * s
        standing = fast_path(constraints, candidate, h)
        assert (standing is None) == breaks
        if standing is not None:
            np.testing.assert_array_equal(standing.slacks, slacks)
            assert standing.active == constraints.active_of(slacks, 1e-6 * s)
