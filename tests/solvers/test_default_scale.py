"""The variable scale a program gets when its caller has no better hint, from its own data.

Each case is worked by hand: the largest right-hand side over its row's power-of-two scale
(equalities, inequalities), the largest finite bound, max|q| / max|P|, then the power of two
nearest to the largest candidate (in log scale).
"""

from __future__ import annotations

import numpy as np
import pytest

from allocsvc.solvers.quadratic_program import QuadraticProgram, SecondOrderCone
from allocsvc.solvers.scaling import default_variable_scale

ZERO_P, ZERO_Q = np.zeros((2, 2)), np.zeros(2)


def cone(offset: list[float], bound: float) -> SecondOrderCone:
    """‖4·x + c‖ ≤ d: a cone whose rows scale by r = 4."""
    return SecondOrderCone(4.0 * np.eye(2), np.array(offset), np.zeros(2), bound)


@pytest.mark.parametrize(
    ("program", "expected"),
    [
        # 40 / 4 = 10 → 8 (a product instead of the quotient would give 160 → 128).
        (QuadraticProgram(ZERO_P, ZERO_Q, A=np.array([[4.0, 0.0]]), b=np.array([40.0])), 8.0),
        # 48 / 2 = 24 → 32 (unscaled rows: 48 → 64).
        (QuadraticProgram(ZERO_P, ZERO_Q, G=np.array([[2.0, 1.0]]), h=np.array([-48.0])), 32.0),
        # A row-less G adds nothing.
        (QuadraticProgram(ZERO_P, ZERO_Q, G=np.zeros((0, 2)), h=np.zeros(0)), 1.0),
        # The largest finite bound, 5 → 4.
        (QuadraticProgram(ZERO_P, ZERO_Q, lb=np.array([-np.inf, -5.0]),
                          ub=np.array([np.inf, 3.0])), 4.0),
        # max|q| / max|P| = 40 / 4 = 10 → 8.
        (QuadraticProgram(np.diag([2.0, 4.0]), np.array([-40.0, 0.0])), 8.0),
        # Nothing sets a size: 1.
        (QuadraticProgram(ZERO_P, ZERO_Q), 1.0),
        # A row-less A adds nothing (its empty b has no largest entry to take).
        (QuadraticProgram(ZERO_P, ZERO_Q, A=np.zeros((0, 2)), b=np.zeros(0)), 1.0),
        # max|q| / max|P| with max|P| < 1: 4 / 0.5 = 8 → 8.
        (QuadraticProgram(np.diag([0.5, 0.25]), np.array([-4.0, 0.0])), 8.0),
        # A candidate under 1 is a size too: 0.4 / 4 = 0.1 → 0.125.
        (QuadraticProgram(np.diag([4.0, 2.0]), np.array([0.4, 0.0])), 0.125),
        # A cone: max(max|c|, |d|) / r = 12 / 4 = 3 → 4 (times r instead: 48 → 64).
        (QuadraticProgram(ZERO_P, ZERO_Q, cones=(cone([12.0, -1.0], 3.0),)), 4.0),
        # A small cone: 0.2 / 4 = 0.05 → 0.0625 (nothing floors the offset at 1).
        (QuadraticProgram(ZERO_P, ZERO_Q, cones=(cone([0.1, 0.0], -0.2),)), 0.0625),
        # An infinite right-hand side (a row that binds nothing) is no size: 40 / 4 = 10 → 8.
        (QuadraticProgram(ZERO_P, ZERO_Q, A=np.array([[4.0, 0.0]]), b=np.array([40.0]),
                          G=np.array([[1.0, 0.0]]), h=np.array([np.inf])), 8.0),
        # The largest candidate wins: 24 (G) over 10 (A).
        (QuadraticProgram(ZERO_P, ZERO_Q, A=np.array([[4.0, 0.0]]), b=np.array([40.0]),
                          G=np.array([[2.0, 1.0]]), h=np.array([48.0])), 32.0),
    ],
)  # fmt: skip
def test_default_variable_scale(program: QuadraticProgram, expected: float) -> None:
    assert default_variable_scale(program) == expected
