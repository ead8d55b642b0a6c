"""The surface contact's wrench cone against independent formulations of the same set.

- Four point contacts at the patch corners with pyramid friction (the set's definition):
  every corner force on an edge of its pyramid gives a wrench that satisfies the rows, and on
  seeded random patches a wrench satisfies the rows exactly when a linear program finds corner
  forces that produce it (points farther than 1e-7 from the boundary, relative).
- crocoddyl's ``WrenchCone`` (where the package installs): the same 16 rows, up to order and
  scale.
- An allocation with surface contacts equals a cvxpy model whose variables are the corner
  forces (φ_i is their resultant at the grapple origin): φ within 1e-6 relative.
"""

from __future__ import annotations

from typing import Any

import cvxpy as cp
import numpy as np
import pinocchio as pin
import pytest
from scipy.optimize import linprog

from allocsvc.allocation.limits.surface import surface_rows
from allocsvc.codec.operations import OperationContext, solve_operation
from tests.oracle import oracle_problem

SEEDS = range(12)
MEMBERSHIP_MARGIN = 1e-7


def _corners(half_length: float, half_width: float) -> np.ndarray:
    return np.array([[sx * half_length, sy * half_width, 0.0] for sx in (1, -1) for sy in (1, -1)])


def _edges(mu: float) -> np.ndarray:
    """The 4 edges of the friction pyramid |f_x| ≤ μ f_z, |f_y| ≤ μ f_z (unit f_z)."""
    return np.array([[sx * mu, sy * mu, 1.0] for sx in (1, -1) for sy in (1, -1)])


def _generators(mu: float, half_length: float, half_width: float) -> np.ndarray:
    """Every corner × edge wrench [f; p × f] at the patch centre (6 × 16)."""
    columns = []
    for corner in _corners(half_length, half_width):
        for edge in _edges(mu):
            columns.append(np.concatenate([edge, np.cross(corner, edge)]))
    return np.array(columns).T


def _patch(rng: np.random.Generator) -> tuple[float, float, float]:
    return (
        float(rng.uniform(0.1, 1.2)),
        float(rng.uniform(0.01, 0.2)),
        float(rng.uniform(0.01, 0.2)),
    )


@pytest.mark.parametrize("seed", SEEDS)
def test_corner_forces_satisfy_the_rows(seed: int) -> None:
    mu, half_length, half_width = _patch(np.random.default_rng(seed))
    rows = surface_rows(mu, half_length, half_width)
    generators = _generators(mu, half_length, half_width)
    assert np.max(rows @ generators) <= 1e-12
    # Every row is a facet: tight at generators spanning a 5-dimensional face.
    for row in rows:
        tight = generators[:, np.abs(row @ generators) <= 1e-12]
        assert np.linalg.matrix_rank(tight) == 5


@pytest.mark.parametrize("seed", SEEDS)
def test_the_rows_hold_exactly_where_corner_forces_exist(seed: int) -> None:
    rng = np.random.default_rng(seed)
    mu, half_length, half_width = _patch(rng)
    rows = surface_rows(mu, half_length, half_width)
    generators = _generators(mu, half_length, half_width)
    inside = outside = 0
    for _ in range(120):
        wrench = np.array(
            [
                rng.uniform(-1.2, 1.2) * mu,
                rng.uniform(-1.2, 1.2) * mu,
                1.0,
                rng.uniform(-1.2, 1.2) * half_width,
                rng.uniform(-1.2, 1.2) * half_length,
                rng.uniform(-1.2, 1.2) * mu * (half_length + half_width),
            ]
        ) * rng.uniform(0.5, 50.0)
        margin = float(np.max(rows @ wrench)) / np.linalg.norm(wrench)
        if abs(margin) <= MEMBERSHIP_MARGIN:
            continue
        # Nonnegative weights on the generators that sum to the wrench: the corner forces.
        program = linprog(
            np.zeros(generators.shape[1]),
            A_eq=generators,
            b_eq=wrench,
            bounds=(0, None),
            method="highs",
        )
        assert program.status in (0, 2)
        assert (program.status == 0) == (margin < 0), (wrench, margin)
        inside += margin < 0
        outside += margin > 0
    assert inside >= 10 and outside >= 10


@pytest.mark.parametrize("seed", SEEDS[:4])
def test_the_rows_are_crocoddyls_wrench_cone(seed: int) -> None:
    crocoddyl = pytest.importorskip("crocoddyl")
    mu, half_length, half_width = _patch(np.random.default_rng(seed))
    cone = crocoddyl.WrenchCone(
        np.eye(3), mu, np.array([2 * half_length, 2 * half_width]), 4, False
    )
    rows_and_bounds = zip(np.asarray(cone.A), np.asarray(cone.ub), strict=True)
    theirs = [row for row, upper in rows_and_bounds if upper == 0.0]
    ours = surface_rows(mu, half_length, half_width)

    def unit(rows: Any) -> set[tuple[float, ...]]:
        return {tuple(np.round(np.asarray(r) / np.linalg.norm(r), 9)) for r in rows}

    assert unit(ours) <= unit(theirs)
    assert len(unit(theirs) - unit(ours)) <= 1  # crocoddyl's may add f_z >= 0 in this form


def _pose(quaternion: np.ndarray, position: list[float]) -> dict[str, Any]:
    return {"position": position, "orientation": (quaternion / np.linalg.norm(quaternion)).tolist()}


def _surface_request(rng: np.random.Generator) -> dict[str, Any]:
    """Two pads press a box from its ±y faces (normals into the box), a random load state."""
    arms = []
    for name, side in (("left", 1.0), ("right", -1.0)):
        # z_G into the box: the +y face's pad has z_G = -y_L (rotation about x by +90°).
        quaternion = np.array([side * np.sin(np.pi / 4), 0.0, 0.0, np.cos(np.pi / 4)])
        mu, half_length, half_width = _patch(rng)
        arms.append(
            {
                "name": name,
                "grapple": _pose(quaternion, [0.0, 0.2 * side, 0.0]),
                "cost": {"diagonal": rng.uniform(0.5, 2.0, 6).tolist()},
                "limits": {
                    "friction": {
                        "mu": mu + 0.4,
                        "model": "surface",
                        "patch": {"half_length": half_length, "half_width": half_width},
                        "normal_min": 5.0,
                    }
                },
            }
        )
    return {
        "load": {
            "mass": float(rng.uniform(1, 5)),
            "inertia": [[0.1, 0, 0], [0, 0.1, 0], [0, 0, 0.1]],
            "com": rng.uniform(-0.05, 0.05, 3).tolist(),
            "acceleration": {"linear": rng.normal(size=3).tolist(), "angular": [0, 0, 0]},
        },
        "arms": arms,
    }


@pytest.mark.parametrize("seed", range(5))
def test_surface_allocation_equals_a_corner_force_model(seed: int) -> None:
    rng = np.random.default_rng(seed + 50)
    request = _surface_request(rng)
    reply = solve_operation(request, OperationContext())
    problem = oracle_problem(request)
    corner_forces = [cp.Variable((4, 3)) for _ in request["arms"]]
    constraints = []
    phis = []
    load_rotation = np.eye(3)
    for arm, forces in zip(request["arms"], corner_forces, strict=True):
        friction = arm["limits"]["friction"]
        patch = friction["patch"]
        x, y, z, w = arm["grapple"]["orientation"]
        rotation = load_rotation @ pin.Quaternion(w, x, y, z).normalized().matrix()
        corners = _corners(patch["half_length"], patch["half_width"])
        mu = friction["mu"]
        constraints += [
            forces[:, 2] >= 0,
            cp.abs(forces[:, 0]) <= mu * forces[:, 2],
            cp.abs(forces[:, 1]) <= mu * forces[:, 2],
            cp.sum(forces[:, 2]) >= friction["normal_min"],
        ]
        force = cp.sum(forces, axis=0)
        torque = sum(np.cross(corners[k], np.eye(3)).T @ forces[k] for k in range(4))
        # Grapple axes → task axes.
        phis.append(cp.hstack([rotation @ force, rotation @ torque]))
    phi = cp.hstack(phis)
    model = cp.Problem(
        cp.Minimize(cp.quad_form(phi, cp.psd_wrap(problem.cost))),
        [*constraints, problem.grasp @ phi == problem.required_wrench],
    )
    model.solve(solver=cp.CLARABEL, tol_gap_abs=1e-10, tol_gap_rel=1e-10, tol_feas=1e-10)
    assert model.status == cp.OPTIMAL
    assert reply["status"] == "optimal"
    ours = np.array([[*a["force"], *a["torque"]] for a in reply["arms"]]).reshape(-1)
    scale = max(1.0, float(np.abs(ours).max()))
    assert np.abs(ours - np.asarray(phi.value)).max() <= 1e-6 * scale
    names = {name for active in reply["active_limits"] for name in active["limits"]}
    assert names & {"surface_friction", "surface_cop", "surface_yaw", "normal_min"}


@pytest.mark.parametrize(
    ("friction", "path"),
    [
        ({"mu": 0.5, "model": "surface"}, "/arms/0/limits/friction/patch"),
        (
            {"mu": 0.5, "model": "surface", "patch": {"half_length": 0.1}},
            "/arms/0/limits/friction/patch",
        ),
        (
            {"mu": 0.5, "model": "surface", "patch": {"half_length": -0.1, "half_width": 0.1}},
            "/arms/0/limits/friction/patch/half_length",
        ),
    ],
)
def test_a_surface_without_a_valid_patch_is_refused(friction: dict[str, Any], path: str) -> None:
    from allocsvc.errors import InvalidRequest

    request = {
        "required_wrench": {"force": [0, 0, 10]},
        "load": {},
        "arms": [{"name": "pad", "grapple": {}, "limits": {"friction": friction}}],
    }
    with pytest.raises(InvalidRequest) as caught:
        solve_operation(request, OperationContext())
    assert caught.value.path is not None and caught.value.path.startswith(path)
