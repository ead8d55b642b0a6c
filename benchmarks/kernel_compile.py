"""What compiling the numba kernels costs, from an empty cache: per entry, and per half of the
test suite's compile-once warm-up (`tests/conftest.py`'s ``KERNEL_CACHE_WARM_UPS``).

Each run uses a fresh temporary ``NUMBA_CACHE_DIR`` (removed after), so nothing is loaded from
an earlier compile and this checkout's own cache is left alone. CPU seconds (user + sys) are
the figure to compare on a shared machine; wall seconds depend on what else runs.

    python benchmarks/kernel_compile.py            # per entry, then the warm-up's two halves
    python benchmarks/kernel_compile.py --halves   # only the two halves, side by side
    PYTHONPATH=benchmarks python benchmarks/kernel_compile.py --plain-pass
        # the plain pass compiled with every helper inlined and as `request_bytes.CALLED` says:
        # compile CPU of each, the same bits, run time in turns (CPU µs per request)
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


PLAIN_PASS = r"""
import marshal, time
import numpy as np
from numba.core.caching import NullCache
from allocsvc.kernels import programs, request_bytes, request_rows, requests
from allocsvc_bench import problems
from allocsvc_bench.io_rows import lone_request_forms

listed, kernels = programs._is_stage, {}
for name, called in (("every helper inlined", ()), ("CALLED called", request_bytes.CALLED)):
    programs._is_stage = lambda function, called=called: (
        function.__name__ in called if function.__module__ == request_bytes.__name__
        else listed(function)
    )
    programs._SHARED_HELPERS.clear()
    cpu = time.process_time()
    kernel = programs.compile_entry(request_bytes, "pack_requests", base=request_rows)
    kernel._cache = NullCache()  # both compiled here, neither loaded
    requests._pack(kernel, [requests._TRIVIAL_REQUEST_BYTES], [1])
    print(f"{name}: compile CPU {time.process_time() - cpu:.1f} s", flush=True)
    kernels[name] = kernel
programs._is_stage = listed
items = [problems.solve_request(2 + i % 3, seed=4, index=i) for i in range(400)]
items += list(lone_request_forms().values()) * 20
payloads = [marshal.dumps(item, 2) for item in items]
counts = [len(item["arms"]) for item in items]
a, b = (requests._pack(kernel, payloads, counts) for kernel in kernels.values())
taken = a.plain == request_bytes.PLAIN_YES
arms_taken = np.repeat(taken, np.diff(a.arm_start))
assert a.plain.tobytes() == b.plain.tobytes()
assert a.loads[taken].tobytes() == b.loads[taken].tobytes()
assert a.arms[arms_taken].tobytes() == b.arms[arms_taken].tobytes()
assert a.cost_kinds[arms_taken].tobytes() == b.cost_kinds[arms_taken].tobytes()
print(f"the same bits for {a.taken} of {len(payloads)} requests taken")
times = {name: [] for name in kernels}
for _ in range(15):
    for name, kernel in kernels.items():
        cpu = time.process_time()
        for _ in range(20):
            requests._pack(kernel, payloads, counts)
        times[name].append((time.process_time() - cpu) / 20 / len(payloads) * 1e6)
for name, each in times.items():
    each.sort()
    print(f"{name}: run CPU {each[7]:.3f} µs per request (median; {each[0]:.3f}–{each[-1]:.3f})")
"""


def plain_pass() -> None:
    """The plain pass, every helper inlined against as landed, in one process."""
    with tempfile.TemporaryDirectory() as cache:
        subprocess.run(
            [sys.executable, "-c", PLAIN_PASS], cwd=REPO, env=_environment(cache), check=True
        )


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
    parser.add_argument(
        "--plain-pass", action="store_true", help="only the plain pass, inlined against called"
    )
    arguments = parser.parse_args()
    if arguments.plain_pass:
        plain_pass()
    else:
        if not arguments.halves:
            per_entry()
        halves()
