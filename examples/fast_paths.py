"""The in-process fast paths: one problem, a control loop with a fixed grasp, a columnar batch.

Two arms hold a box 0.3 m either side of its CoM; the right arm's costs are twice the left's,
so it takes the smaller share. Run: ``python examples/fast_paths.py``.
"""

import numpy as np

from allocsvc.kernels.batched import solve_batch
from allocsvc.kernels.fast import CachedDistribution, solve_one

grapples = np.array([[0.0, 0.3, 0.0], [0.0, -0.3, 0.0]])  # r_i, task frame [m]
com = np.zeros(3)  # r_c, task frame [m]
h = np.array([0.0, 0.0, 117.72, 0.0, 0.0, 0.0])  # lift 12 kg against gravity [N, N m]
cost = np.array([[1.0] * 6, [2.0] * 6])  # diag(C_i), task axes

phi = solve_one(grapples, com, h, cost)  # (n, 6): [force; torque] per arm
print("one problem, arm forces z [N]:", np.round(phi[:, 2], 3))

loop = CachedDistribution(grapples, com, cost)  # D computed once (eq. 19b)
for step in range(2):  # a control loop: same grasp, new h every tick
    phi = loop.solve(h * (1.0 + 0.1 * step))
    print(f"tick {step}, arm forces z [N]:", np.round(phi[:, 2], 3))

k = 100_000  # K problems at once, columnar (docs/design.md §4)
wrenches, residual = solve_batch(
    np.broadcast_to(grapples, (k, 2, 3)),
    np.zeros((k, 3)),
    np.tile(h, (k, 1)),
    np.broadcast_to(cost, (k, 2, 6)),
)
print("batch:", wrenches.shape, "max residual below 1e-12:", bool(residual.max() < 1e-12))
