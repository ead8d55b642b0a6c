"""The one-call cross-check refuses positions and sizes that do not fit the packed requests.

`daqp_native.solve_and_cross_check` lays its workspace out by the variables it is told and
reads each position's arms by `arm_start`, with no bounds checks: a size that is not six per
arm of its request, or a position past the last request, would write past the workspace rather
than give a wrong number. `solve_requests_cross_checked` checks both before the call (needs no
compiled kernel: the check runs first).
"""

from __future__ import annotations

import numpy as np
import pytest

from allocsvc.solvers.solve import solve_requests_cross_checked

STARTS = np.array([0, 2, 5], dtype=np.int64)
"""Two packed requests: 2 arms, then 3."""


@pytest.mark.parametrize(
    ("positions", "variables"),
    [
        ([0], [18]),  # three arms' variables for a two-arm request
        ([1], [12]),  # two arms' for a three-arm request
        ([2], [6]),  # a position past the last request
        ([-1], [18]),  # a negative position
        ([0, 1], [12]),  # a size missing
    ],
)
def test_sizes_or_positions_that_do_not_fit_are_refused_before_the_call(
    positions: list[int], variables: list[int]
) -> None:
    loads, arms = np.full((2, 1), np.nan), np.full((5, 1), np.nan)  # never read
    with pytest.raises(ValueError, match="do not fit arm_start"):
        solve_requests_cross_checked(loads, arms, STARTS, positions, variables, "daqp")
