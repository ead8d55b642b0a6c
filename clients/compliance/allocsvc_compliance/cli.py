"""``allocsvc-compliance``: run a scenario against a running allocsvc service.

    allocsvc-compliance --connect tcp/127.0.0.1:7447 --scenario squeeze --duration 2 \
        [--no-internal-compliance] [--report FILE.json] [--plot FILE.png] [--compare]
    allocsvc-compliance --connect ... --engine mujoco --robots ur5,ur5 --scenario carry ...

``--engine ideal`` (the default) is the fast world of ideal effectors (`simulation`);
``--engine mujoco`` runs real arm models under joint-torque control in MuJoCo
(`mujoco_world`), with noisy biased sensors, a command delay and load-parameter errors.

Exit codes: 0 the run finished; 1 the service (or an effector node) is unreachable, refused a
request or answered outside the contract — one ``allocsvc-compliance: error: ...`` line on stderr,
never a silent fallback; 2 bad arguments.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from typing import Any

from .controller import LAWS, ControlOptions
from .effector import VirtualRobot
from .effector_node import DEFAULT_NAMESPACE, RemoteRobot
from .plot import PlotUnavailable, check_plotting, plot_reports
from .report import build_report, summary_lines
from .robot_models import RobotModelUnavailable
from .scenarios import SCENARIOS, ModellingErrors, make_scenario
from .service_client import ServiceClient, ServiceError, ServiceUnreachable
from .simulation import make_robots, simulate
from .video import VideoUnavailable, check_video

PROG = "allocsvc-compliance"
ENGINES: tuple[str, ...] = ("ideal", "mujoco")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser."""
    parser = argparse.ArgumentParser(
        prog=PROG,
        description=(
            "Arms on one rigid load, driven through allocsvc over Zenoh: internal compliance "
            "(counter-active wrenches from allocsvc/decompose driven to zero) and external "
            "compliance (contact force) — Bruhm 1985, section V. Ideal effectors in a fast world, "
            "or real arm models under joint-torque control in MuJoCo (--engine mujoco)."
        ),
    )
    parser.add_argument(
        "--connect",
        action="append",
        required=True,
        metavar="ENDPOINT",
        help="Zenoh endpoint of the allocsvc service, e.g. tcp/127.0.0.1:7447 (repeatable)",
    )
    parser.add_argument("--scenario", choices=SCENARIOS, required=True)
    parser.add_argument(
        "--engine",
        choices=ENGINES,
        default="ideal",
        help="ideal: the fast world of ideal effectors; mujoco: real arms in MuJoCo",
    )
    parser.add_argument(
        "--robots",
        default="ur5,ur5",
        metavar="NAMES",
        help="mujoco: one robot model per arm, comma-separated (ur5, panda; carry takes 2 or 3)",
    )
    parser.add_argument(
        "--command-delay",
        type=int,
        default=None,
        metavar="TICKS",
        help="mujoco: command path delay in 1 ms ticks (default 2)",
    )
    parser.add_argument(
        "--sweep",
        choices=("delay", "monte-carlo"),
        help="mujoco: the delay margin (internal compliance at growing command delays) or the "
        "Monte-Carlo spread (seeds x error sizes, with and without internal compliance)",
    )
    parser.add_argument(
        "--seeds", type=int, default=5, metavar="N", help="--sweep monte-carlo: seeds 1..N"
    )
    parser.add_argument(
        "--error-scale",
        type=float,
        default=1.0,
        metavar="F",
        help="mujoco: scale every stated error (kinematic, sensor, stiffness, load) by F",
    )
    parser.add_argument(
        "--duration", type=float, required=True, metavar="S", help="simulated time [s]"
    )
    parser.add_argument(
        "--no-internal-compliance",
        action="store_true",
        help="pure position control (+ nominal feed-forward): the baseline that squeezes",
    )
    parser.add_argument(
        "--compare",
        action="store_true",
        help="run with and without internal compliance; report and plot both",
    )
    parser.add_argument("--law", choices=LAWS, default="damper", help="internal compliance law")
    parser.add_argument(
        "--query-rate",
        type=float,
        default=100.0,
        metavar="HZ",
        help="service queries per simulated second, each a solve and a decompose batch "
        "(default 100; 1000 = every control tick)",
    )
    parser.add_argument("--report", metavar="FILE.json", help="write the JSON report here")
    parser.add_argument(
        "--plot",
        metavar="FILE.png",
        help="plot the run(s) here: true and sensed counter-active force, pose error, effort",
    )
    parser.add_argument(
        "--video",
        metavar="FILE",
        help="mujoco: render the (first) run offscreen: FILE.png a strip of frames every "
        "0.25 s, FILE.mp4 a video (needs the video extra); a clear error where no GL exists",
    )
    parser.add_argument("--prefix", default="allocsvc", help="the service's key prefix")
    parser.add_argument("--timeout", type=float, default=5.0, metavar="S", help="per query [s]")
    parser.add_argument(
        "--seed", type=int, default=6, help="seed of the modelling-error directions (and noise)"
    )
    parser.add_argument(
        "--remote-effector",
        action="append",
        default=[],
        metavar="NAME=ENDPOINT",
        help="drive robot NAME through its effector node at ENDPOINT "
        "(allocsvc-compliance-effector) instead of in process (repeatable)",
    )
    return parser


def _remote_robots(specs: list[str], names: tuple[str, ...]) -> dict[str, VirtualRobot]:
    robots: dict[str, VirtualRobot] = {}
    for spec in specs:
        name, _, endpoint = spec.partition("=")
        if name not in names or not endpoint:
            raise ValueError(
                f"--remote-effector {spec!r}: expected NAME=ENDPOINT, NAME one of {names}"
            )
        robots[name] = RemoteRobot(name, [endpoint], DEFAULT_NAMESPACE)
    return robots


def _mujoco_errors(args: argparse.Namespace) -> Any:
    """The stated `WorldErrors` with the seed, scale and delay of `args`."""
    from dataclasses import replace

    from .mujoco_scenarios import WorldErrors

    errors = WorldErrors()
    errors = replace(errors, kinematic=replace(errors.kinematic, seed=args.seed))
    errors = errors.scaled(args.error_scale)
    if args.command_delay is not None:
        if args.command_delay < 0:
            raise ValueError("--command-delay must be >= 0")
        errors = replace(errors, command_delay_ticks=args.command_delay)
    return errors


def _robot_names(args: argparse.Namespace) -> tuple[str, ...]:
    """``--robots``: one model name per arm."""
    return tuple(r.strip() for r in args.robots.split(",") if r.strip())


def _mujoco_run(
    args: argparse.Namespace, errors: Any, internal: bool, video: str | None = None
) -> dict[str, Any]:
    """One MuJoCo run with `errors`, internal compliance on or off; its report."""
    from .mujoco_scenarios import make_mujoco_scenario
    from .mujoco_world import mujoco_control_options, mujoco_report_fields, simulate_mujoco

    world = make_mujoco_scenario(args.scenario, _robot_names(args), errors)
    _check_duration(args, world.scenario.settle_time_s)
    dt = ControlOptions().dt_s
    query_every = max(1, round(1.0 / (args.query_rate * dt)))
    options = mujoco_control_options(internal, args.law, query_every)
    with ServiceClient(args.connect, args.prefix, args.timeout) as client:
        info = client.info()
        coordinator, log, extra = simulate_mujoco(world, client, options, args.duration, video)
        report = build_report(
            world.scenario, coordinator.options, coordinator, log, client, args.duration, info, []
        )
    report.update(mujoco_report_fields(world, extra, log, args.duration))
    return report


def _mujoco_runs(args: argparse.Namespace, variants: list[bool]) -> list[dict[str, Any]]:
    """The MuJoCo world's runs of `variants` (internal compliance on/off)."""
    errors = _mujoco_errors(args)
    return [
        _mujoco_run(args, errors, internal, args.video if k == 0 else None)
        for k, internal in enumerate(variants)
    ]


def _sweep(args: argparse.Namespace) -> dict[str, Any]:
    """``--sweep``: the delay margin or the Monte-Carlo spread (module `sweeps`)."""
    from .mujoco_scenarios import make_mujoco_scenario
    from .sweeps import check_delay_sweep_duration, delay_sweep, monte_carlo_sweep, sweep_lines

    if args.engine != "mujoco":
        raise ValueError("--sweep needs --engine mujoco")
    if args.seeds < 1:
        raise ValueError("--seeds must be >= 1")

    def run_one(errors: Any, internal: bool) -> dict[str, Any]:
        return _mujoco_run(args, errors, internal)

    errors = _mujoco_errors(args)
    if args.sweep == "delay":
        check_delay_sweep_duration(
            make_mujoco_scenario(args.scenario, _robot_names(args), errors).scenario,
            args.duration,
        )
        result = delay_sweep(run_one, errors)
    else:
        result = monte_carlo_sweep(run_one, errors, args.seeds)
    result = {"scenario": args.scenario, "robots": args.robots, **result}
    print(f"scenario {args.scenario} ({args.robots}), sweep {args.sweep}:")
    print("\n".join(sweep_lines(result)))
    return result


def _check_duration(args: argparse.Namespace, settle_time_s: float) -> None:
    if args.duration <= settle_time_s + 0.05:
        raise ValueError(
            f"--duration must exceed the settling time {settle_time_s:g} s "
            f"of {args.scenario} (figures are taken after it)"
        )


def run(args: argparse.Namespace) -> dict[str, Any]:
    """Run what `args` ask for; return the report (raises on service trouble)."""
    if args.plot:
        check_plotting()  # no matplotlib: one error line before the run, not after it
    if args.video:
        if args.engine != "mujoco" or args.sweep:
            raise ValueError("--video renders a MuJoCo run: --engine mujoco, without --sweep")
        check_video(args.video)  # no GL context: one error line before the run
    if args.sweep:
        return _sweep(args)
    variants = [True, False] if args.compare else [not args.no_internal_compliance]
    if args.engine == "mujoco":
        if args.remote_effector:
            raise ValueError("--remote-effector drives ideal effectors; not with --engine mujoco")
        reports = _mujoco_runs(args, variants)
    else:
        reports = _ideal_runs(args, variants)
    for report in reports:
        print("\n".join(summary_lines(report)))
    if args.plot:
        plot_reports(reports, args.plot)
    if not args.compare:
        return reports[0]
    with_ic, without = reports
    ratio = without["counteractive_force_rms"] / max(with_ic["counteractive_force_rms"], 1e-300)
    print(f"  => true counter-active force rms {ratio:.0f}x lower with internal compliance")
    return {
        "scenario": args.scenario,
        "compare": True,
        "counteractive_force_rms_ratio": ratio,
        "with_internal_compliance": with_ic,
        "without_internal_compliance": without,
    }


def _ideal_runs(args: argparse.Namespace, variants: list[bool]) -> list[dict[str, Any]]:
    """The fast world's runs of `variants` (internal compliance on/off)."""
    scenario = make_scenario(args.scenario, ModellingErrors(seed=args.seed))
    _check_duration(args, scenario.settle_time_s)
    dt = ControlOptions().dt_s
    query_every = max(1, round(1.0 / (args.query_rate * dt)))
    reports = []
    for internal in variants:
        options = ControlOptions(
            query_every=query_every, internal_compliance=internal, law=args.law
        )
        with ServiceClient(args.connect, args.prefix, args.timeout) as client:
            info = client.info()
            remote = _remote_robots(args.remote_effector, scenario.arm_names)
            robots = make_robots(scenario, remote)
            try:
                coordinator, log = simulate(scenario, client, options, args.duration, robots)
            finally:
                for robot in robots:
                    robot.close()
            reports.append(
                build_report(
                    scenario, options, coordinator, log, client, args.duration, info, sorted(remote)
                )
            )
    return reports


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; returns the exit code."""
    args = build_parser().parse_args(argv)
    try:
        report = run(args)
    except (
        ServiceUnreachable,
        ServiceError,
        PlotUnavailable,
        RobotModelUnavailable,
        VideoUnavailable,
    ) as exc:
        sys.stderr.write(f"{PROG}: error: {exc}\n")
        return 1
    except ValueError as exc:
        sys.stderr.write(f"{PROG}: error: {exc}\n")
        return 2
    if args.report:
        with open(args.report, "w", encoding="utf-8") as out:
            json.dump(report, out, indent=1)
            out.write("\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
