"""Size caps of a request, in a module of its own so the CLI can show them without loading the
solvers (``allocsvc --help`` stays fast)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Caps:
    """Size caps; beyond them a request is refused with ``too_large``."""

    max_payload_bytes: int = 16 * 1024 * 1024
    max_arms: int = 256
    max_batch: int = 100_000
    max_depth: int = 32
    max_columnar_problems: int = 1_000_000
    """Most problems in one columnar (``.npz``) payload: it counts problems, not bytes (10⁶
    problems with 2 arms are 216 MB in, 104 MB out)."""
