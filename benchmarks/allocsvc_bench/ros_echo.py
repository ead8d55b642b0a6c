"""A bare Zenoh topic echo: the baseline of the ROS topic-pair row.

``python -m allocsvc_bench.ros_echo --listen tcp/127.0.0.1:PORT --subscribe IN --publish OUT``
republishes each sample put on ``IN`` as it came (payload and attachment) on ``OUT``, through
the service's session configuration (`allocsvc.service.build_config`), and prints
``allocsvc-ros-echo: serving`` on stderr when ready. A callback subscriber and a declared
publisher, as `allocsvc.ros.node.RosNode` answers its state topic, but with no work in between:
its latency is what the client, the transport and one Python callback cost, so the topic row's
tail can be told apart from the machine's. Its heap is collected and frozen before it is ready,
as the service's is once warm (`allocsvc.ros.node.warm_stream`).
"""

from __future__ import annotations

import argparse
import gc
import signal
import sys
import threading
from typing import Any

READY = "allocsvc-ros-echo: serving"


def main(listen: list[str], subscribe: str, publish: str) -> int:
    """Echo until SIGINT/SIGTERM; returns the exit code."""
    import zenoh

    from allocsvc.service import build_config, open_session

    stop = threading.Event()
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    signal.signal(signal.SIGINT, lambda *_: stop.set())
    session = open_session(build_config(listen=listen))
    publisher = session.declare_publisher(publish, encoding=zenoh.Encoding.APPLICATION_CDR)

    def on_sample(sample: Any) -> None:
        attachment = sample.attachment
        publisher.put(
            sample.payload.to_bytes(),
            attachment=None if attachment is None else attachment.to_bytes(),
        )

    subscriber = session.declare_subscriber(subscribe, on_sample)
    gc.collect()  # as `serve --ros` does once warm: no full collection of this heap later
    gc.freeze()
    sys.stderr.write(f"{READY} {subscribe} -> {publish} on {', '.join(listen)}\n")
    sys.stderr.flush()
    stop.wait()
    subscriber.undeclare()
    publisher.undeclare()
    session.close()
    return 0


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--listen", action="append", required=True)
    parser.add_argument("--subscribe", required=True)
    parser.add_argument("--publish", required=True)
    arguments = parser.parse_args()
    sys.exit(main(arguments.listen, arguments.subscribe, arguments.publish))
