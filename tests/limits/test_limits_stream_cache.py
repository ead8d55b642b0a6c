"""The stream cache: keyed on geometry, costs and limits; bounded; thread-safe; same answers."""

from __future__ import annotations

import threading
from dataclasses import replace

import numpy as np

from allocsvc.allocation.limits import StreamCache, allocate_with_limits
from allocsvc.allocation.limits.stream_cache import cache_key
from allocsvc.core.problem import AllocationProblem

from .problems import CONE_KINDS, random_limited_problem


def test_a_new_h_hits_new_geometry_misses() -> None:
    rng = np.random.default_rng(1)
    problem, _ = random_limited_problem(rng, 3, "cone")
    cache = StreamCache(capacity=8)
    allocate_with_limits(problem, cache=cache)
    for scale in (0.5, 0.8, 1.2):
        allocate_with_limits(
            replace(problem, required_wrench=problem.required_wrench * scale), cache=cache
        )
    assert (cache.hits, cache.misses) == (3, 1)
    # The commanded squeeze is per request too: no new entry.
    squeeze = rng.normal(size=18)
    allocate_with_limits(replace(problem, internal_wrench=squeeze), cache=cache)
    assert (cache.hits, cache.misses, len(cache)) == (4, 1, 1)
    moved = replace(problem, cost_blocks=problem.cost_blocks * 2.0)
    allocate_with_limits(moved, cache=cache)
    assert (cache.misses, len(cache)) == (2, 2)
    assert cache_key(moved) != cache_key(problem)


def test_the_cache_is_bounded_least_recently_used_first() -> None:
    rng = np.random.default_rng(2)
    problems = [random_limited_problem(rng, 2, "pyramid")[0] for _ in range(5)]
    cache = StreamCache(capacity=3)
    for problem in problems:
        allocate_with_limits(problem, cache=cache)
    assert len(cache) == 3
    allocate_with_limits(problems[-1], cache=cache)  # most recent: still there
    assert cache.hits == 1
    allocate_with_limits(problems[0], cache=cache)  # evicted long ago
    assert cache.misses == 6


def test_disabled_cache_prepares_every_time() -> None:
    rng = np.random.default_rng(3)
    problem, _ = random_limited_problem(rng, 2, "cone")
    cache = StreamCache(capacity=0)
    for _ in range(3):
        allocate_with_limits(problem, cache=cache)
    assert (cache.hits, cache.misses, len(cache)) == (0, 3, 0)


def _worker(
    problem: AllocationProblem,
    factors: np.ndarray,
    expected: dict[float, np.ndarray | None],
    cache: StreamCache,
    tolerance: float,
    errors: list[str],
) -> None:
    for f in factors:
        answer = allocate_with_limits(
            replace(problem, required_wrench=problem.required_wrench * f), cache=cache
        ).wrenches
        reference = expected[float(f)]
        assert answer is not None and reference is not None
        miss = float(np.max(np.abs(answer - reference)))
        if miss > tolerance * np.max(np.abs(reference)):
            errors.append(f"f={f}: {miss}")


def test_threads_sharing_one_entry_get_the_uncached_answers() -> None:
    """8 threads × 25 requests on one geometry with different h: every answer equals the one a
    cold cache gives (sessions are never used by two threads at once)."""
    rng = np.random.default_rng(4)
    for kind in ("cone", "pyramid"):
        problem, _ = random_limited_problem(rng, 4, kind)
        factors = rng.uniform(0.7, 1.3, size=(8, 25))
        expected = {
            float(f): allocate_with_limits(
                replace(problem, required_wrench=problem.required_wrench * f),
                cache=StreamCache(capacity=0),
            ).wrenches
            for f in factors.reshape(-1)
        }
        shared = StreamCache(capacity=4)
        errors: list[str] = []
        tolerance = 1e-6 if kind in CONE_KINDS else 1e-9
        threads = [
            threading.Thread(
                target=_worker, args=(problem, row, expected, shared, tolerance, errors)
            )
            for row in factors
        ]
        for thread in threads:
            thread.start()
        for thread in threads:
            thread.join()
        assert not errors, (kind, errors[:3])
        assert shared.misses <= 8 and shared.hits >= 200 - 8
