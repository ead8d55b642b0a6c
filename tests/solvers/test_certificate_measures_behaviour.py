"""The certificate's three measures against their definitions, computed here by hand.

`solvers.certificate.certify` measures, at a point x with the backend's multipliers:

- primal infeasibility: the largest violation of A x = b, G x ≤ h and the cones, over
  max(1, max|x|);
- stationarity: max|P x + q + Aᵀ y + Gᵀ z − Σ (a u₀ + Mᵀ u₁)| over max(1, max|P x|, max|q|),
  with the backend's y when it meets the tolerance, else the least-squares y;
- gap: |zᵀ(h − G x) + Σ uᵀ(aᵀx + d, M x + c)| over max(1, |½ xᵀP x + qᵀx|);

and reports NaN for all three when anything it measured is not finite. Each case below is
small enough to write the numbers down.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from allocsvc.solvers.certificate import certify
from allocsvc.solvers.quadratic_program import QuadraticProgram, SecondOrderCone
from allocsvc.solvers.solution import Certificate, Duals

TOLERANCE = 1e-6

# min x₁² + 2 x₂² − 2 x₁ − 8 x₂  s.t.  x₁ + x₂ = 1,  x₁ ≥ 0.2 (as −x₁ ≤ −0.2).
# At x = (0.2, 0.8): P x + q = (−1.6, −4.8), so y = 4.8 and z = 3.2 make it stationary, the
# inequality is active (no gap) and A x = b: an exact KKT point.
EQUALITY_PROGRAM = QuadraticProgram(
    P=np.diag([2.0, 4.0]),
    q=np.array([-2.0, -8.0]),
    A=np.array([[1.0, 1.0]]),
    b=np.array([1.0]),
    G=np.array([[-1.0, 0.0]]),
    h=np.array([-0.2]),
)
KKT_POINT = np.array([0.2, 0.8])
GRADIENT_SCALE = 8.0  # max(1, max|P x| = 3.2, max|q| = 8)


@pytest.mark.parametrize("offset", [1e-9, -3e-8])
def test_a_backend_s_multipliers_that_fit_are_the_ones_measured(offset: float) -> None:
    """y off by `offset` still meets the tolerance, so it is used as given (a re-fit would
    give stationarity ≈ 1e-16): stationarity = |offset| / 8 exactly as defined."""
    duals = Duals(equality=np.array([4.8 + offset]), inequality=np.array([3.2]))
    certificate = certify(EQUALITY_PROGRAM, KKT_POINT, duals, TOLERANCE)
    assert certificate.stationarity == pytest.approx(abs(offset) / GRADIENT_SCALE, rel=1e-6)
    assert certificate.primal_infeasibility == pytest.approx(0.0, abs=1e-16)
    assert certificate.gap == pytest.approx(0.0, abs=1e-16)
    assert certificate.ok


def test_multipliers_exactly_at_the_tolerance_are_used() -> None:
    """All dyadic, so nothing rounds: x = (1/4, 3/4) gives P x + q = (−3/2, −5), made stationary
    by y = 5, z = 7/2; y = 5 + 2⁻²⁰ leaves exactly 2⁻²⁰ against 8 · 2⁻²³ = 2⁻²⁰ allowed: the
    backend's y counts (at the tolerance is within it), stationarity 2⁻²³."""
    program = QuadraticProgram(
        P=EQUALITY_PROGRAM.P,
        q=EQUALITY_PROGRAM.q,
        A=EQUALITY_PROGRAM.A,
        b=EQUALITY_PROGRAM.b,
        G=EQUALITY_PROGRAM.G,
        h=np.array([-0.25]),
    )
    duals = Duals(equality=np.array([5.0 + 2.0**-20]), inequality=np.array([3.5]))
    certificate = certify(program, np.array([0.25, 0.75]), duals, 2.0**-23)
    assert certificate.stationarity == 2.0**-23
    assert certificate.ok


def test_multipliers_that_miss_are_replaced_by_the_least_squares_ones() -> None:
    """y = 5 leaves (0.2, 0.2) of stationarity, beyond the tolerance: the re-fitted y (4.8)
    removes it."""
    duals = Duals(equality=np.array([5.0]), inequality=np.array([3.2]))
    certificate = certify(EQUALITY_PROGRAM, KKT_POINT, duals, TOLERANCE)
    assert certificate.stationarity == pytest.approx(0.0, abs=1e-15)
    assert certificate.ok


def test_the_gap_adds_the_cones_complementarity_to_the_rows() -> None:
    """min ½‖x‖² − x₁ at x = (1, 0) (P x + q = 0, f = −½), x₂ ≤ 1 with z = 1 (slack 1) and the
    cone ‖x‖ ≤ 2 with u = (1, 0.5) (t = 2, v = (1, 0)): gap = 1·1 + (1·2 + 0.5·1) = 3.5;
    stationarity |Gᵀz − (a u₀ + Mᵀu₁)| = |(0, 1) − (0.5, 0)| = 1; nothing violated."""
    program = QuadraticProgram(
        P=np.eye(2),
        q=np.array([-1.0, 0.0]),
        G=np.array([[0.0, 1.0]]),
        h=np.array([1.0]),
        cones=(SecondOrderCone(np.eye(2), np.zeros(2), np.zeros(2), 2.0),),
    )
    duals = Duals(inequality=np.array([1.0]), cones=(np.array([1.0, 0.5, 0.0]),))
    certificate = certify(program, np.array([1.0, 0.0]), duals, TOLERANCE)
    assert certificate.gap == pytest.approx(3.5, rel=1e-15)
    assert certificate.stationarity == pytest.approx(1.0, rel=1e-15)
    assert certificate.primal_infeasibility == 0.0
    assert not certificate.ok


def assert_not_measurable(certificate: Certificate) -> None:
    measures = (certificate.primal_infeasibility, certificate.stationarity, certificate.gap)
    assert all(math.isnan(m) for m in measures), measures
    assert not certificate.ok


def test_a_point_with_a_nan_is_not_measured() -> None:
    duals = Duals(equality=np.array([4.8]), inequality=np.array([3.2]))
    assert_not_measurable(certify(EQUALITY_PROGRAM, np.array([math.nan, 0.8]), duals, TOLERANCE))


def test_a_gap_that_overflows_is_not_measured() -> None:
    """z = 1e308 on a row with slack 1e10: every other measure is finite, the gap is not."""
    program = QuadraticProgram(
        P=np.eye(2), q=np.zeros(2), G=np.array([[1.0, 0.0]]), h=np.array([1e10])
    )
    duals = Duals(inequality=np.array([1e308]))
    assert_not_measurable(certify(program, np.zeros(2), duals, TOLERANCE))
