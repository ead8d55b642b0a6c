"""D out of floating-point range: the core's refusal names the distribution as its quantity, so
the codec points it at the arms (their lever arms and costs), never at the load.

The oracle: C⁻¹ of a cost weight of 1e-320 is 1e320, beyond float64 (max ≈ 1.8e308), so D is
not finite while every input is; `OutOfRange.quantity` is the public field that says which
intermediate left the range.
"""

from __future__ import annotations

import numpy as np
import pytest

from allocsvc.codec.solve import locate_out_of_range
from allocsvc.core.distribution import distribution_blocks
from allocsvc.core.grasp import grasp_blocks
from allocsvc.errors import OutOfRange


def test_a_distribution_out_of_range_names_its_quantity_and_the_arms() -> None:
    blocks = grasp_blocks(np.array([[0.0, 1.0, 0.0], [0.0, -1.0, 0.0]]), np.zeros(3))
    costs = np.stack([np.eye(6), 1e-320 * np.eye(6)])
    assert np.all(np.isfinite(blocks)) and np.all(np.isfinite(costs))
    with np.errstate(all="ignore"), pytest.raises(OutOfRange) as raised:
        distribution_blocks(blocks, costs)
    error = raised.value
    assert (str(error), error.quantity, error.path) == (
        "the distribution D is not finite: the lever arms or the costs are out of "
        "floating-point range",
        "distribution",
        None,
    )
    for given_h in (False, True):  # D depends on the arms alone, however h is stated
        assert locate_out_of_range(error, given_h).path == "/arms"
        error.path = None
