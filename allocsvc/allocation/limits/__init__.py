"""Limits on the arms' wrenches and the constrained allocation that honours them.

Beyond the paper (docs/design.md §2 "Limits"): per-arm component bounds in a stated frame, force and
torque norm bounds, unilateral frictional contacts (exact cone or polyhedral pyramid) with
torsional friction. Modules, one concept each:

- `arm_limits`: the `ArmLimits` / `FrictionLimits` types and their frames.
- `constraints`: limits as labelled rows G·φ ≤ g and second-order cones on the stacked φ.
- `formulation`: the allocation QP/SOCP and its least-squares relatives.
- `verification`: the tolerances and the check every answer passes.
- `solver_choice`: the fastest exact solver for a program, or the requested one.
- `stream_cache`: geometry-only preparation (D, programs, solver sessions), a bounded LRU.
- `least_squares`: the closest achievable wrench (infeasibility certificate, remainder).
- `allocate`: `allocate_with_limits`, which ties them together.
"""

from .allocate import allocate_with_limits
from .arm_limits import ArmLimits, FrictionLimits
from .constraints import LimitConstraints, limit_constraints
from .stream_cache import STREAM_CACHE, StreamCache

__all__ = [
    "STREAM_CACHE",
    "ArmLimits",
    "FrictionLimits",
    "LimitConstraints",
    "StreamCache",
    "allocate_with_limits",
    "limit_constraints",
]
