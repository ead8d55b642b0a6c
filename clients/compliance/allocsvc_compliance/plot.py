"""Plots of reports (matplotlib, optional: ``pip install allocsvc-compliance[plot]``)."""

from __future__ import annotations

from typing import Any


class PlotUnavailable(RuntimeError):
    """matplotlib is not installed."""


def _pyplot() -> Any:
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        raise PlotUnavailable(
            "--plot needs matplotlib: pip install 'allocsvc-compliance[plot]'"
        ) from None
    return plt


def check_plotting() -> None:
    """Raise `PlotUnavailable` now if matplotlib is missing (before a run, not after it)."""
    _pyplot()


def _tag(report: dict[str, Any]) -> str:
    if report["internal_compliance"]:
        return f"internal compliance ({report['law']})"
    return "position control only"


def plot_reports(reports: list[dict[str, Any]], path: str) -> None:
    """The runs of one scenario over time (typically with and without internal compliance).

    Panels: the counter-active force — true (solid, the headline) and sensed (dashed) — on a
    log scale; the load's pose tracking error; for the MuJoCo world the joints' effort ratio
    per arm; for ``wall`` the true contact force against its ±5 % band.

    Parameters
    ----------
    reports
        Reports of `build_report`.
    path
        Output image file (PNG).
    """
    plt = _pyplot()
    wall = any(r.get("contact_force") is not None for r in reports)
    effort = any("effort_series" in r for r in reports)
    rows = 2 + int(effort) + int(wall)
    fig, axes = plt.subplots(rows, 1, figsize=(7.5, 2.3 * rows + 0.6), sharex=True)
    axes = list(axes)
    ax = axes[0]
    colours = ["tab:blue", "tab:red", "tab:green", "tab:purple"]
    for colour, report in zip(colours, reports, strict=False):
        series = report["series"]
        ax.semilogy(
            series["time_s"],
            [max(v, 1e-9) for v in series["counteractive_force_true_n"]],
            color=colour,
            label=f"{_tag(report)}: true, rms {report['counteractive_force_rms']:.3g} N",
        )
        ax.semilogy(
            series["time_s"],
            [max(v, 1e-9) for v in series["counteractive_force_n"]],
            color=colour,
            linestyle="--",
            linewidth=0.8,
            label=f"sensed, rms {report['sensed']['counteractive_force_rms']:.3g} N",
        )
    ax.set_ylim(bottom=1e-3)
    settle = reports[0]["settle_time_s"]
    start, end = reports[0]["motion_s"]
    for axis in axes:
        axis.axvspan(
            start, end, color="grey", alpha=0.08, label="planned motion" if axis is ax else None
        )
        axis.axvline(settle, color="grey", linestyle=":", linewidth=1)
        axis.grid(True, which="both", alpha=0.3)
    engine = reports[0].get("engine", "ideal")
    robots = ",".join(reports[0].get("robots", {}).values())
    ax.set_ylabel("counter-active force [N]")
    ax.set_title(
        f"{reports[0]['scenario']} ({engine}{' ' + robots if robots else ''}): "
        "‖f⁻‖ from allocsvc/decompose"
    )
    ax.legend(fontsize=7, loc="lower left", ncol=2)
    pose_ax = axes[1]
    for colour, report in zip(colours, reports, strict=False):
        series = report["series"]
        pose_ax.plot(
            series["time_s"],
            [1e3 * v for v in series["position_error_m"]],
            color=colour,
            label=f"{_tag(report)}: position [mm]",
        )
        pose_ax.plot(
            series["time_s"],
            [57.29577951308232 * v for v in series["orientation_error_rad"]],
            color=colour,
            linestyle="--",
            linewidth=0.8,
            label="orientation [deg]",
        )
    pose_ax.set_ylabel("load pose error")
    pose_ax.legend(fontsize=7, loc="upper right", ncol=2)
    row = 2
    if effort:
        effort_ax = axes[row]
        row += 1
        for colour, report in zip(colours, reports, strict=False):
            for k, (arm, values) in enumerate(report.get("effort_series", {}).items()):
                effort_ax.plot(
                    report["series"]["time_s"][: len(values)],
                    values,
                    color=colour,
                    linestyle=["-", "--", ":"][k % 3],
                    linewidth=0.9,
                    label=f"{arm}: peak {report['effort']['peak_ratio'][arm]:.2f}",
                )
        effort_ax.axhline(1.0, color="k", linewidth=0.8)
        effort_ax.set_ylabel("max |τ_j| / limit_j")
        effort_ax.legend(fontsize=7, loc="upper right", ncol=2)
    if wall:
        contact_ax = axes[row]
        for colour, report in zip(colours, reports, strict=False):
            series = report["series"]
            if not series.get("contact_force_n"):
                continue
            contact_ax.plot(
                series["time_s"][: len(series["contact_force_n"])],
                series["contact_force_n"],
                color=colour,
                label=_tag(report),
            )
        commanded = reports[0]["contact_force"]["commanded_n"]
        contact_ax.axhline(commanded, color="k", linewidth=0.8)
        contact_ax.axhspan(
            0.95 * commanded, 1.05 * commanded, color="green", alpha=0.1, label="±5 %"
        )
        contact_ax.set_ylabel("contact force [N]")
        contact_ax.legend(fontsize=7, loc="lower right")
    axes[-1].set_xlabel("time [s]")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
