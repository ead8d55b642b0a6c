"""The MuJoCo scene: real arms at their true bases, a free rigid box, the grasps, a wall.

Built with `mujoco.MjSpec` from the prepared URDFs of `robot_models` (one per arm, attached with
the prefix ``<arm>/`` at the arm's *true* base pose in the task frame = MuJoCo's world frame):

- each arm's flange link gets a child body ``<arm>/hand`` at the tool frame with a site
  ``<arm>/ft`` and two sensors on it, ``<arm>/force`` and ``<arm>/torque`` (MuJoCo's
  force/torque sensor: the wrench between the hand and the flange at the site, site axes — what
  a wrist sensor between flange and hand reads);
- the load is a free body ``load`` (box geometry, the true mass, CoM and inertia);
- grasps: ``weld`` — an equality constraint holding the hand at the load's true grapple frame
  (MuJoCo's soft constraint, time constant `Grasp.weld_time_constant_s`; the stiffness it
  realises is measured and reported); ``palm`` — a pad on the hand that touches the box face:
  a one-sided contact with friction μ (elliptic cone), which can open and slip;
- ``wall``: a static plane (one-sided), contact friction `Grasp.wall_friction`;
- ``table`` (palm grasps): a small static slab the box rests on until it is lifted;
- gravity [0, 0, −9.81] m/s², time step 1 ms, ``implicitfast`` integration.

Only the hands' pads, the load and the wall have contacts; the arm links are drawn as capsules
without contacts (the URDFs' meshes are not loaded, see `robot_models`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .robot_models import ArmModel, RobotModelUnavailable, prepared_urdf
from .spatial import FloatArray, Pose, quat_from_rotation

PAD_HALF_SIZE_M = (0.03, 0.03, 0.005)
"""Half sizes of a palm pad [m] (hand x, y, z; its face lies in the hand's xy plane)."""


def _mj() -> Any:
    try:
        import mujoco
    except ImportError:
        raise RobotModelUnavailable(
            "--engine mujoco needs MuJoCo: pip install 'allocsvc-compliance[mujoco]'"
        ) from None
    return mujoco


def wxyz(rotation: FloatArray) -> list[float]:
    """MuJoCo's quaternion order [w, x, y, z] of a rotation matrix."""
    x, y, z, w = quat_from_rotation(rotation)
    return [float(w), float(x), float(y), float(z)]


@dataclass(frozen=True)
class Grasp:
    """How the hands hold the load, and the contact parameters.

    Attributes
    ----------
    kind
        ``weld`` (rigid grasp) or ``palm`` (friction contact of a pad on the box face).
    weld_time_constant_s
        MuJoCo ``solref`` time constant of the weld [s] (damping ratio 1).
    friction
        μ of the pads on the box (MuJoCo uses the larger of the two geoms' values).
    wall_friction
        μ of the load on the wall (0: frictionless, the default).
    """

    kind: str = "weld"
    weld_time_constant_s: float = 0.004
    friction: float = 0.5
    wall_friction: float = 0.0


@dataclass(frozen=True)
class WallGeometry:
    """A wall plane ``normal · x = offset`` (task frame) and the load's bumper that touches it.

    The bumper is a sphere of `bumper_radius_m` fixed to the load whose outermost point is
    `contact_point_in_load`: one contact point, as a rounded nub on the box face gives (a flat
    face on a flat wall touches at its four corners, and with friction it rocks from corner to
    corner while it slides).
    """

    normal_in_task: FloatArray
    offset_m: float
    contact_point_in_load: FloatArray
    bumper_radius_m: float = 0.01


@dataclass(frozen=True)
class SceneSpec:
    """Everything the scene needs.

    Attributes
    ----------
    robots
        Robot names, one per arm, in arm order.
    arm_names
        Arm names (MuJoCo prefixes).
    bases_in_task
        True base frames.
    grapples_in_load
        True grapple frames G_i in the load frame (the hand frames when grasped).
    load_in_task
        Initial load frame.
    box_half_size_m
        Half sizes of the box [m] (load axes).
    mass_kg, com_in_load, inertia_in_load
        True inertial parameters.
    grasp
        Grasp and contact parameters.
    wall
        The wall, or None.
    q_initial
        Initial joint positions per arm (the hands at their grapples) [rad].
    table
        Whether the box starts on a table (a static slab under it, friction `Grasp.friction`):
        a palm grasp squeezes first and then lifts, as a box is picked up.
    """

    robots: tuple[str, ...]
    arm_names: tuple[str, ...]
    bases_in_task: tuple[Pose, ...]
    grapples_in_load: tuple[Pose, ...]
    load_in_task: Pose
    box_half_size_m: FloatArray
    mass_kg: float
    com_in_load: FloatArray
    inertia_in_load: FloatArray
    grasp: Grasp
    wall: WallGeometry | None
    q_initial: tuple[FloatArray, ...]
    table: bool = False


def _capsules(body: Any, child_positions: list[FloatArray]) -> None:
    """Visual-only capsules from a body's origin to each child body's origin."""
    for end in child_positions:
        if float(np.linalg.norm(end)) < 1e-3:
            continue
        body.add_geom(
            type=_mj().mjtGeom.mjGEOM_CAPSULE,
            fromto=[0.0, 0.0, 0.0, *[float(v) for v in end]],
            size=[0.03, 0.0, 0.0],
            contype=0,
            conaffinity=0,
            density=0.0,
            rgba=[0.6, 0.65, 0.7, 1.0],
        )


NOSLIP_ITERATIONS = 20
"""Iterations of MuJoCo's noslip solver (a post-pass on the friction rows, see `build_model`)."""


def build_model(scene: SceneSpec) -> Any:
    """Compile the scene into an ``mujoco.MjModel`` (see the module docstring)."""
    mujoco = _mj()
    spec = mujoco.MjSpec()
    spec.option.timestep = 1e-3
    spec.option.gravity = [0.0, 0.0, -9.81]
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.jacobian = mujoco.mjtJacobian.mjJAC_DENSE
    spec.option.impratio = 10.0
    # MuJoCo's soft friction lets a loaded contact creep at a small steady rate (≈ 0.25 mm/s
    # on the palms under the box's weight); the noslip post-pass removes that drift
    spec.option.noslip_iterations = NOSLIP_ITERATIONS
    world = spec.worldbody
    world.add_light(pos=[0.0, 0.0, 3.0], dir=[0.0, 0.0, -1.0])
    world.add_geom(
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[2.0, 2.0, 0.01],
        rgba=[0.9, 0.9, 0.9, 1.0],
        contype=0,
        conaffinity=0,
    )
    for robot, arm, base in zip(scene.robots, scene.arm_names, scene.bases_in_task, strict=True):
        child = mujoco.MjSpec.from_string(prepared_urdf(robot))
        for body in child.bodies:
            positions = [np.array(c.pos, dtype=float) for c in body.bodies]
            _capsules(body, positions)
        world.add_geom(  # a pedestal under the base, drawn only
            type=mujoco.mjtGeom.mjGEOM_CYLINDER,
            fromto=[
                *[float(v) for v in base.position],
                float(base.position[0]),
                float(base.position[1]),
                0.0,
            ],
            size=[0.08, 0.0, 0.0],
            contype=0,
            conaffinity=0,
            rgba=[0.35, 0.35, 0.4, 1.0],
        )
        frame = world.add_frame(pos=[float(v) for v in base.position], quat=wxyz(base.rotation))
        spec.attach(child, prefix=f"{arm}/", frame=frame)
        model = ArmModel(robot)
        tool = model.tool_in_flange()
        flange = spec.body(f"{arm}/{model.spec.flange_link}")
        hand = flange.add_body(
            name=f"{arm}/hand", pos=[float(v) for v in tool.position], quat=wxyz(tool.rotation)
        )
        hand.add_site(name=f"{arm}/ft", size=[0.01, 0.01, 0.01])
        if scene.grasp.kind == "palm":
            half = PAD_HALF_SIZE_M
            hand.add_geom(
                name=f"{arm}/pad",
                type=mujoco.mjtGeom.mjGEOM_BOX,
                size=list(half),
                pos=[0.0, 0.0, -half[2]],
                density=0.0,
                friction=[scene.grasp.friction, 0.005, 0.0001],
                condim=4,
                contype=1,
                conaffinity=1,
                rgba=[0.2, 0.3, 0.8, 1.0],
            )
        spec.add_sensor(
            name=f"{arm}/force",
            type=mujoco.mjtSensor.mjSENS_FORCE,
            objtype=mujoco.mjtObj.mjOBJ_SITE,
            objname=f"{arm}/ft",
        )
        spec.add_sensor(
            name=f"{arm}/torque",
            type=mujoco.mjtSensor.mjSENS_TORQUE,
            objtype=mujoco.mjtObj.mjOBJ_SITE,
            objname=f"{arm}/ft",
        )
    load_pose = scene.load_in_task
    load = world.add_body(
        name="load",
        pos=[float(v) for v in load_pose.position],
        quat=wxyz(load_pose.rotation),
        mass=float(scene.mass_kg),
        ipos=[float(v) for v in scene.com_in_load],
        fullinertia=[
            float(scene.inertia_in_load[0, 0]),
            float(scene.inertia_in_load[1, 1]),
            float(scene.inertia_in_load[2, 2]),
            float(scene.inertia_in_load[0, 1]),
            float(scene.inertia_in_load[0, 2]),
            float(scene.inertia_in_load[1, 2]),
        ],
        explicitinertial=True,
    )
    load.add_freejoint(name="load")
    load.add_geom(
        name="load",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[float(v) for v in scene.box_half_size_m],
        density=0.0,
        # MuJoCo takes the larger of two geoms' friction: the box has none of its own, so each
        # contact has its partner's (pad, wall, table)
        friction=[0.0, 0.0, 0.0],
        condim=3,
        contype=1,
        conaffinity=1,
        rgba=[0.85, 0.55, 0.2, 1.0],
    )
    if scene.wall is not None:
        normal_in_load = load_pose.rotation.T @ np.asarray(scene.wall.normal_in_task, dtype=float)
        radius = scene.wall.bumper_radius_m
        load.add_geom(
            name="bumper",
            type=mujoco.mjtGeom.mjGEOM_SPHERE,
            size=[radius, 0.0, 0.0],
            pos=[float(v) for v in scene.wall.contact_point_in_load - radius * normal_in_load],
            density=0.0,
            friction=[0.0, 0.0, 0.0],
            condim=3,
            contype=1,
            conaffinity=1,
            rgba=[0.3, 0.3, 0.3, 1.0],
        )
        # a plane: one-sided, its z axis (the outward normal) pointing back at the load
        normal = np.asarray(scene.wall.normal_in_task, dtype=float)
        centre = scene.wall.offset_m * normal
        centre = centre + (load_pose.position - normal * (normal @ load_pose.position))
        outward = _frame_with_x(-normal)
        world.add_geom(
            name="wall",
            type=mujoco.mjtGeom.mjGEOM_PLANE,
            size=[0.6, 0.6, 0.01],
            pos=[float(v) for v in centre],
            quat=wxyz(np.column_stack([outward[:, 1], outward[:, 2], outward[:, 0]])),
            friction=[scene.grasp.wall_friction, 0.005, 0.0001],
            condim=3,
            contype=1,
            conaffinity=1,
            rgba=[0.5, 0.5, 0.55, 0.6],
        )
    if scene.table:
        top = load_pose.transform_point(np.array([0.0, 0.0, -scene.box_half_size_m[2]]))
        world.add_geom(
            name="table",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[0.1, 0.05, 0.01],
            pos=[float(top[0]), float(top[1]), float(top[2]) - 0.01],
            friction=[scene.grasp.friction, 0.005, 0.0001],
            condim=3,
            contype=1,
            conaffinity=1,
            rgba=[0.4, 0.3, 0.2, 1.0],
        )
    if scene.grasp.kind == "weld":
        for arm, grapple in zip(scene.arm_names, scene.grapples_in_load, strict=True):
            load_in_hand = grapple.inverse()
            spec.add_equality(
                name=f"{arm}/grasp",
                type=mujoco.mjtEq.mjEQ_WELD,
                objtype=mujoco.mjtObj.mjOBJ_BODY,
                name1=f"{arm}/hand",
                name2="load",
                data=[
                    0.0,
                    0.0,
                    0.0,  # anchor: the hand origin (= the grapple when grasped)
                    *[float(v) for v in load_in_hand.position],
                    *wxyz(load_in_hand.rotation),
                    1.0,
                    0.0,
                ],
                solref=[scene.grasp.weld_time_constant_s, 1.0],
            )
    return spec.compile()


def _frame_with_x(axis: FloatArray) -> FloatArray:
    """A rotation whose x axis is `axis` (unit)."""
    x = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    helper = np.array([0.0, 0.0, 1.0]) if abs(x[2]) < 0.9 else np.array([0.0, 1.0, 0.0])
    y = np.cross(helper, x)
    y /= np.linalg.norm(y)
    return np.column_stack([x, y, np.cross(x, y)])
