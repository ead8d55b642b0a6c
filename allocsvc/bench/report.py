"""The benchmark's one table: `Row`, its formatting, ``--json`` and ``--plot`` output."""

from __future__ import annotations

import json
import os
import platform
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from typing import Any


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


def machine() -> dict[str, Any]:
    """nproc, CPU model, Python and library versions."""
    model = platform.processor() or "unknown"
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as handle:
            model = next(
                (line.split(":", 1)[1].strip() for line in handle if line.startswith("model name")),
                model,
            )
    except OSError:
        pass
    import numpy

    info: dict[str, Any] = {
        "nproc": os.cpu_count(),
        "load_average_at_start": [round(v, 2) for v in os.getloadavg()],
        "cpu": model,
        "python": platform.python_version(),
        "numpy": numpy.__version__,
    }
    try:
        import numba

        info["numba"] = numba.__version__
    except ImportError:
        info["numba"] = None
    return info


def run_all(
    quick: bool = False,
    service: bool = True,
    log: Callable[[str], None] | None = None,
) -> list[Row]:
    """Every row of the performance table, in its order."""
    from . import core_rows, io_rows

    say = log or (lambda _message: None)
    rows: list[Row] = []
    for section in (core_rows.rows, io_rows.rows):
        rows.extend(section(quick, say))
    if service:
        from . import service_rows

        rows.extend(service_rows.rows(quick, say))
    return rows


def write_json(path: str, rows: Sequence[Row], quick: bool) -> None:
    """Rows and machine as JSON."""
    with open(path, "w", encoding="utf-8") as handle:
        json.dump(
            {"quick": quick, "machine": machine(), "rows": [asdict(r) for r in rows]},
            handle,
            indent=2,
        )
