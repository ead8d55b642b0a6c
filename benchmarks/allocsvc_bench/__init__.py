"""``allocsvc bench``: every performance figure, side by side with its baseline.

A top-level package of its own beside `allocsvc` (shipped in the same wheel, kept in
``benchmarks/allocsvc_bench/`` of the repository): it imports `allocsvc`, the runtime package
never imports it (``allocsvc bench`` loads it when run).

Each row is measured in the same run as its baseline (timings on a shared 2-core machine are
noisy, so only same-run ratios mean anything) and repeated; medians are reported. Modules:

- `table`: the `Row` type and the plain-text table.
- `report`: every row module in its order, the machine, ``--json`` output.
- `timing`: repeat-and-median helpers.
- `problems`: seeded random problems (arrays and JSON requests).
- `baselines`: the straightforward implementations the fast paths are compared with.
- `core_rows`: one problem, cached D·h, batched kernel (n = 2, 4), memory, JIT compile time.
- `io_rows`: the CLI on a columnar ``.npz`` (process start included) and JSON Lines.
- `service_rows`: the real service in a subprocess against a bare echo queryable (`echo`).
- `plot`: ``--plot``, time per problem against the number of arms.

Importing the package imports none of them: ``python -m allocsvc_bench.echo`` starts lean.
Benchmarks are not timed tests: CI runs ``allocsvc bench --quick`` only to prove it works.
"""
