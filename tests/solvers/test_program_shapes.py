"""A program whose parts do not fit is refused when it is built, naming the part and the shapes.

Before, a library caller's b longer than A's rows reached the solvers, which cut it to A's rows
and solved another program without a word.
"""

from __future__ import annotations

import numpy as np
import pytest

from allocsvc.errors import InvalidRequest
from allocsvc.solvers import get_solver
from allocsvc.solvers.quadratic_program import QuadraticProgram, SecondOrderCone

P = np.diag([1.0, 2.0, 4.0])
Q = np.array([-1.0, 4.0, -12.0])
ROW = np.array([[1.0, 1.0, 0.0]])
ONE = np.array([1.0])
CONE = SecondOrderCone(np.eye(2, 3), np.zeros(2), np.array([0.0, 0.0, 1.0]), 0.0)


def refusal(**parts: object) -> str:
    """The message of the refusal of a program built from P, Q and `parts`."""
    arguments: dict[str, object] = {"P": P, "q": Q} | parts
    with pytest.raises(InvalidRequest) as info:
        QuadraticProgram(**arguments)  # type: ignore[arg-type]
    assert info.value.code == "invalid_request" and info.value.path is None
    return info.value.message


def test_a_b_longer_than_a_s_rows_is_refused_not_cut() -> None:
    assert refusal(A=ROW, b=np.array([0.5, 7.0])) == (
        "QuadraticProgram: A of shape (1, 3) and b of shape (2,) do not fit 3 variables "
        "(m × 3 and m)"
    )


@pytest.mark.parametrize(
    ("parts", "message"),
    [
        ({"P": np.ones((3, 2))}, "QuadraticProgram: P must be square, not of shape (3, 2)"),
        ({"P": np.ones(3)}, "QuadraticProgram: P must be square, not of shape (3,)"),
        (
            {"q": Q[:2]},
            "QuadraticProgram: q must have shape (3,) for P of shape (3, 3), not (2,)",
        ),
        (
            {"q": Q.reshape(3, 1)},
            "QuadraticProgram: q must have shape (3,) for P of shape (3, 3), not (3, 1)",
        ),
        (
            {"q": None},
            "QuadraticProgram: q must have shape (3,) for P of shape (3, 3), not ()",
        ),
        (
            {"lb": np.zeros(4)},
            "QuadraticProgram: lb must have shape (3,) for P of shape (3, 3), not (4,)",
        ),
        (
            {"ub": np.zeros(2)},
            "QuadraticProgram: ub must have shape (3,) for P of shape (3, 3), not (2,)",
        ),
        (
            {"A": np.ones((1, 2)), "b": ONE},
            "QuadraticProgram: A of shape (1, 2) and b of shape (1,) do not fit 3 variables "
            "(m × 3 and m)",
        ),
        (
            {"A": np.ones(3), "b": ONE},
            "QuadraticProgram: A of shape (3,) and b of shape (1,) do not fit 3 variables "
            "(m × 3 and m)",
        ),
        (
            {"G": ROW, "h": np.zeros(2)},
            "QuadraticProgram: G of shape (1, 3) and h of shape (2,) do not fit 3 variables "
            "(m × 3 and m)",
        ),
        ({"A": ROW}, "QuadraticProgram: A is given without b"),
        ({"b": ONE}, "QuadraticProgram: b is given without A"),
        ({"G": ROW}, "QuadraticProgram: G is given without h"),
        ({"h": ONE}, "QuadraticProgram: h is given without G"),
        (
            {"cones": (CONE, SecondOrderCone(np.eye(2), np.zeros(2), np.zeros(3), 0.0))},
            "QuadraticProgram: cone 1 needs a matrix of r × 3 and an offset of r, "
            "not (2, 2) and (2,)",
        ),
        (
            {"cones": (SecondOrderCone(np.eye(2, 3), np.zeros(3), np.zeros(3), 0.0),)},
            "QuadraticProgram: cone 0 needs a matrix of r × 3 and an offset of r, "
            "not (2, 3) and (3,)",
        ),
        (
            {"cones": (SecondOrderCone(np.eye(2, 3), np.zeros(2), np.zeros(2), 0.0),)},
            "QuadraticProgram: cone 0's direction must have shape (3,), not (2,)",
        ),
    ],
)
def test_each_part_that_does_not_fit_is_named_with_its_shape(
    parts: dict[str, object], message: str
) -> None:
    assert refusal(**parts) == message


def test_every_part_that_fits_is_accepted_and_solved() -> None:
    """min ½(x − c)ᵀP(x − c) with x₁ + x₂ = 1, x₃ ≤ 1, |x| ≤ 5 and ‖(x₁, x₂)‖ ≤ x₃ + 5
    (inactive): x₃ = 1, and x₁ − 1 = 2(x₂ + 2) with x₁ + x₂ = 1."""
    program = QuadraticProgram(
        P=P,
        q=Q,
        A=ROW,
        b=ONE,
        G=np.array([[0.0, 0.0, 1.0]]),
        h=ONE,
        lb=np.full(3, -5.0),
        ub=np.full(3, 5.0),
        cones=(SecondOrderCone(np.eye(2, 3), np.zeros(2), np.array([0.0, 0.0, 1.0]), 5.0),),
    )
    solution = get_solver("clarabel_socp").solve(program)
    assert solution.found
    np.testing.assert_allclose(solution.x, [7.0 / 3.0, -4.0 / 3.0, 1.0], rtol=0, atol=1e-6)
