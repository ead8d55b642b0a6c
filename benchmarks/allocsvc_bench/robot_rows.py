"""In-process rows for arms with robot models: a 2-robot solve with effort limits slack and
binding, the joint torques of one arm, and a 2-robot plan with IK — each beside the same work
without robots, measured in the same run (rounds interleaved)."""

from __future__ import annotations

import copy
import runpy
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from allocsvc.codec.operations import OperationContext, plan_operation, solve_operation
from allocsvc.codec.robot import decode_robot
from allocsvc.kernels import requests as request_kernel
from allocsvc.robots import joint_torques

from .table import Row
from .timing import interleaved

US = 1e6
REPO = Path(__file__).resolve().parents[2]
TWO_UR5_EXAMPLE = REPO / "examples" / "two_ur5_carry.py"
"""The worked example: the one definition of the two-UR5 scene (its `arms_holding`)."""


def two_ur5_request(mass: float, com: tuple[float, float, float]) -> dict[str, Any]:
    """The worked example's two UR5s (grasps from above at y = ±0.25 m, bases where the
    carrying posture holds the tools at the grapples) around a box at 0.8 m."""
    load = pin.SE3(np.eye(3), np.array([0.0, 0.0, 0.8]))
    return {
        "load": {
            "mass": mass,
            "inertia": [[0.2, 0, 0], [0, 0.3, 0], [0, 0, 0.4]],
            "com": list(com),
            "pose": {"position": load.translation.tolist()},
        },
        "arms": runpy.run_path(str(TWO_UR5_EXAMPLE))["arms_holding"](load),
    }


def _without_robots(request: dict[str, Any]) -> dict[str, Any]:
    plain = copy.deepcopy(request)
    for arm in plain["arms"]:
        del arm["robot"]
    return plain


def _plan(request: dict[str, Any], samples: int) -> dict[str, Any]:
    start = request["load"]["pose"]["position"]
    end = [start[0] + 0.15, start[1], start[2] + 0.1]
    plan = {
        "trajectory": {
            "waypoints": [
                {"t": 0.0, "pose": {"position": start}},
                {"t": 2.0, "pose": {"position": end}},
            ],
            "rate": (samples - 1) / 2.0,
        },
        "load": {k: v for k, v in request["load"].items() if k != "pose"},
        "arms": [{k: v for k, v in arm.items()} for arm in request["arms"]],
    }
    return plan


def _solvers(
    context: OperationContext, request: dict[str, Any], plain: dict[str, Any]
) -> dict[str, Callable[[], Any]]:
    return {
        "robots": lambda: solve_operation(request, context),
        "plain": lambda: solve_operation(plain, context),
    }


def _once(fn: Callable[[], Any], repeat: int) -> float:
    best = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        best.append(time.perf_counter() - start)
    return sorted(best)[len(best) // 2]


def rows(quick: bool, say: Callable[[str], None]) -> list[Row]:
    """The robot rows (targets: solve ≤ 100 µs slack, ≤ 150 µs binding; τ ≤ 10 µs per arm;
    plan of 1000 samples with IK ≤ 1 s)."""
    say("robot rows")
    request_kernel.warm_up()  # as a service does: the compiled request kernel, not the interpreted
    context = OperationContext()
    number, repeat = (100, 5) if quick else (500, 9)
    out: list[Row] = []
    for regime, mass, com, target in (
        ("slack", 12.0, (0.0, 0.0, 0.0), 100.0),
        ("binding", 40.0, (0.0, 0.15, 0.0), 150.0),
    ):
        request = two_ur5_request(mass, com)
        reply = solve_operation(request, context)
        expected = "closed_form" if regime == "slack" else "daqp"
        plain = _without_robots(request)
        t = interleaved(_solvers(context, request, plain), number, repeat)
        out.append(
            Row(
                f"2-robot solve (UR5 + UR5), effort limits {regime}",
                t["robots"] * US,
                "µs",
                "same request without robots",
                t["plain"] * US,
                t["robots"] / t["plain"],
                f"≤ {target:g} µs",
                t["robots"] * US <= target,
                f"solve_operation in-process, no cross-check; method {reply['method']} "
                f"(expected {expected}); active {[a['limits'] for a in reply['active_limits']]}",
            )
        )
    request = two_ur5_request(12.0, (0.0, 0.0, 0.0))
    arm = decode_robot(request["arms"][0]["robot"], "/arms/0/robot")
    grapple = pin.SE3(pin.rpy.rpyToMatrix(np.pi, 0.0, 0.0), np.array([0.0, 0.25, 0.8]))
    gravity = np.array([0.0, 0.0, -9.81])
    phi = np.array([0.0, 0.0, 58.86, 0.0, 0.0, 0.0])
    model = arm.robot.model
    data = model.createData()
    t = interleaved(
        {
            "torques": lambda: joint_torques(arm, grapple, gravity, phi),
            "rnea": lambda: pin.rnea(model, data, arm.q, arm.dq, arm.ddq),
        },
        number * 10,
        repeat,
    )
    out.append(
        Row(
            "joint torques of one arm (UR5): tau0 + A phi",
            t["torques"] * US,
            "µs",
            "one bare pin.rnea",
            t["rnea"] * US,
            t["torques"] / t["rnea"],
            "≤ 10 µs per arm",
            t["torques"] * US <= 10.0,
            "joint_torques: one robot-kernel call (RNEA, the map to task axes, τ at φ), the "
            "kernel a reply's τ comes from (there all arms of one model share one call)",
        )
    )
    samples = 200 if quick else 1000
    plan = _plan(request, samples)
    plain_plan = _plan(_without_robots(request), samples)
    runs = 1 if quick else 3
    robots_s = _once(lambda: plan_operation(plan, context), runs)
    plain_s = _once(lambda: plan_operation(plain_plan, context), runs)
    scaled = robots_s * 1000 / samples
    out.append(
        Row(
            f"2-robot plan with IK, {samples} samples",
            robots_s,
            "s",
            "same plan without robots",
            plain_s,
            robots_s / plain_s,
            "≤ 1 s for 1000 samples",
            scaled <= 1.0,
            f"plan_operation in-process: IK (one kernel call per robot), torque maps, "
            f"effort-limited allocation per sample, "
            f"reply built; median of {runs}"
            + ("" if samples == 1000 else f"; ×{1000 / samples:g} → {scaled:.2f} s"),
        )
    )
    return out


SIDE_BY_SIDE_WORKER = r"""
import numpy as np
import pinocchio as pin
from allocsvc.codec.robot import decode_robot
import allocsvc.codec.robot as robot_codec
import allocsvc.robots as robots

context = OperationContext()
arm_robot = decode_robot(cases["torques"]["arms"][0]["robot"], "/arms/0/robot")
grapple = pin.SE3(pin.rpy.rpyToMatrix(np.pi, 0.0, 0.0), np.array([0.0, 0.25, 0.8]))
gravity = np.array([0.0, 0.0, -9.81])
phi = np.array([0.0, 0.0, 58.86, 0.0, 0.0, 0.0])
clock = CLOCK


def median_us(fn):
    for _ in range(max(5, repeat // 10)):
        fn()
    times = []
    for _ in range(repeat):
        start = clock()
        fn()
        times.append(clock() - start)
    times.sort()
    return times[len(times) // 2] * 1e6


def median_solve_us(request, context):  # the prelude's, by `clock`
    payload = json.dumps(request).encode()
    for _ in range(max(5, repeat // 10)):
        handle_payload("solve", payload, context)
    times = []
    for _ in range(repeat):
        start = clock()
        outcome = handle_payload("solve", payload, context)
        times.append(clock() - start)
    assert outcome.ok and b'"optimal"' in outcome.body, outcome.body[:300]
    times.sort()
    return times[len(times) // 2] * 1e6


def median_plan_us(request, runs=3):
    from allocsvc.codec.operations import plan_operation

    plan_operation(request, context)
    times = []
    for _ in range(runs):
        start = clock()
        plan_operation(request, context)
        times.append(clock() - start)
    times.sort()
    return times[len(times) // 2] * 1e6


for line in sys.stdin:
    name = line.strip()
    if name.startswith("plan"):
        figure = median_plan_us(cases[name])
    elif name == "torques":  # one arm's τ for one φ, by each side's own route
        if hasattr(robots, "joint_torques"):
            figure = median_us(lambda: robots.joint_torques(arm_robot, grapple, gravity, phi))
        else:
            figure = median_us(lambda: robots.torque_map(arm_robot, grapple, gravity).torques(phi))
    elif name == "decode_robot":
        robot = cases[name]["arms"][0]["robot"]
        figure = median_us(lambda: decode_robot(robot, "/arms/0/robot"))
    elif name == "decode robots (2 UR5)":  # a solve's robots, by each side's own route
        arms = cases[name]["arms"]
        figure = median_us(lambda: robot_codec.decode_arm_robots(arms))
    else:
        figure = median_solve_us(cases[name], context)
    print(figure, flush=True)
"""
"""The side-by-side worker: the solve cases through `handle_payload`, the torque map, the
robot decoding of the slack request's first arm and of both its arms as a solve decodes them
(`decode_arm_robots`), the plans through `plan_operation` (median of
three runs each); every figure timed by ``CLOCK`` (`CLOCKS`)."""

CLOCKS = {"wall": "time.perf_counter", "cpu": "time.thread_time"}
"""The worker's clock: wall time, or the worker thread's CPU time (on a loaded machine the time
a worker waits for a core is not its own: the CPU clock leaves it out)."""


def side_by_side(
    baseline: str, repeat: int, rounds: int, plan_samples: int, clock: str = "wall"
) -> None:
    """Print the robot path of this checkout against `baseline` (a git revision), same cases,
    two processes fed in turns (`allocsvc_bench.side_by_side`), timed by `clock` (`CLOCKS`);
    `plan_samples` > 0 adds the 2-robot plan with IK of that many samples and the same plan
    without robots."""
    from .side_by_side import compare, print_table

    slack = two_ur5_request(12.0, (0.0, 0.0, 0.0))
    cases: dict[str, object] = {
        "solve slack (2 UR5)": slack,
        "solve binding (2 UR5)": two_ur5_request(40.0, (0.0, 0.15, 0.0)),
        "solve without robots": _without_robots(slack),
        "torques": slack,
        "decode_robot": slack,
        "decode robots (2 UR5)": slack,
    }
    if plan_samples > 0:
        cases[f"plan {plan_samples} samples (2 UR5, IK)"] = _plan(slack, plan_samples)
        cases[f"plan {plan_samples} samples without robots"] = _plan(
            _without_robots(slack), plan_samples
        )
    worker = SIDE_BY_SIDE_WORKER.replace("CLOCK", CLOCKS[clock], 1)
    figures = compare(worker, cases, baseline, repeat, rounds)
    print_table(figures, "µs", list(cases))


if __name__ == "__main__":
    import argparse

    parser = argparse.ArgumentParser(description=side_by_side.__doc__)
    parser.add_argument("baseline", help="git revision to compare with, e.g. main")
    parser.add_argument("--repeat", type=int, default=400)
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--plan-samples", type=int, default=1000, help="0: no plan cases")
    parser.add_argument(
        "--clock",
        choices=sorted(CLOCKS),
        default="wall",
        help="time each call by the wall clock or by the worker thread's CPU time",
    )
    arguments = parser.parse_args()
    side_by_side(
        arguments.baseline,
        arguments.repeat,
        arguments.rounds,
        arguments.plan_samples,
        arguments.clock,
    )
