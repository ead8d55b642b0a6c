"""Surviving mutants of `python3 -m tests.mutation` that are equivalent, each with the reason.

Key: mutmut's mutant name; value: (the mutated line(s) as the diff's ``+`` lines, stripped and
joined by `` | ``, which `tests.mutation` checks so that an explanation never outlives the code
it explains; why no test can tell the mutant from the original). A survivor that is not here,
or whose line changed, is reported as unexplained.
"""

from __future__ import annotations

EQUIVALENT: dict[str, tuple[str, str]] = {}
