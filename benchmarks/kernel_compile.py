"""What compiling the numba kernels costs, from an empty cache: per entry, and per half of the
test suite's compile-once warm-up (`tests/conftest.py`'s ``KERNEL_CACHE_WARM_UPS``).

Each run uses a fresh temporary ``NUMBA_CACHE_DIR`` (removed after), so nothing is loaded from
an earlier compile and this checkout's own cache is left alone. CPU seconds (user + sys) are
the figure to compare on a shared machine; wall seconds depend on what else runs.

    python benchmarks/kernel_compile.py            # per entry, then the warm-up's two halves
    python benchmarks/kernel_compile.py --halves   # only the two halves, side by side
"""

from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]

PER_ENTRY = r"""
import re
import time
from numba.core import event

depth, starts, rows = [0], [], []


class Timer(event.Listener):
    def on_start(self, data):
        depth[0] += 1
        starts.append((time.process_time(), time.perf_counter()))

    def on_end(self, data):
        cpu, wall = starts.pop()
        depth[0] -= 1
        if depth[0] == 0:  # an entry; the stages it compiles count in its figure
            name = data.data["dispatcher"].py_func.__qualname__
            rows.append((name, time.process_time() - cpu, time.perf_counter() - wall))


event.register("numba:compile", Timer())
from allocsvc.allocation.limits import row_program
from allocsvc.kernels import batched, fast, limit_rows, programs, request_bytes, request_rows
from allocsvc.kernels import requests
from allocsvc.kernels import robot_kernels
from allocsvc.solvers import daqp_native


def request_kernel():
    kernel = programs.compile_entry(request_rows, "solve_requests")
    requests._run(kernel, *requests._trivial_request())


def plain_pass():
    pack = programs.compile_entry(request_bytes, "pack_requests", base=request_rows)
    requests._pack(pack, [requests._TRIVIAL_REQUEST_BYTES], [1])


for stage, run in (
    ("request kernel", request_kernel),
    ("plain pass", plain_pass),
    ("program kernels, DAQP's entries, the limits' row program", programs.install),
    ("robot kernels", robot_kernels.install),
    ("limit kernels", limit_rows.install),
    ("batch kernels", batched.warm_up),
    ("fast-path kernels", fast.warm_up),
):
    cpu, wall = time.process_time(), time.perf_counter()
    run()
    cpu, wall = time.process_time() - cpu, time.perf_counter() - wall
    print(f"{stage}: CPU {cpu:.1f} s, wall {wall:.1f} s")
    for name, entry_cpu, entry_wall in rows:  # the name without its sources' digest
        name = re.sub(r"_[0-9a-f]{16}$", "", name)
        print(f"    {name:<34} CPU {entry_cpu:6.1f} s  wall {entry_wall:6.1f} s")
    rows.clear()
"""


def _environment(cache: str) -> dict[str, str]:
    environment = dict(os.environ, NUMBA_CACHE_DIR=cache)
    environment["PYTHONPATH"] = os.pathsep.join(
        [str(REPO), environment.get("PYTHONPATH", "")]
    ).rstrip(os.pathsep)
    return environment


def per_entry() -> None:
    """Every entry compiled in one process, in the order of a service's warm-up."""
    with tempfile.TemporaryDirectory() as cache:
        subprocess.run(
            [sys.executable, "-c", PER_ENTRY], cwd=REPO, env=_environment(cache), check=True
        )


def halves() -> None:
    """The suite's two warm-up halves side by side, as `tests/conftest.py` runs them; each
    one's CPU seconds from its own resource usage."""
    sys.path.insert(0, str(REPO / "tests"))
    from conftest import KERNEL_CACHE_WARM_UPS

    report = "\nimport resource, sys\nusage = resource.getrusage(resource.RUSAGE_SELF)\n"
    report += "print(usage.ru_utime + usage.ru_stime, file=sys.stderr)\n"
    with tempfile.TemporaryDirectory() as cache:
        start = time.perf_counter()
        children = [
            subprocess.Popen(
                [sys.executable, "-c", script + report],
                cwd=REPO,
                env=_environment(cache),
                stderr=subprocess.PIPE,
                text=True,
            )
            for script in KERNEL_CACHE_WARM_UPS
        ]
        ends = []
        for child in children:
            error = child.communicate()[1]
            ends.append(time.perf_counter() - start)
            if child.returncode:
                raise SystemExit(error)
            lines = error.strip().splitlines()
            print(f"half {len(ends)}: CPU {float(lines[-1]):.1f} s, wall {ends[-1]:.1f} s")
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    print(f"both: CPU {usage.ru_utime + usage.ru_stime:.1f} s, wall {max(ends):.1f} s")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--halves", action="store_true", help="only the warm-up's two halves")
    if not parser.parse_args().halves:
        per_entry()
    halves()
