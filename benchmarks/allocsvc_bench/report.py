"""The whole run: every row module in its order, the machine it ran on, ``--json`` output.

The row modules (`core_rows`, `io_rows`, `robot_rows`, `service_rows`, `ros_rows`) build
`table.Row` objects and know nothing of this module; `format_table` (from `table`) prints them.
"""

from __future__ import annotations

import json
import os
import platform
from collections.abc import Callable, Sequence
from dataclasses import asdict
from typing import Any

from . import core_rows, io_rows, robot_rows, ros_rows, service_rows
from .table import Row, format_table

__all__ = ["Row", "format_table", "machine", "run_all", "write_json"]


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
    in_process: bool = True,
) -> list[Row]:
    """Every row of the performance table, in its order (`service`: the service rows too;
    `in_process`: the in-process rows too)."""
    say = log or (lambda _message: None)
    rows: list[Row] = []
    for section in (core_rows.rows, io_rows.rows, robot_rows.rows) if in_process else ():
        rows.extend(section(quick, say))
    if service:
        rows.extend(service_rows.rows(quick, say))
        rows.extend(ros_rows.rows(quick, say))
    return rows


def write_json(path: str, rows: Sequence[Row], quick: bool) -> None:
    """Rows and machine as JSON."""
    with open(path, "w", encoding="utf-8") as handle:
        json.dump(
            {"quick": quick, "machine": machine(), "rows": [asdict(r) for r in rows]},
            handle,
            indent=2,
        )
