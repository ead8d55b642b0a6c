"""The certificate's second chance: multipliers re-fitted on the rows active at x.

A program with an active inequality, an active upper and lower bound and an equality, whose
optimum and multipliers are known in closed form. Without multipliers the certificate cannot
pass; with re-fitted ones it must, and the re-fitted multipliers must be the known ones. An x
moved off the optimum must not be certified by any multipliers.
"""

from __future__ import annotations

import numpy as np

from allocsvc.solvers.certificate import certify, certify_with_refit, refit_duals
from allocsvc.solvers.quadratic_program import QuadraticProgram

TOLERANCE = 1e-9

# min ½‖x‖² + qᵀx  s.t.  x0 ≤ 0.5 (G), x2 = 0.25 (A), x1 ≤ 0.6 (ub), x3 ≥ −0.3 (lb).
# Unconstrained the optimum would be −q = (2, 1, 0, −1): the inequality and both bounds bind.
PROGRAM = QuadraticProgram(
    P=np.eye(4),
    q=np.array([-2.0, -1.0, 0.0, 1.0]),
    A=np.array([[0.0, 0.0, 1.0, 0.0]]),
    b=np.array([0.25]),
    G=np.array([[1.0, 0.0, 0.0, 0.0]]),
    h=np.array([0.5]),
    lb=np.array([-np.inf, -np.inf, -np.inf, -0.3]),
    ub=np.array([np.inf, 0.6, np.inf, np.inf]),
)
OPTIMUM = np.array([0.5, 0.6, 0.25, -0.3])
# Stationarity P x + q + Aᵀ y + Gᵀ z + z_bounds = 0, component by component:
INEQUALITY = 1.5  # 0.5 − 2 + z = 0
BOUNDS = np.array([0.0, 0.4, 0.0, -0.7])  # 0.6 − 1 + 0.4 = 0 (upper); −0.3 + 1 − 0.7 = 0 (lower)
EQUALITY = -0.25  # 0.25 + y = 0


def test_without_multipliers_there_is_no_certificate() -> None:
    certificate = certify(PROGRAM, OPTIMUM, None, TOLERANCE)
    assert not certificate.ok
    measures = (certificate.primal_infeasibility, certificate.stationarity, certificate.gap)
    assert all(np.isnan(measure) for measure in measures), certificate
    assert "primal nan, stationarity nan, gap nan" in certificate.describe()


def test_refitted_multipliers_are_the_known_ones_and_certify_the_optimum() -> None:
    duals = refit_duals(PROGRAM, OPTIMUM, TOLERANCE)
    assert duals is not None and duals.inequality is not None and duals.bounds is not None
    assert duals.equality is not None
    np.testing.assert_allclose(duals.inequality, [INEQUALITY], atol=1e-9)
    np.testing.assert_allclose(duals.bounds, BOUNDS, atol=1e-9)
    np.testing.assert_allclose(duals.equality, [EQUALITY], atol=1e-9)
    assert certify(PROGRAM, OPTIMUM, duals, TOLERANCE).ok
    assert certify_with_refit(PROGRAM, OPTIMUM, None, TOLERANCE).ok


def test_a_point_off_the_optimum_is_not_certified() -> None:
    for moved in (
        OPTIMUM + np.array([-0.1, 0.0, 0.0, 0.0]),  # the inequality no longer active
        OPTIMUM + np.array([0.0, -0.05, 0.0, 0.0]),  # the upper bound no longer active
        OPTIMUM + np.array([0.0, 0.0, 0.0, 0.2]),  # the lower bound no longer active
    ):
        assert not certify_with_refit(PROGRAM, moved, None, TOLERANCE).ok


def test_with_nothing_active_and_no_equality_zero_multipliers_certify_an_interior_optimum() -> None:
    """An interior optimum (P x + q = 0, the one row slack) without backend multipliers: the
    refit gives zeros, which certify it; an interior point that is not the optimum stays
    uncertified."""
    free = QuadraticProgram(P=np.eye(2), q=np.array([1.0, -1.0]), G=np.array([[1.0, 1.0]]),
                            h=np.array([5.0]), ub=np.array([np.inf, 4.0]))  # fmt: skip
    optimum = np.array([-1.0, 1.0])
    duals = refit_duals(free, optimum, TOLERANCE)
    assert duals is not None and duals.inequality is not None and duals.bounds is not None
    assert duals.equality is None
    np.testing.assert_array_equal(duals.inequality, [0.0])
    np.testing.assert_array_equal(duals.bounds, [0.0, 0.0])
    assert not certify(free, optimum, None, TOLERANCE).ok
    assert certify_with_refit(free, optimum, None, TOLERANCE).ok
    assert not certify_with_refit(free, optimum + np.array([0.01, 0.0]), None, TOLERANCE).ok


def test_refitting_two_equalities_of_either_sign_and_an_inactive_row() -> None:
    """Two equalities whose multipliers have opposite signs, one active and one inactive
    inequality: each multiplier lands on its own row, with its sign; the inactive row gets 0."""
    program = QuadraticProgram(
        P=np.eye(3),
        q=np.array([-2.0, 0.0, 0.0]),
        A=np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]),
        b=np.array([0.5, -0.75]),
        G=np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0]]),
        h=np.array([1.0, 10.0]),
    )
    optimum = np.array([1.0, 0.5, -0.75])  # x0 = 1 on its face (unconstrained: 2)
    duals = refit_duals(program, optimum, TOLERANCE)
    assert duals is not None and duals.equality is not None and duals.inequality is not None
    np.testing.assert_allclose(duals.equality, [-0.5, 0.75], atol=1e-9)  # x_k + y_k = 0
    np.testing.assert_allclose(duals.inequality, [1.0, 0.0], atol=1e-9)  # 1 − 2 + z = 0
    assert certify_with_refit(program, optimum, None, TOLERANCE).ok
