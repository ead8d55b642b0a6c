"""Two arms carry a box 1 m along x, lift it over a via point and turn it by 90° (eq. 1–5).

Writes the plan request that README.md feeds to ``allocsvc plan``, runs the plan in-process
through the same dispatcher as the CLI and the service, and prints a short summary. With a
plot path it also draws the picture ``allocsvc plan … --plot`` draws.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

HERE = Path(__file__).resolve().parent
REQUEST_PATH = HERE / "carry_and_turn.json"


def _yaw(angle_rad: float) -> list[float]:
    """Quaternion [x, y, z, w] of a rotation by `angle_rad` about z."""
    return [0.0, 0.0, math.sin(angle_rad / 2), math.cos(angle_rad / 2)]


def _roll(angle_rad: float) -> list[float]:
    """Quaternion [x, y, z, w] of a rotation by `angle_rad` about x."""
    return [math.sin(angle_rad / 2), 0.0, 0.0, math.cos(angle_rad / 2)]


def carry_and_turn_request() -> dict[str, Any]:
    """The plan request: an 8 kg box (0.6 × 0.4 × 0.3 m), two arms on its ±y faces."""
    mass, (a, b, c) = 8.0, (0.6, 0.4, 0.3)
    inertia = np.diag([b * b + c * c, a * a + c * c, a * a + b * b]) * mass / 12.0
    return {
        "id": "carry-and-turn",
        "trajectory": {
            "waypoints": [
                {"t": 0.0, "pose": {"position": [0.0, 0.0, 0.8], "orientation": _yaw(0.0)}},
                {
                    "t": 1.5,
                    "pose": {"position": [0.5, 0.1, 0.95], "orientation": _yaw(math.pi / 4)},
                },
                {"t": 3.0, "pose": {"position": [1.0, 0.0, 0.8], "orientation": _yaw(math.pi / 2)}},
            ],
            "rate": 50,
            "interpolation": "decoupled",
        },
        "load": {"mass": mass, "inertia": inertia.round(6).tolist(), "com": [0.0, 0.0, 0.05]},
        "arms": [
            {
                "name": "left",
                "base": {"position": [0.5, 0.9, 0.0], "orientation": _yaw(-math.pi / 2)},
                # Grapple on the +y face, its z axis pointing into the box (−y).
                "grapple": {"position": [0.0, b / 2, 0.0], "orientation": _roll(math.pi / 2)},
                "hand_in_grapple": {"position": [0.0, 0.0, -0.05]},
                "cost": {"weight": 1.0},
            },
            {
                "name": "right",
                "base": {"position": [0.5, -0.9, 0.0], "orientation": _yaw(math.pi / 2)},
                "grapple": {"position": [0.0, -b / 2, 0.0], "orientation": _roll(-math.pi / 2)},
                "hand_in_grapple": {"position": [0.0, 0.0, -0.05]},
                "cost": {"weight": 2.0},  # the weaker arm: twice as costly, takes a third
            },
        ],
    }


def main(request_path: Path = REQUEST_PATH, plot_path: Path | None = None) -> dict[str, Any]:
    """Write the request, plan it, print a summary, optionally plot; return the reply."""
    from allocsvc.codec.dispatch import handle_payload
    from allocsvc.codec.operations import OperationContext

    request = carry_and_turn_request()
    request_path.write_text(json.dumps(request, indent=1) + "\n", encoding="utf-8")
    outcome = handle_payload("plan", json.dumps(request).encode(), OperationContext())
    reply: dict[str, Any] = json.loads(outcome.body)
    print(f"{reply['trajectory']['count']} samples, status {reply['status']}")
    for arm in reply["arms"]:
        force = np.array([s["wrench"]["force"] for s in arm["samples"]])
        speed = np.array([np.linalg.norm(s["twist"]["linear"]) for s in arm["samples"]])
        print(
            f"{arm['name']}: peak |f| {np.linalg.norm(force, axis=1).max():.2f} N, "
            f"peak hand speed {speed.max():.3f} m/s"
        )
    if plot_path is not None:
        from allocsvc.cli.plot import plot_plan

        plot_plan(reply, plot_path)
    return reply


if __name__ == "__main__":
    main()
