"""The benchmark's one table: `Row`, one figure against its baseline, and its plain-text form.

Every row module builds `Row` objects; `report` runs the row modules and prints the table.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass


@dataclass
class Row:
    """One figure against its baseline.

    Attributes
    ----------
    figure
        What is measured (and how: n, K, cross-check setting).
    value, unit
        The measured figure (median unless the name says p99).
    baseline, baseline_value
        The baseline's name and figure in the same unit, measured in the same run.
    ratio
        The figure against the baseline, oriented so that larger is better for speed-ups and
        throughputs ("×"), or the plain quotient where the target is a quotient (latency vs echo).
    target
        The target in words; empty for informational rows.
    met
        Whether the target is met (None: no target).
    note
        Cross-check setting, extrapolation, what is included.
    """

    figure: str
    value: float
    unit: str
    baseline: str = ""
    baseline_value: float | None = None
    ratio: float | None = None
    target: str = ""
    met: bool | None = None
    note: str = ""


def _num(value: float | None) -> str:
    if value is None:
        return "—"
    if value == 0 or 0.01 <= abs(value) < 100_000:
        return f"{value:.3g}" if abs(value) < 1000 else f"{value:,.0f}"
    return f"{value:.3g}"


def format_table(rows: Sequence[Row]) -> str:
    """A plain-text table, one line per row, notes below it."""
    header = ("#", "figure", "value", "baseline", "ratio", "target", "met?")
    lines = []
    for number, row in enumerate(rows, 1):
        baseline = f"{row.baseline} {_num(row.baseline_value)}" if row.baseline else "—"
        met = "—" if row.met is None else ("yes" if row.met else "NO")
        ratio = "—" if row.ratio is None else f"{_num(row.ratio)}×"
        lines.append(
            (
                str(number),
                row.figure,
                f"{_num(row.value)} {row.unit}",
                baseline,
                ratio,
                row.target or "—",
                met,
            )
        )
    widths = [max(len(h), *(len(line[i]) for line in lines)) for i, h in enumerate(header)]
    out = ["  ".join(h.ljust(w) for h, w in zip(header, widths, strict=True))]
    out.append("  ".join("-" * w for w in widths))
    out.extend("  ".join(c.ljust(w) for c, w in zip(line, widths, strict=True)) for line in lines)
    notes = []
    for i, row in enumerate(rows, 1):
        if row.note:
            same = i > 1 and rows[i - 2].note == row.note
            notes.append(f"[{i}] " + ("as above" if same else row.note))
    return "\n".join(out + (["", *notes] if notes else []))
