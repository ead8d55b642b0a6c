"""Ask a running allocsvc service how two arms share a 12 kg box — over Zenoh, as any client would.

Start a service first (``allocsvc serve``), then:

    python examples/solve_over_zenoh.py [--connect tcp/127.0.0.1:7447] [--prefix allocsvc]

Only zenoh and the JSON contract are used here (no allocsvc import): the same request and reply
work from any language with a Zenoh binding.
"""

from __future__ import annotations

import json

import zenoh

REQUEST = {
    "id": "example-1",
    "load": {
        "mass": 12.0,  # [kg]
        "inertia": [[0.2, 0.0, 0.0], [0.0, 0.3, 0.0], [0.0, 0.0, 0.4]],  # about the CoM [kg m^2]
        "acceleration": {"linear": [0.0, 0.0, 0.5], "angular": [0.0, 0.0, 0.0]},  # [m/s^2]
    },
    "arms": [
        {"name": "left", "grapple": {"position": [0.3, 0.0, 0.0]}},  # in the load frame [m]
        {"name": "right", "grapple": {"position": [-0.3, 0.0, 0.0]}, "cost": {"weight": 2.0}},
    ],
}


def main(conf: zenoh.Config, key: str, timeout: float) -> int:
    """Send `REQUEST` to `key`, print each arm's wrench; return 0, or 1 on an error reply."""
    with zenoh.open(conf) as session:
        replies = session.get(
            key, payload=json.dumps(REQUEST), encoding="application/json", timeout=timeout
        )
        for reply in replies:
            if reply.ok is None:  # an error reply, {"error": {...}}
                print("error:", reply.result.payload.to_string())
                return 1
            answer = json.loads(reply.ok.payload.to_string())
            print(f"{key} answered {answer['id']}: {answer['status']} ({answer['method']})")
            for arm in answer["arms"]:
                print(f"  {arm['name']:5s} force [N] {arm['force']}  torque [N m] {arm['torque']}")
            check = answer.get("cross_check")
            if check is not None:
                print(f"cross-check {check['solver']} agrees: {check['agrees']}")
            return 0
    print(f"no service answered on {key}")
    return 1


# --- Command line argument parsing --- --- --- --- --- ---
if __name__ == "__main__":
    import argparse
    import sys

    parser = argparse.ArgumentParser(prog="solve_over_zenoh", description=__doc__)
    parser.add_argument(
        "--connect", "-e", action="append", metavar="ENDPOINT", help="service endpoint"
    )
    parser.add_argument("--prefix", default="allocsvc", help="the service's key prefix")
    parser.add_argument("--timeout", type=float, default=10.0, help="reply timeout [s]")
    args = parser.parse_args()
    conf = zenoh.Config()
    conf.insert_json5("mode", json.dumps("client"))
    conf.insert_json5("connect/endpoints", json.dumps(args.connect or ["tcp/127.0.0.1:7447"]))
    sys.exit(main(conf, f"{args.prefix}/solve", args.timeout))
