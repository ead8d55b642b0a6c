"""The robot kernel (`allocsvc.kernels.robot_rows`): compiled beside the request kernel.

`allocsvc.kernels.requests.warm_up` compiles it (numba, cached on disk) with the request
kernel, and a batch of `COMPILE_MIN_STATES` states or more (a plan's samples) compiles it on
first use; until then, and without numba, the same source runs interpreted — the same
operations in the same order, so the same bits (a test checks).
Callers pass C-contiguous float64 arrays (int64 for the tree's joints) only.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from . import request_rows, robot_rows
from .compiled_set import CompiledSet, quiet
from .programs import compile_entry

Array = NDArray[np.float64]
Kernel = Callable[..., Any]

COMPILE_MIN_STATES = 16
"""A batch of this many states (a plan's samples) waits for the compiled kernel when it is not
loaded yet: interpreted, every scalar step of a state is a Python step (far slower than the
compiled kernel; docs/performance.md has the figures), while loading the compiled kernel from
numba's cache is paid once per process. A lone request's one or two arms do not wait (a
one-shot CLI call never waits for numba)."""


def kernel(name: str, *, compiled: bool | None = None, states: int = 0) -> Kernel:
    """The robot kernel `name` (one of `robot_rows.ENTRIES`).

    Parameters
    ----------
    compiled
        True or None: the compiled kernel once installed (the interpreted one before); False:
        the interpreted one.
    states
        How many states the call computes: from `COMPILE_MIN_STATES` on, a None `compiled`
        waits for the compiled kernel (`install`); True always waits.
    """
    return _kernels.get(name, compiled=compiled, wait=states >= COMPILE_MIN_STATES)


def install() -> None:
    """Compile (or load from numba's cache) every entry, run each once on a one-joint robot
    (numba compiles or loads on the first call), then install them; once per process. A
    failure is logged and leaves the interpreted kernel serving."""
    _kernels.install()


def _compile() -> dict[str, Kernel]:
    """Every entry compiled and run once on a one-joint robot."""
    compiled = {
        name: compile_entry(robot_rows, name, base=request_rows) for name in robot_rows.ENTRIES
    }
    for name, function in compiled.items():
        _TRIVIAL_CALLS[name](function)
    return compiled


_kernels = CompiledSet(
    "the robot kernel",
    {name: quiet(getattr(robot_rows, name)) for name in robot_rows.ENTRIES},
    _compile,
)


def _one_joint() -> tuple[NDArray[np.int64], Array, Array]:
    """One revolute joint about z with a unit mass: the tree and the held frame's placement,
    read-only as a model's are (`allocsvc.robots.tree`, `RobotModel.held_frame`): numba types
    a read-only array apart, so a warm-up with writable ones would leave the signature every
    real call has to be compiled (or loaded) at the first request."""
    joints = np.zeros((2, robot_rows.JOINT_FIELDS), dtype=np.int64)
    bodies = np.zeros((2, robot_rows.BODY_FIELDS))
    bodies[1, robot_rows.BODY_ROTATION : robot_rows.BODY_ROTATION + 9 : 4] = 1.0
    bodies[1, robot_rows.BODY_SUBSPACE + 5] = 1.0
    bodies[1, robot_rows.BODY_MASS] = 1.0
    held = np.zeros(robot_rows.POSE_FIELDS)
    held[0:9:4] = 1.0
    return _read_only(joints), _read_only(bodies), _read_only(held)


def _read_only(array: NDArray[Any]) -> NDArray[Any]:
    array.setflags(write=False)
    return array


def _trivial_terms(function: Kernel) -> None:
    """The one-joint robot at one state (the kernel's one signature)."""
    joints, bodies, held = _one_joint()
    placements = np.zeros((1, robot_rows.PLACEMENT_FIELDS))
    for pose in (
        robot_rows.PLACEMENT_BASE,
        robot_rows.PLACEMENT_GRAPPLE,
        robot_rows.PLACEMENT_HELD,
    ):
        placements[0, pose : pose + 9 : 4] = 1.0
    out = np.empty((1, robot_rows.out_layout(1)[robot_rows.OUT_FIELDS]))
    function(joints, bodies, 1, held, np.zeros((1, 3)), placements, np.ones((1, 1)), out)


def _trivial_arm(function: Kernel) -> None:
    """The one-joint robot at rest, held at the identity, with its mount's read-only placement
    row (`ArmRobot.placement`); the wrench read-only (`torque_map`'s zero) and writable (a
    caller's, `joint_torques`)."""
    joints, bodies, held = _one_joint()
    mount = _read_only(np.zeros(robot_rows.PLACEMENT_FIELDS))
    for wrench in (_read_only(np.zeros(6)), np.zeros(6)):
        function(
            joints, bodies, 1, held, np.zeros(3), mount, np.eye(4), np.zeros(3), wrench,
            np.ones(1), np.empty((1, robot_rows.out_layout(1)[robot_rows.OUT_FIELDS])),
        )  # fmt: skip


def _trivial_request(function: Kernel) -> None:
    """The one-joint robot as the one arm of a request at rest."""
    joints, bodies, held = _one_joint()
    mounts = np.zeros((1, robot_rows.PLACEMENT_FIELDS))
    size = 2
    function(
        joints, bodies, 1, held, np.zeros((1, 3)), mounts, np.ones((1, 1)),
        np.zeros(1, dtype=np.int64), np.zeros((1, request_rows.ARM_FIELDS)),
        np.zeros((1, request_rows.ARM_OUT_FIELDS)), np.zeros(request_rows.LOAD_FIELDS),
        np.zeros(request_rows.OUT_FIELDS), np.zeros(3), np.array([1e-10, 1e-6]),
        np.empty_like(mounts), np.empty((1, robot_rows.out_layout(1)[robot_rows.OUT_FIELDS])),
        np.empty((size, 6)), np.empty(2 * size), np.empty(2 * size, dtype=np.int64),
    )  # fmt: skip


def _trivial_torques(function: Kernel) -> None:
    one = np.ones((1, 1))
    out = np.ones((1, robot_rows.out_layout(1)[robot_rows.OUT_FIELDS]))
    function(out, np.ones((1, 6)), one, np.empty((1, 1)), np.empty(1))


def _trivial_ratios(function: Kernel) -> None:
    one = np.ones((1, 1))
    function(one, one, np.empty(1))


def _trivial_rows(function: Kernel) -> None:
    one = np.ones((1, 1))
    function(one, np.ones((1, 6)), one, np.empty((1, 12)), np.empty((1, 2)), np.empty((1, 1)))


def _trivial_path(function: Kernel) -> None:
    """The one-joint robot's IK at one sample: its own pose as the target (the settings
    read-only, as `allocsvc.robots.ik` passes them)."""
    joints, bodies, held = _one_joint()
    target = np.zeros((1, robot_rows.POSE_FIELDS))
    target[0, 0:9:4] = 1.0
    function(
        joints, bodies, 1, held, np.zeros(1), target, np.zeros((1, 6)), np.zeros(1),
        _read_only(np.array([1e-10, 1.0, 1e-6])), np.empty((1, 1)), np.empty((1, 1)),
        np.empty((1, 2)),
    )  # fmt: skip


_TRIVIAL_CALLS: dict[str, Callable[[Kernel], None]] = {
    "robot_terms": _trivial_terms,
    "arm_terms": _trivial_arm,
    "request_terms": _trivial_request,
    "torques_at": _trivial_torques,
    "effort_ratios_of": _trivial_ratios,
    "effort_rows": _trivial_rows,
    "follow_frame_path": _trivial_path,
}
