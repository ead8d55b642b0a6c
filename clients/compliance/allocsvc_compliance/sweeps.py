"""Sweeps of the MuJoCo world: the delay margin and the Monte-Carlo spread.

- ``delay``: runs with internal compliance at growing command delays; a run *settles* when the
  true counter-active force at rest stays below `SETTLED_FACTOR` times that of the stated delay.
  The delay margin is the first delay that does not settle (the last one that does is reported
  beside it). Whether the load still tracks its plan within 1 cm and 2° is reported per delay
  too: a late command is also a late reference.
- ``monte-carlo``: per seed and error scale, a run with and one without internal compliance;
  the report gives every run and the spread (min, median, max) of the true figures.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from typing import Any

import numpy as np

from .mujoco_scenarios import WorldErrors
from .report import at_rest_from_s
from .scenarios import Scenario

SWEEPS: tuple[str, ...] = ("delay", "monte-carlo")

DELAYS_TICKS: tuple[int, ...] = (2, 5, 10, 20, 40, 80, 160, 320)
"""Command delays the delay sweep tries, in 1 ms ticks."""

SETTLED_FACTOR = 3.0
"""A run settles while its true counter-active force at rest stays below this times the
stated delay's run."""

ERROR_SCALES: tuple[float, ...] = (0.5, 1.0, 2.0)
"""Error sizes of the Monte-Carlo sweep, as multiples of the stated ones."""

RunFn = Callable[[WorldErrors, bool], dict[str, Any]]
"""Runs the scenario with these errors, internal compliance on/off; returns the run report."""


def _summary(report: dict[str, Any]) -> dict[str, Any]:
    pose = report["pose_tracking_error"]
    return {
        "counteractive_force_rms": report["counteractive_force_rms"],
        "counteractive_force_max": report["counteractive_force_max"],
        "at_rest_force_rms": report["at_rest"]["counteractive_force_rms"],
        "position_max_m": pose["position_max_m"],
        "orientation_max_rad": pose["orientation_max_rad"],
        "peak_effort_ratio": max(report["effort"]["peak_ratio"].values()),
        "slipped": report["slip"]["slipped"],
        "contact_force_max_relative": (report["contact_force_error"] or {}).get("max_relative"),
    }


def _tracks(summary: dict[str, Any]) -> bool:
    return bool(
        summary["position_max_m"] <= 0.01 and np.degrees(summary["orientation_max_rad"]) <= 2.0
    )


def check_delay_sweep_duration(scenario: Scenario, duration_s: float) -> None:
    """Refuse, before any run, a delay sweep whose runs end before the load is at rest.

    Settling is judged at rest, after the motion: without an at-rest window every delay would
    "settle" on an empty figure.
    """
    rest_from_s = at_rest_from_s(scenario)
    if duration_s <= rest_from_s:
        raise ValueError(
            f"--sweep delay needs --duration beyond {rest_from_s:g} s for {scenario.name} "
            "(settling is judged at rest, after the motion)"
        )


def delay_sweep(run: RunFn, errors: WorldErrors) -> dict[str, Any]:
    """Internal compliance at the delays of `DELAYS_TICKS`; stops after the first unsettled.

    Check the duration first (`check_delay_sweep_duration`).
    """
    runs: list[dict[str, Any]] = []
    reference: float | None = None
    margin: int | None = None
    for delay in sorted({errors.command_delay_ticks, *DELAYS_TICKS}):
        if delay < errors.command_delay_ticks:
            continue
        report = run(replace(errors, command_delay_ticks=delay), True)
        summary = _summary(report)
        if reference is None:
            reference = summary["at_rest_force_rms"]
        settled = (
            np.isfinite(summary["at_rest_force_rms"])
            and summary["at_rest_force_rms"] <= SETTLED_FACTOR * reference
        )
        runs.append(
            {
                "command_delay_ticks": delay,
                "settled": bool(settled),
                "tracks_plan": _tracks(summary),
                **summary,
            }
        )
        if not settled:
            margin = delay
            break
    settled_delays = [r["command_delay_ticks"] for r in runs if r["settled"]]
    tracking_delays = [r["command_delay_ticks"] for r in runs if r["tracks_plan"]]
    return {
        "sweep": "delay",
        "settled_factor": SETTLED_FACTOR,
        "delay_margin_ticks": margin,
        "largest_settled_delay_ticks": max(settled_delays) if settled_delays else None,
        "largest_tracking_delay_ticks": max(tracking_delays) if tracking_delays else None,
        "runs": runs,
    }


def _spread(values: list[float]) -> dict[str, float]:
    array = np.array(values, dtype=float)
    return {
        "min": float(np.min(array)),
        "median": float(np.median(array)),
        "max": float(np.max(array)),
    }


def monte_carlo_sweep(run: RunFn, errors: WorldErrors, seeds: int) -> dict[str, Any]:
    """`seeds` seeds × `ERROR_SCALES`, each with and without internal compliance."""
    runs: list[dict[str, Any]] = []
    for scale in ERROR_SCALES:
        for seed in range(1, seeds + 1):
            scaled = errors.scaled(scale)
            scaled = replace(scaled, kinematic=replace(scaled.kinematic, seed=seed))
            with_ic = _summary(run(scaled, True))
            without = _summary(run(scaled, False))
            runs.append(
                {
                    "seed": seed,
                    "error_scale": scale,
                    "with_internal_compliance": with_ic,
                    "without_internal_compliance": without,
                    "counteractive_force_rms_ratio": without["counteractive_force_rms"]
                    / max(with_ic["counteractive_force_rms"], 1e-300),
                }
            )
    by_scale = {}
    for scale in ERROR_SCALES:
        chosen = [r for r in runs if r["error_scale"] == scale]
        by_scale[f"{scale:g}"] = {
            "counteractive_force_rms": _spread(
                [r["with_internal_compliance"]["counteractive_force_rms"] for r in chosen]
            ),
            "counteractive_force_rms_without": _spread(
                [r["without_internal_compliance"]["counteractive_force_rms"] for r in chosen]
            ),
            "ratio": _spread([r["counteractive_force_rms_ratio"] for r in chosen]),
            "position_max_m": _spread(
                [r["with_internal_compliance"]["position_max_m"] for r in chosen]
            ),
            "peak_effort_ratio": _spread(
                [r["with_internal_compliance"]["peak_effort_ratio"] for r in chosen]
            ),
            "slipped_runs": sum(r["with_internal_compliance"]["slipped"] for r in chosen),
        }
    return {"sweep": "monte-carlo", "seeds": seeds, "spread": by_scale, "runs": runs}


def sweep_lines(result: dict[str, Any]) -> list[str]:
    """Human-readable lines of a sweep result."""
    if result["sweep"] == "delay":
        lines = [
            f"  delay {r['command_delay_ticks']:3d} ms: true counter-active at rest rms "
            f"{r['at_rest_force_rms']:.3g} N -> {'settles' if r['settled'] else 'does NOT settle'}"
            f"; pose max {1e3 * r['position_max_m']:.3g} mm, "
            f"{np.degrees(r['orientation_max_rad']):.3g} deg"
            f" ({'tracks' if r['tracks_plan'] else 'off'} the plan)"
            for r in result["runs"]
        ]
        margin = result["delay_margin_ticks"]
        largest = result["largest_settled_delay_ticks"]
        lines.append(
            f"  => delay margin {margin} ms (largest settling delay tried: {largest} ms)"
            if margin is not None
            else f"  => every delay tried settles (up to {largest} ms)"
        )
        lines.append(
            f"  => the load tracks its plan within 1 cm and 2 deg up to "
            f"{result['largest_tracking_delay_ticks']} ms of delay"
        )
        return lines
    lines = []
    for scale, spread in result["spread"].items():
        c, r = spread["counteractive_force_rms"], spread["ratio"]
        lines.append(
            f"  errors x{scale}: true counter-active rms {c['min']:.3g} / {c['median']:.3g} / "
            f"{c['max']:.3g} N (min/median/max over {result['seeds']} seeds), ratio "
            f"{r['min']:.0f} / {r['median']:.0f} / {r['max']:.0f}x, slipped runs "
            f"{spread['slipped_runs']}"
        )
    return lines
