"""`certificate.project_onto_cone`: the Euclidean projection onto ‖v‖ ≤ t, checked by Moreau's
decomposition (u = p + q with p in the cone, q in its polar −cone, pᵀq = 0), and a point of
the cone returned as it is, bit for bit, on the boundary too."""

from __future__ import annotations

import numpy as np
import pytest

from allocsvc.solvers.certificate import project_onto_cone


@pytest.mark.parametrize(
    "point",
    [(25.0, 7.0, 24.0), (5.0, 3.0, 4.0), (2.0, 0.5, -1.0), (0.0, 0.0, 0.0)],
    ids=["on the boundary, where t * (v / t) rounds 7 up", "on the boundary", "inside", "the apex"],
)
def test_a_point_of_the_cone_is_its_own_projection(point: tuple[float, ...]) -> None:
    u = np.array(point)
    assert np.linalg.norm(u[1:]) <= u[0]
    np.testing.assert_array_equal(project_onto_cone(u), u)


@pytest.mark.parametrize("seed", range(5))
def test_a_point_outside_splits_by_moreau(seed: int) -> None:
    rng = np.random.default_rng(seed)
    for _ in range(20):
        u = rng.normal(size=4) * 3.0
        p = project_onto_cone(u)
        q = u - p
        assert np.linalg.norm(p[1:]) <= p[0] + 1e-12  # p in the cone
        assert np.linalg.norm(q[1:]) <= -q[0] + 1e-12  # q in the polar cone
        assert abs(p @ q) <= 1e-12 * (1.0 + u @ u)


def test_a_point_of_the_polar_cone_projects_to_the_apex() -> None:
    np.testing.assert_array_equal(project_onto_cone(np.array([-5.0, 3.0, 4.0])), np.zeros(3))
