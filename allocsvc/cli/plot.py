"""Headless picture of a plan reply: hand paths in the task frame, per-arm wrench profiles.

matplotlib is an optional dependency (``allocsvc[plot]``), imported by the functions here only
when a plot is wanted; `matplotlib_missing` says, before any work, whether it can be. It never
touches pyplot's global state: a `Figure` renders through the Agg canvas, so no display and no
backend selection are needed.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]

RUNGS = 7
"""How many instants of the rigid grasp (lines joining the hands) the path panel shows."""

INSTALL_HINT = "pip install 'allocsvc[plot]'"
"""What installs matplotlib for ``--plot`` (in a source checkout: ``pip install -e '.[plot]'``)."""


def matplotlib_missing() -> str | None:
    """None if the matplotlib modules `plot_plan` uses import; else a one-line reason to show.

    The reason names the failed import and the command that installs the ``plot`` extra.
    """
    try:
        import matplotlib.figure
        import matplotlib.ticker  # noqa: F401
    except ImportError as exc:
        return (
            f"--plot needs matplotlib, which cannot be imported here ({exc}); install it with "
            f"{INSTALL_HINT} (in a source checkout: pip install -e '.[plot]')"
        )
    return None


def _rotation(quaternion_xyzw: list[float]) -> Array:
    x, y, z, w = quaternion_xyzw
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def hand_paths_in_task(reply: dict[str, Any]) -> dict[str, Array]:
    """Hand origins in the task frame per arm [m], shape (K, 3): Base_i · p_hand."""
    paths: dict[str, Array] = {}
    for arm in reply["arms"]:
        rotation = _rotation(arm["base"]["orientation"])
        origin = np.asarray(arm["base"]["position"], dtype=float)
        positions = np.array([s["pose"]["position"] for s in arm["samples"]], dtype=float)
        paths[arm["name"]] = positions.reshape(-1, 3) @ rotation.T + origin
    return paths


def plot_plan(reply: dict[str, Any], path: str | Path) -> None:
    """Draw a plan reply to a PNG at `path`.

    Left: the load-frame origin and every hand origin in the task frame [m], with a few rungs
    joining the hands (they keep their distance: the grasp is rigid). Middle and right: each
    arm's force [N] and torque [N m] on the load at its grapple, task axes, against time [s].
    With robots, a fourth panel: each arm's effort ratio max_j |τ_j| / limit_j against time (1 is
    the limit: where a curve runs along it, that arm's joints are saturated).
    """
    from matplotlib.figure import Figure
    from matplotlib.ticker import MaxNLocator

    times = np.array([s["t"] for s in reply["load"]["samples"]], dtype=float)
    load_path = np.array([s["pose"]["position"] for s in reply["load"]["samples"]], dtype=float)
    paths = hand_paths_in_task(reply)
    colors = [f"C{i}" for i in range(len(paths))]

    efforts = {
        arm["name"]: [s.get("effort_ratio") for s in arm["samples"]]
        for arm in reply["arms"]
        if arm["samples"] and "effort_ratio" in arm["samples"][0]
    }
    panels = 4 if efforts else 3
    figure = Figure(figsize=(16 + 5 * (panels - 3), 5.2), layout="constrained")
    grid = figure.add_gridspec(1, panels, width_ratios=(1.3, 1.0, 1.0, 1.0)[:panels], wspace=0.12)
    axes_path = figure.add_subplot(grid[0], projection="3d")
    axes_force = figure.add_subplot(grid[1])
    axes_torque = figure.add_subplot(grid[2])

    axes_path.plot(*load_path.T, "k--", linewidth=1.0, label="load frame origin")
    for color, (name, points) in zip(colors, paths.items(), strict=True):
        axes_path.plot(*points.T, color=color, linewidth=2.0, label=f"hand {name}")
        axes_path.scatter(*points[0], color=color, marker="o")
        axes_path.scatter(*points[-1], color=color, marker="s")
    if len(paths) > 1:
        stacked = np.stack(list(paths.values()))  # (n, K, 3)
        for k in np.linspace(0, times.size - 1, min(RUNGS, times.size)).round().astype(int):
            axes_path.plot(*stacked[:, k, :].T, color="0.6", linewidth=0.8)
    every = np.concatenate([load_path, *paths.values()])
    span = np.ptp(every, axis=0)
    # A flat path would collapse its axis; keep every axis at least a quarter of the largest.
    axes_path.set_box_aspect(tuple(np.maximum(span, 0.25 * max(float(span.max()), 1e-9))))
    axes_path.set_xlabel("x [m]")
    axes_path.set_ylabel("y [m]")
    axes_path.set_zlabel("z [m]", labelpad=8)
    for axis in (axes_path.xaxis, axes_path.yaxis, axes_path.zaxis):
        axis.set_major_locator(MaxNLocator(4))
    axes_path.set_title("hand paths, task frame (o start, □ end)")
    axes_path.legend(loc="upper left", fontsize="small")

    styles = ("-", "--", ":")
    for index, (color, arm) in enumerate(zip(colors, reply["arms"], strict=True)):
        width = max(2.4 - 0.6 * index, 1.0)  # symmetric arms overlap: the first stays visible
        force = np.array([s["wrench"]["force"] for s in arm["samples"]], dtype=float)
        torque = np.array([s["wrench"]["torque"] for s in arm["samples"]], dtype=float)
        for axis, style in enumerate(styles):
            label = f"{arm['name']} {'xyz'[axis]}"
            axes_force.plot(times, force[:, axis], color, linestyle=style, lw=width, label=label)
            axes_torque.plot(times, torque[:, axis], color, linestyle=style, lw=width, label=label)
    axes_force.set_title("force on the load at the grapple, task axes")
    axes_force.set_xlabel("t [s]")
    axes_force.set_ylabel("f [N]")
    axes_torque.set_title("torque about the grapple origin, task axes")
    axes_torque.set_xlabel("t [s]")
    axes_torque.set_ylabel("t [N m]")
    for axes in (axes_force, axes_torque):
        axes.grid(True, alpha=0.3)
        axes.legend(fontsize="small", ncol=2, loc="best", framealpha=0.8)
    if efforts:
        axes_effort = figure.add_subplot(grid[3])
        for index, (color, (name, ratios)) in enumerate(zip(colors, efforts.items(), strict=True)):
            values = np.array([np.nan if r is None else r for r in ratios], dtype=float)
            width = max(2.4 - 0.6 * index, 1.0)
            axes_effort.plot(times, values, color, lw=width, label=name)
        axes_effort.axhline(1.0, color="0.3", linestyle="--", linewidth=1.0, label="limit")
        axes_effort.set_title("effort ratio max |tau_j| / limit_j")
        axes_effort.set_xlabel("t [s]")
        axes_effort.set_ylabel("[-]")
        axes_effort.grid(True, alpha=0.3)
        axes_effort.legend(fontsize="small", loc="best", framealpha=0.8)
    figure.savefig(path, dpi=110)
