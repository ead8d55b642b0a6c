"""Each limit's packed rows against its definition from the fields, at general rotations.

`limit_constraints` packs every arm's limits into rows and cones in one kernel call
(`allocsvc.kernels.limit_rows`). Here, for grapples and bound frames turned at random (so that
no axis coincides with a task axis and no component of the contact normal repeats another),
the smallest slack of each named limit of each arm equals the slack written from the fields
(`problems.arm_slacks`: bounds along the bound frame's axes, the inscribed and the circumscribed
pyramid against their edge rays, torsion, the exact cone, the norms), and each effort row's
slack equals (limit ∓ τ₀ ∓ A φ)/‖A_j‖ of its own arm's joint. Also the scale the tolerances are
relative to, s = max(max|h|, max|φ|), 1 when both are zero.
"""

from __future__ import annotations

import math
from collections import defaultdict

import numpy as np
import pytest

from allocsvc.allocation.limits import ArmLimits, FrictionLimits, limit_constraints
from allocsvc.allocation.limits.effort import EffortLimits
from allocsvc.allocation.limits.verification import scale_of

from .problems import arm_slacks
from .test_limit_rows import _rotation

AGREEMENT = 1e-12
"""Slacks agree to this · max(1, max|φ|) (different operation orders)."""


def _effort(rng: np.random.Generator, names: tuple[str, ...]) -> EffortLimits:
    return EffortLimits(
        bias=rng.normal(size=3),
        matrix=rng.normal(size=(3, 6)),
        limit=np.array([20.0, np.inf, 15.0]),
        joint_names=names,
    )


def _arms(rng: np.random.Generator) -> list[ArmLimits]:
    """Four arms: an inscribed pyramid with torsion and grapple-frame boxes; a circumscribed
    pyramid with load-frame boxes; an exact cone with both norms and effort rows; task-frame
    boxes with effort rows of another robot."""
    grapple = [_rotation(rng) for _ in range(4)]
    return [
        ArmLimits(
            rotation_grapple_to_task=grapple[0],
            force_max=np.array([60.0, 70.0, np.inf]),
            torque_min=np.array([-5.0, -np.inf, -6.0]),
            friction=FrictionLimits(
                mu=0.6,
                normal_min=2.0,
                normal_max=150.0,
                model="pyramid",
                facets=5,
                torsion_mu=0.03,
            ),
        ),
        ArmLimits(
            rotation_grapple_to_task=grapple[1],
            frame="load",
            rotation_frame_to_task=_rotation(rng),
            force_min=np.array([-40.0, -np.inf, -30.0]),
            torque_max=np.array([4.0, 5.0, 6.0]),
            friction=FrictionLimits(mu=0.5, model="pyramid_outer", facets=4),
        ),
        ArmLimits(
            rotation_grapple_to_task=grapple[2],
            force_norm_max=90.0,
            torque_norm_max=8.0,
            friction=FrictionLimits(mu=0.4, torsion_mu=0.02),
            effort=_effort(rng, ("a1", "a2", "a3")),
        ),
        ArmLimits(
            rotation_grapple_to_task=grapple[3],
            frame="task",
            force_max=np.array([50.0, 50.0, 50.0]),
            torque_min=np.array([-3.0, -3.0, -3.0]),
            effort=_effort(rng, ("b1", "b2", "b3")),
        ),
    ]


def _effort_slacks(effort: EffortLimits, wrench: np.ndarray) -> dict[str, float]:
    out = {}
    torques = effort.bias + effort.matrix @ wrench
    for j, name in enumerate(effort.joint_names):
        norm = float(np.linalg.norm(effort.matrix[j]))
        if math.isfinite(effort.limit[j]):
            out[f"effort:{name}:max"] = float(effort.limit[j] - torques[j]) / norm
            out[f"effort:{name}:min"] = float(effort.limit[j] + torques[j]) / norm
    return out


def _pushing(rng: np.random.Generator, arms: list[ArmLimits]) -> np.ndarray:
    """Wrenches that push into each contact (f_n = 5 … 100 N; the pyramid's slack from its edge
    rays is its face distance only there), with tangential forces inside and outside μ f_n."""
    phi = []
    for limits in arms:
        in_grapple = np.array([*rng.normal(size=2) * 30.0, rng.uniform(5.0, 100.0)])
        phi += [*(limits.rotation_grapple_to_task @ in_grapple), *rng.normal(size=3) * 5.0]
    return np.array(phi)


@pytest.mark.parametrize("seed", range(4))
def test_every_named_limit_s_slack_is_its_definition_at_general_rotations(seed: int) -> None:
    rng = np.random.default_rng(100 + seed)
    arms = _arms(rng)
    constraints = limit_constraints(arms)
    for _ in range(4):
        phi = _pushing(rng, arms)
        packed = constraints.all_slacks(phi)
        smallest: dict[tuple[int, str], float] = defaultdict(lambda: math.inf)
        labels = constraints.linear_labels + constraints.cone_labels
        for (arm, name), slack in zip(labels, packed, strict=True):
            smallest[arm, name] = min(smallest[arm, name], float(slack))
        expected: dict[tuple[int, str], float] = {}
        for i, limits in enumerate(arms):
            wrench = phi[6 * i : 6 * i + 6]
            expected |= {(i, name): value for name, value in arm_slacks(limits, wrench).items()}
            if limits.effort is not None:
                slacks = _effort_slacks(limits.effort, wrench).items()
                expected |= {(i, name): value for name, value in slacks}
        assert set(smallest) == set(expected)
        scale = max(1.0, float(np.abs(phi).max()))
        for key, value in expected.items():
            assert smallest[key] == pytest.approx(value, abs=AGREEMENT * scale), key


@pytest.mark.parametrize(
    ("h", "phi", "expected"),
    [
        ([5.0, -7.0, 0.0, 0.0, 0.0, 0.0], [1.0, -2.0], 7.0),  # h sets it
        ([1.0, 0.0, 0.0, 0.0, 0.0, 0.0], [-3.0], 3.0),  # one φ entry sets it
        ([1.0, 0.0, 0.0, 0.0, 0.0, 0.0], None, 1.0),
        ([0.5, 0.0, 0.0, 0.0, 0.0, 0.0], None, 0.5),  # below 1: no floor
        ([0.0] * 6, [0.0, 0.0], 1.0),  # nothing sets a unit
        ([0.0] * 6, None, 1.0),
        ([math.nan, 0.0, 0.0, 0.0, 0.0, 0.0], [2.0], 1.0),  # a NaN h: the unit scale
    ],
)
def test_the_scale_is_the_largest_magnitude_of_h_and_phi(
    h: list[float], phi: list[float] | None, expected: float
) -> None:
    assert scale_of(np.array(h), None if phi is None else np.array(phi)) == expected
