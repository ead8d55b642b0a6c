"""``allocsvc bench``: every performance figure, side by side with its baseline.

Each row is measured in the same run as its baseline (timings on a shared 2-core machine are
noisy, so only same-run ratios mean anything) and repeated; medians are reported. Modules:

- `report`: the `Row` type, the table, ``--json`` and ``--plot`` output.
- `timing`: repeat-and-median helpers.
- `problems`: seeded random problems (arrays and JSON requests).
- `baselines`: the straightforward implementations the fast paths are compared with.
- `core_rows`: one problem, cached D·h, batched kernel (n = 2, 4), memory, JIT compile time.
- `io_rows`: the CLI on a columnar ``.npz`` (process start included) and JSON Lines.
- `service_rows`: the real service in a subprocess against a bare echo queryable (`echo`).

Benchmarks are not timed tests: CI runs ``allocsvc bench --quick`` only to prove it works.
"""

from .report import Row, run_all

__all__ = ["Row", "run_all"]
