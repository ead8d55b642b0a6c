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


def plot_reports(reports: list[dict[str, Any]], path: str) -> None:
    """Counter-active force over time for one or more runs of one scenario (log scale).

    Parameters
    ----------
    reports
        Reports of `build_report` (typically: with and without internal compliance).
    path
        Output image file (PNG).
    """
    plt = _pyplot()
    wall = any(r.get("contact_force") is not None for r in reports)
    fig, axes = plt.subplots(2 if wall else 1, 1, figsize=(7.5, 5.6 if wall else 3.6), sharex=True)
    axes = list(axes) if wall else [axes]
    ax = axes[0]
    for report in reports:
        series = report["series"]
        label = (
            f"internal compliance ({report['law']}): rms {report['counteractive_force_rms']:.3g} N"
            if report["internal_compliance"]
            else f"position control only: rms {report['counteractive_force_rms']:.3g} N"
        )
        values = [max(v, 1e-9) for v in series["counteractive_force_n"]]
        ax.semilogy(series["time_s"], values, label=label)
    ax.set_ylim(bottom=1e-4)
    settle = reports[0]["settle_time_s"]
    start, end = reports[0]["motion_s"]
    for axis in axes:
        axis.axvspan(
            start, end, color="grey", alpha=0.08, label="planned motion" if axis is ax else None
        )
        axis.axvline(settle, color="grey", linestyle=":", linewidth=1)
    ax.set_ylabel("counter-active force [N]")
    ax.set_title(
        f"{reports[0]['scenario']}: ‖f⁻‖ from allocsvc/decompose (physical split vs. nominal)"
    )
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, loc="lower left")
    if wall:
        ax2 = axes[1]
        for report in reports:
            series = report["series"]
            contact = report["contact_force"]
            if not series.get("contact_force_n"):
                continue
            step_s = series["time_s"][1] - series["time_s"][0] if len(series["time_s"]) > 1 else 0
            times = [i * step_s for i in range(len(series["contact_force_n"]))]
            tag = "with" if report["internal_compliance"] else "without"
            ax2.plot(times, series["contact_force_n"], label=f"{tag} internal compliance")
            ax2.axhline(contact["commanded_n"], color="k", linewidth=0.8)
        commanded = reports[0]["contact_force"]["commanded_n"]
        ax2.axhspan(0.95 * commanded, 1.05 * commanded, color="green", alpha=0.1, label="±5 %")
        ax2.set_ylabel("contact force [N]")
        ax2.grid(True, alpha=0.3)
        ax2.legend(fontsize=8, loc="lower right")
    axes[-1].set_xlabel("time [s]")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
