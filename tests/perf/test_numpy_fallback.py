"""Without numba (ALLOCSVC_NO_NUMBA=1) every entry point still works and agrees to 1e-12."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap


def test_fallback_agrees_with_the_kernel_in_a_fresh_process() -> None:
    script = textwrap.dedent(
        """
        import numpy as np
        from allocsvc.kernels import batched
        from allocsvc.kernels import fast
        assert not batched.HAVE_NUMBA
        rng = np.random.default_rng(7)
        pos = rng.normal(size=(300, 3, 3)); com = rng.normal(size=(300, 3)) * 0.1
        h = rng.normal(size=(300, 6)); cost = rng.uniform(0.5, 2.0, size=(300, 3, 6))
        w, r = batched.solve_batch(pos, com, h, cost, chunk=100)
        np.save(__import__("sys").argv[1], w)
        one = fast.solve_one(pos[0], com[0], h[0], cost[0])
        assert np.max(np.abs(one - w[0])) <= 1e-12 * np.max(np.abs(w[0]))
        cached = fast.CachedDistribution(pos[0], com[0], cost[0])
        assert np.max(np.abs(cached.solve(h[0]) - w[0])) <= 1e-12 * np.max(np.abs(w[0]))
        """
    )
    import tempfile

    import numpy as np

    from allocsvc.kernels import batched

    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "w.npy")
        env = dict(os.environ, ALLOCSVC_NO_NUMBA="1")
        subprocess.run([sys.executable, "-c", script, path], check=True, env=env, timeout=120)
        fallback = np.load(path)
    rng = np.random.default_rng(7)
    pos = rng.normal(size=(300, 3, 3))
    com = rng.normal(size=(300, 3)) * 0.1
    h = rng.normal(size=(300, 6))
    cost = rng.uniform(0.5, 2.0, size=(300, 3, 6))
    kernel, _ = batched.solve_batch(pos, com, h, cost)
    scale = np.max(np.abs(kernel), axis=(1, 2))
    assert np.max(np.max(np.abs(kernel - fallback), axis=(1, 2)) / scale) <= 1e-12
