"""The JSON report of a run (schema: ``schemas/report.schema.json``).

All figures are taken *after settling*, over t ≥ `Scenario.settle_time_s`. The counter-active
force is ‖(f⁻_1, …, f⁻_n)‖ — the Euclidean norm of the force parts of the physical counter-active
deviation φ⁻ = (I − D B)(φ − φ_nom) — [N]; its torque analogue in [N m]. Three views:

- ``counteractive_force_*`` (the headline) and ``ground_truth`` (the same figures): the
  service's ``decompose`` of the simulator's true grasp wrenches at the true grapples with the
  true geometry, sent once the controller's own split is back, never used for control;
- ``sensed``: the service's ``decompose`` of what the controller senses (wrist sensors, turned
  into task axes with the modelled frames; modelled geometry) on every query tick — what the
  law drives to zero, so it says how well the law works, not how much the load is squeezed;
- ``local_1khz``: the φ⁻ the law used at every tick (the service's on query ticks, the local
  projector from the service's D in between).

``at_rest`` repeats the true figures over the rest after the planned motion (from its end plus
`AT_REST_DELAY_S`), where no motion lag remains.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .controller import ControlOptions, Coordinator
from .scenarios import Scenario
from .service_client import ServiceClient
from .simulation import RunLog
from .spatial import FloatArray

REPORT_VERSION = 1

AT_REST_DELAY_S = 0.3
"""The ``at_rest`` window starts this long after the planned motion ends [s]."""


def _rms(values: FloatArray) -> float:
    return float(np.sqrt(np.mean(np.square(values)))) if values.size else 0.0


def _max(values: FloatArray) -> float:
    return float(np.max(values)) if values.size else 0.0


def _norms(stack: list[FloatArray], block: slice) -> FloatArray:
    return np.array([float(np.linalg.norm(w[:, block])) for w in stack])


def at_rest_from_s(scenario: Scenario) -> float:
    """Time [s] from which the load is at rest: the motion's end plus `AT_REST_DELAY_S`."""
    trajectory = scenario.trajectory
    return float(trajectory.start_time_s + trajectory.duration_s + AT_REST_DELAY_S)


def build_report(
    scenario: Scenario,
    options: ControlOptions,
    coordinator: Coordinator,
    log: RunLog,
    client: ServiceClient,
    duration_s: float,
    service_info: dict[str, Any],
    remote_robots: list[str],
) -> dict[str, Any]:
    """The report object of one run (see the module docstring for the definitions)."""
    settle = scenario.settle_time_s
    records = coordinator.records
    query_time = np.array([r.time_s for r in records])
    after_q = query_time >= settle
    sensed = [r.counteractive for r in records]
    truth = [r.counteractive_true for r in records if r.counteractive_true is not None]
    force = _norms(sensed, slice(0, 3))
    torque = _norms(sensed, slice(3, 6))
    true_force = _norms(truth, slice(0, 3))
    true_torque = _norms(truth, slice(3, 6))
    rest_from_s = at_rest_from_s(scenario)
    at_rest = query_time >= rest_from_s
    true_figures = {
        "counteractive_force_rms": _rms(true_force[after_q]),
        "counteractive_force_max": _max(true_force[after_q]),
        "counteractive_torque_rms": _rms(true_torque[after_q]),
        "counteractive_torque_max": _max(true_torque[after_q]),
    }
    time_s = np.array(log.time_s)
    after = time_s >= settle
    local = np.array(log.counteractive_local_force_n)
    position_error = np.array(log.position_error_m)[after]
    orientation_error = np.array(log.orientation_error_rad)[after]
    ticks = len(log.time_s)
    compute_s = max(log.loop_wall_s - log.query_wall_s, 1e-12)
    report: dict[str, Any] = {
        "report_version": REPORT_VERSION,
        "scenario": scenario.name,
        "arms": list(scenario.arm_names),
        "internal_compliance": options.internal_compliance,
        "law": options.law if options.internal_compliance else None,
        "gains": options.gains(),
        "duration_s": duration_s,
        "settle_time_s": settle,
        "motion_s": [
            scenario.trajectory.start_time_s,
            scenario.trajectory.start_time_s + scenario.trajectory.duration_s,
        ],
        **true_figures,
        "counteractive_samples": int(np.count_nonzero(after_q)),
        "ground_truth": dict(true_figures),
        "sensed": {
            "counteractive_force_rms": _rms(force[after_q]),
            "counteractive_force_max": _max(force[after_q]),
            "counteractive_torque_rms": _rms(torque[after_q]),
            "counteractive_torque_max": _max(torque[after_q]),
        },
        "at_rest": {
            "from_s": rest_from_s,
            "counteractive_force_rms": _rms(true_force[at_rest]),
            "counteractive_force_max": _max(true_force[at_rest]),
        },
        "local_1khz": {
            "counteractive_force_rms": _rms(local[after]),
            "counteractive_force_max": _max(local[after]),
        },
        "pose_tracking_error": {
            "position_rms_m": _rms(position_error),
            "position_max_m": _max(position_error),
            "orientation_rms_rad": _rms(orientation_error),
            "orientation_max_rad": _max(orientation_error),
        },
        "contact_force": None,
        "contact_force_error": None,
        "control_rate_hz": 1.0 / options.dt_s,
        "loop_rate_hz": ticks / log.loop_wall_s if log.loop_wall_s > 0 else 0.0,
        "loop_rate_without_queries_hz": ticks / compute_s,
        "query_every_ticks": options.query_every,
        "query_rate_hz": client.query_count / duration_s,
        "queries": client.query_count,
        "queries_by_operation": dict(client.queries),
        "query_items_by_operation": dict(client.items),
        "query_latency_ms": {
            operation: {
                "median": 1e3 * float(np.median(values)),
                "max": 1e3 * float(np.max(values)),
                "median_wait": 1e3 * float(np.median(client.waits_s[operation])),
            }
            for operation, values in client.latencies_s.items()
        },
        "query_wait_s": log.query_wall_s,
        "projector_check": {
            "fresh_max_abs_diff": max((r.projector_difference_fresh for r in records), default=0.0),
            "stale_max_abs_diff": max((r.projector_difference_stale for r in records), default=0.0),
        },
        "modelling_errors": scenario.describe_errors(),
        "remote_robots": remote_robots,
        "service": {
            "endpoints": client.connect,
            "version": service_info.get("version"),
            "instance_id": service_info.get("instance_id"),
        },
        "series": {
            "time_s": [float(t) for t in query_time],
            "counteractive_force_n": [float(v) for v in force],
            "counteractive_force_true_n": [float(v) for v in true_force],
            "position_error_m": [float(v) for v in log.position_error_m[:: options.query_every]],
            "orientation_error_rad": [
                float(v) for v in log.orientation_error_rad[:: options.query_every]
            ],
        },
    }
    if scenario.wall is not None:
        contact = np.array(log.contact_force_n)[after]
        commanded = scenario.contact_force_n
        error = contact - commanded
        report["contact_force"] = {
            "commanded_n": commanded,
            "mean_n": float(np.mean(contact)),
            "min_n": float(np.min(contact)),
            "max_n": float(np.max(contact)),
            "estimate_mean_n": float(np.mean(np.array(log.contact_force_estimate_n)[after])),
        }
        report["contact_force_error"] = {
            "mean_n": float(np.mean(error)),
            "rms_n": _rms(error),
            "max_abs_n": float(np.max(np.abs(error))),
            "max_relative": float(np.max(np.abs(error)) / commanded),
        }
        step = options.query_every
        report["series"]["contact_force_n"] = [float(v) for v in log.contact_force_n[::step]]
    return report


def summary_lines(report: dict[str, Any]) -> list[str]:
    """A few human-readable lines for stdout."""
    pose = report["pose_tracking_error"]
    decompose = report["query_latency_ms"].get("decompose", {})
    lines = [
        f"scenario {report['scenario']}: internal compliance "
        f"{'on (' + str(report['law']) + ')' if report['internal_compliance'] else 'off'}, "
        f"{report['duration_s']:g} s simulated, figures after {report['settle_time_s']:g} s",
        f"  counter-active force  rms {report['counteractive_force_rms']:.4g} N  "
        f"max {report['counteractive_force_max']:.4g} N  (true; sensed rms "
        f"{report['sensed']['counteractive_force_rms']:.4g} N)",
        f"  counter-active torque rms {report['counteractive_torque_rms']:.4g} N m  "
        f"max {report['counteractive_torque_max']:.4g} N m",
        f"  pose tracking error   max {1e3 * pose['position_max_m']:.3g} mm, "
        f"{np.degrees(pose['orientation_max_rad']):.3g} deg",
    ]
    if report["contact_force"] is not None:
        c, e = report["contact_force"], report["contact_force_error"]
        lines.append(
            f"  contact force         mean {c['mean_n']:.4g} N of {c['commanded_n']:g} N, "
            f"max error {100 * e['max_relative']:.3g} %"
        )
    if report.get("engine") == "mujoco":
        effort = ", ".join(
            f"{arm} {ratio:.2f} ({report['effort']['peak_joint'][arm]})"
            for arm, ratio in report["effort"]["peak_ratio"].items()
        )
        lines.append(f"  peak effort ratio     {effort}")
        slip = report["slip"]
        usage = slip["friction_usage_max"]
        lines.append(
            f"  slip                  {'YES' if slip['slipped'] else 'none'} (max "
            f"{1e3 * max(slip['max_m'].values()):.2g} mm"
            + (f", friction usage {usage:.2f})" if usage is not None else ")")
        )
        lines.append(
            f"  real-time factor      {report['real_time_factor']:.2f} "
            f"({report['wall_time_s']:.1f} s of wall time, {report['cpu_time_s']:.1f} s of CPU)"
        )
    lines.append(
        f"  loop {report['loop_rate_hz']:.0f} Hz (without query waits "
        f"{report['loop_rate_without_queries_hz']:.0f} Hz) at {report['control_rate_hz']:.0f} Hz "
        f"control; {report['queries']} queries ({report['query_rate_hz']:.0f}/s simulated, "
        f"decompose round trip median {decompose.get('median', 0.0):.2f} ms)"
    )
    return lines
