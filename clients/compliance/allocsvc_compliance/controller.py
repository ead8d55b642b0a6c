"""The coordinator: nominal commands from the service, internal and external active compliance.

Every control tick (1 kHz) it reads the n robot states, and every `query_every` ticks it queries
the service (the *query ticks*):

1. ``solve`` — one batch, sent without waiting: the nominal wrenches φ_nom for the planned
   load state two query periods ahead (with the scenario's limits, e.g. friction, so it may
   squeeze), plus a closed-form item with ``return_distribution`` for D at the commanded load
   pose of the next query tick. It is collected one period later, when both are first needed
   (the plan is known ahead), so the loop never waits for solve. φ_nom is interpolated
   linearly between knots, and from D the counter-active projector P⁻ = I − D (DᵀCD)⁻¹ DᵀC is
   built — refreshed every query period as the load moves and turns.
2. ``decompose`` — the measured wrenches (wrist sensors, negated and turned into task axes with
   the *modelled* base frames) split physically relative to φ_nom; on query ticks the service's
   counter-active part φ⁻ is what the law uses, in between P⁻ (φ_meas − φ_nom).

Internal compliance (paper § V, Mason's methods), per arm i, task axes at the grapple origin,
W = diag(k_t I₃, k_r I₃) the grasp stiffness:

- generalized damper (rate-servoed, the default): ẋ_i = −K_d⁻¹ φ⁻_i with K_d = τ W;
- generalized spring (position-servoed): Δx_i = −K⁻¹ φ⁻_i with K = W / g, executed by a servo
  with time constant τ_s: d(Δx_i)/dt = (−K⁻¹ φ⁻_i − Δx_i) / τ_s.

With K_d ∝ W, ẋ ∈ W⁻¹ null B: the correction changes no net wrench on the load (B W ẋ ∝ B φ⁻ = 0)
and every counter-active mode decays with the one time constant τ. The damper drives φ⁻ to zero
(integral action); the spring leaves φ⁻₀ / (1 + g).

External compliance (``wall``): Mason's hybrid law at load level — along the wall normal n the
commanded load position moves by a generalized damper, ṡ = (F_c − F̂) / b_e, with F̂ = n·(Σ f_i +
m g − m a_c) from the same sensed wrenches; the other five directions follow the plan. The
resulting load command is mapped to the n effectors by eq. 2, and the commanded contact force
enters solve as ``task_wrench`` (feed-forward).

Every hand command is eq. 2 with the modelled frames, H_i = Base_i⁻¹ · L · G_i, moved by the
feed-forward W⁻¹ φ_nom,i (so the grasp springs carry the nominal wrench) plus the compliance
correction, in motion mode in all six directions. With ``nominal_source`` ``plan`` (the MuJoCo
world) the service computes eq. 2 and φ_nom once for the whole run (``plan``), and the wall's
force loop and the compliance correction add on top of the interpolated plan; φ_nom is then the
hands' commanded wrench (``wrench`` feed-forward) around that pose.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .effector import EffectorCommand, EffectorState
from .nominal_plan import PLAN_RATE_HZ, PLAN_TIMEOUT_S, NominalPlan
from .scenarios import GRAVITY_IN_TASK, Scenario
from .service_client import PendingQuery, ServiceClient
from .spatial import FloatArray, Pose, cross3, rotation_from_rotvec, rotvec_from_rotation
from .trajectory import LoadSample
from .wire import (
    arm_wrenches,
    counteractive_projector,
    decompose_request,
    distribution,
    distribution_request,
    plan_request,
    solve_request,
)

LAWS: tuple[str, ...] = ("damper", "spring")
FEEDFORWARDS: tuple[str, ...] = ("pose", "wrench")
NOMINAL_SOURCES: tuple[str, ...] = ("solve", "plan")


@dataclass(frozen=True)
class ControlOptions:
    """Gains and rates of the coordinator.

    Attributes
    ----------
    dt_s
        Control period [s] (the simulation's step too).
    query_every
        Ticks between service queries (10 → 100 Hz at 1 kHz).
    internal_compliance
        False: pure position control with the nominal feed-forward (the baseline).
    law
        ``damper`` or ``spring`` (see the module docstring).
    damper_time_constant_s
        τ of the damper law: K_d = τ W [s].
    spring_gain
        g of the spring law: K = W / g [-].
    spring_servo_time_s
        τ_s of the position servo executing the spring law [s].
    wall_damping_ns_per_m
        b_e of the external generalized damper [N s/m].
    wall_filter_time_s
        Time constant of the first-order filter on the contact-force estimate [s]: the sensed
        wrenches also carry the load's unplanned inertial forces (the grasp-spring modes).
    feedforward
        How φ_nom reaches the hands: ``pose`` — the reference pose moves by W⁻¹ φ_nom so the
        grasp springs carry it (ideal effectors, motion mode); ``wrench`` — φ_nom is the hand's
        commanded wrench, executed by a torque-controlled arm (τ = g + Jᵀ w + impedance) in
        compliance mode around the eq. 2 pose (the MuJoCo world).
    hand_stiffness, hand_damping
        The Cartesian impedance commanded in ``wrench`` mode, per base-axis direction
        [N/m ×3, N m/rad ×3], [N s/m ×3, N m s/rad ×3].
    start_blend_s
        Bumpless start [s]: when `Coordinator.initial_commands` gets the measured states, every
        hand's first reference is its measured pose, and the difference to the plan's fades
        out over this time (`start_blend`); 0: the first reference is the plan's.
    nominal_source
        ``solve`` — φ_nom from a solve per query tick (knots two periods ahead), the hands'
        motion by eq. 2 here; ``plan`` — one ``plan`` query before the loop gives both, the
        hands' motion (eq. 2, the service's) and φ_nom for the whole run at `PLAN_RATE_HZ`,
        interpolated every tick (`NominalPlan`); the query ticks then ask solve only for D.
    """

    dt_s: float = 1e-3
    query_every: int = 10
    internal_compliance: bool = True
    law: str = "damper"
    damper_time_constant_s: float = 0.007
    spring_gain: float = 200.0
    spring_servo_time_s: float = 1.0
    wall_damping_ns_per_m: float = 1500.0
    wall_filter_time_s: float = 0.01
    feedforward: str = "pose"
    hand_stiffness: tuple[float, ...] = (0.0,) * 6
    hand_damping: tuple[float, ...] = (0.0,) * 6
    start_blend_s: float = 0.0
    nominal_source: str = "solve"

    def gains(self) -> dict[str, Any]:
        """The gains for the report, with units."""
        return {
            "law": self.law if self.internal_compliance else "none (position control)",
            "damper_time_constant_s": self.damper_time_constant_s,
            "damper_K_d": "tau * W (W = grasp stiffness diag(k_t I3, k_r I3))",
            "spring_gain": self.spring_gain,
            "spring_K": "W / spring_gain",
            "spring_servo_time_s": self.spring_servo_time_s,
            "wall_damping_ns_per_m": self.wall_damping_ns_per_m,
            "wall_filter_time_s": self.wall_filter_time_s,
            "feedforward": self.feedforward,
            "hand_stiffness": list(self.hand_stiffness),
            "hand_damping": list(self.hand_damping),
            "start_blend_s": self.start_blend_s,
            "nominal_source": self.nominal_source,
            "plan_rate_hz": PLAN_RATE_HZ if self.nominal_source == "plan" else None,
        }


def start_blend(time_s: float, blend_s: float) -> tuple[float, float, float]:
    """The weight of the start offset at `time_s` and its first two time derivatives.

    1 − (10 s³ − 15 s⁴ + 6 s⁵), s = t / `blend_s`: from 1 to 0 with zero rate and zero
    acceleration at both ends, so the blend itself adds no jump to the hands' references.
    """
    if blend_s <= 0.0 or time_s >= blend_s:
        return 0.0, 0.0, 0.0
    s = max(time_s, 0.0) / blend_s
    weight = 1.0 - s**3 * (10.0 - 15.0 * s + 6.0 * s**2)
    rate = -30.0 * s**2 * (1.0 - s) ** 2 / blend_s
    acceleration = -60.0 * s * (1.0 - s) * (1.0 - 2.0 * s) / blend_s**2
    return weight, rate, acceleration


@dataclass
class QueryRecord:
    """What one query tick produced, for the report.

    Attributes
    ----------
    time_s
        Tick time [s].
    counteractive
        (n, 6) φ⁻ from the service (the controller's view: sensed wrenches, modelled geometry).
    counteractive_true
        (n, 6) φ⁻ from the service for the ground truth, when the simulation sent one.
    projector_difference_fresh
        max |φ⁻_service − P⁻ (φ_meas − φ_nom)| with this tick's D [N, N m] (round-off: checks
        that the local projector is the service's split).
    projector_difference_stale
        The same with the D of the previous query tick [N, N m] (what the ticks in between
        lose by not querying).
    """

    time_s: float
    counteractive: FloatArray
    counteractive_true: FloatArray | None
    projector_difference_fresh: float
    projector_difference_stale: float


@dataclass(frozen=True)
class _TickInFlight:
    """A tick between `Coordinator.begin_update` and `Coordinator.finish_update`."""

    time_s: float
    measured: FloatArray
    nominal: FloatArray
    pending: PendingQuery | None
    truth: dict[str, Any] | None
    cached_projector: FloatArray | None


@dataclass
class Coordinator:
    """The control law of the module docstring for one scenario (see `update`)."""

    scenario: Scenario
    client: ServiceClient
    options: ControlOptions = field(default_factory=ControlOptions)

    def __post_init__(self) -> None:
        n = self.scenario.arm_count
        self.stiffness_diagonal = self.scenario.grasp.stiffness_diagonal()
        self.cost_matrix = np.diag(np.tile(np.broadcast_to(self.scenario.cost_diagonal, (6,)), n))
        self.correction = np.zeros((n, 6))
        self.correction_rate = np.zeros((n, 6))
        self.wall_offset_m = 0.0
        self.wall_rate_m_per_s = 0.0
        self.knots: list[tuple[float, FloatArray]] = []
        self._pending_nominal: tuple[int, list[float], PendingQuery] | None = None
        self._in_flight: _TickInFlight | None = None
        self._pending_plan: PendingQuery | None = None
        self._pending_truth: tuple[QueryRecord, PendingQuery] | None = None
        self._bases_inverse = [base.inverse() for base in self.scenario.bases_model_in_task]
        self._hand_stiffness = np.array(self.options.hand_stiffness, dtype=float)
        self._hand_damping = np.array(self.options.hand_damping, dtype=float)
        self._hand_stiffness.flags.writeable = False  # shared by every command
        self._hand_damping.flags.writeable = False
        self.projector: FloatArray | None = None
        self.records: list[QueryRecord] = []
        self.contact_force_estimate_n = 0.0
        self.counteractive_local = np.zeros((n, 6))
        self._seq = 0
        self._sample_cache: dict[tuple[float, float], LoadSample] = {}
        self.arm_robots: list[dict[str, Any]] | None = None
        """Wire ``robot`` objects of the arms (set by a world with robot models before each
        query tick): the nominal solve then returns joint torques within the effort limits."""
        self.planned_effort_ratio: list[float] = [0.0] * n
        self.plan: NominalPlan | None = None
        """The run's nominal plan (``nominal_source`` ``plan``, from `initial_commands`)."""
        self.start_offset = np.zeros((n, 6))
        """Per arm, measured hand pose ⊖ the plan's first reference, base axes ([m], [rad]),
        faded out by `start_blend` (set by `initial_commands` from the measured states)."""

    # -- the plan, shifted by external compliance ----------------------------------------------

    def commanded_sample(self, time_s: float) -> LoadSample:
        """The commanded load state: the plan, moved along the wall normal by the force loop."""
        key = (time_s, self.wall_offset_m)
        cached = self._sample_cache.get(key)
        if cached is not None:
            return cached
        sample = self.scenario.trajectory.sample(time_s)
        if self.scenario.wall is not None:
            sample = sample.shifted(self.wall_offset_m * self.scenario.wall.normal_in_task)
        if len(self._sample_cache) > 8:
            self._sample_cache.clear()
        self._sample_cache[key] = sample
        return sample

    # -- measurements --------------------------------------------------------------------------

    def measured_wrenches(self, states: list[EffectorState]) -> FloatArray:
        """(n, 6) φ_meas in solve's convention from the wrist sensors and the *modelled* bases.

        The sensor reads the load's wrench on the hand in hand axes; the arm's wrench on the load
        is its negative, turned into task axes by R_base,model · R_hand (the hand in its base is
        known exactly; the base in the task frame only as modelled). The hand origin is taken for
        the grapple origin (the grasp transform R_i is the identity).
        """
        rows = []
        for base, state in zip(self.scenario.bases_model_in_task, states, strict=True):
            rotation = base.rotation @ state.hand_in_base.rotation
            rows.append(
                -np.concatenate(
                    [rotation @ state.sensor_in_hand[:3], rotation @ state.sensor_in_hand[3:]]
                )
            )
        return np.array(rows)

    def nominal(self, time_s: float) -> tuple[FloatArray, FloatArray]:
        """φ_nom (n, 6) at `time_s` and its rate [N/s, N m/s], by linear interpolation of knots
        (or of the plan's samples)."""
        if self.plan is not None:
            return self.plan.wrench(time_s)
        segment = next(
            (i for i in range(1, len(self.knots)) if time_s <= self.knots[i][0] + 1e-12), None
        )
        if segment is None:
            raise RuntimeError(f"no nominal knot covers t = {time_s:g} s")
        (t_a, phi_a), (t_b, phi_b) = self.knots[segment - 1], self.knots[segment]
        rate = (phi_b - phi_a) / (t_b - t_a)
        return phi_a + (time_s - t_a) * rate, rate

    # -- service queries -----------------------------------------------------------------------

    def _nominal_requests(
        self, tick: int, knot_times: list[float], pose_time_s: float
    ) -> list[Any]:
        requests: list[Any] = [
            solve_request(
                self.scenario, self.commanded_sample(t), f"nominal-{tick}-{j}", self.arm_robots
            )
            for j, t in enumerate(knot_times)
        ]
        requests.append(
            distribution_request(
                self.scenario, self.commanded_sample(pose_time_s).load_in_task, f"D-{tick}"
            )
        )
        return requests

    def _absorb_nominal(self, knot_times: list[float], replies: list[Any]) -> None:
        for t, reply in zip(knot_times, replies[:-1], strict=True):
            self.knots.append((t, arm_wrenches(reply, self.scenario.arm_names)))
            for arm in reply["arms"]:
                ratio = arm.get("effort_ratio")
                if ratio is not None:
                    i = self.scenario.arm_names.index(arm["name"])
                    self.planned_effort_ratio[i] = max(self.planned_effort_ratio[i], float(ratio))
        del self.knots[:-3]
        self.projector = counteractive_projector(
            distribution(replies[-1], self.scenario.arm_count), self.cost_matrix
        )

    def _issue_nominal(self, tick: int) -> None:
        """Ask for the knot two query periods ahead and for D at the pose of the next query tick.

        The reply is collected one query period later (`_collect_nominal`), when both are first
        needed, so the service computes while the loop runs: the loop never waits for solve.
        """
        period = self.options.query_every
        dt = self.options.dt_s
        knot_times = [] if self.plan is not None else [(tick + 2 * period) * dt]
        pending = self.client.query_async(
            "solve", self._nominal_requests(tick, knot_times, (tick + period) * dt)
        )
        self._pending_nominal = (tick + period, knot_times, pending)

    def _collect_nominal(self, tick: int) -> None:
        if self._pending_nominal is None or self._pending_nominal[0] != tick:
            return
        _, knot_times, pending = self._pending_nominal
        self._pending_nominal = None
        self._absorb_nominal(knot_times, pending.result())

    def _send_split(
        self, tick: int, time_s: float, measured: FloatArray, nominal: FloatArray
    ) -> PendingQuery:
        s = self.scenario
        request = decompose_request(
            s.arm_names,
            s.grapples_model_in_load,
            s.cost_diagonal,
            s.load_assumed.com_in_load,
            self.commanded_sample(time_s).load_in_task,
            measured,
            nominal,
            f"split-{tick}",
        )
        return self.client.query_async("decompose", [request])

    def _absorb_split(
        self,
        time_s: float,
        measured: FloatArray,
        nominal: FloatArray,
        pending: PendingQuery,
        truth: dict[str, Any] | None,
        cached_projector: FloatArray | None,
    ) -> FloatArray:
        """The service's split of this query tick, recorded; the ground truth's split is asked
        for now and collected at the next query tick (`collect_truth`): the report's, never the
        control's, so the loop does not wait for it."""
        s = self.scenario
        counteractive = arm_wrenches(pending.result()[0], s.arm_names, "counteractive")
        fresh = self._local_split(measured, nominal, self.projector)
        stale = self._local_split(measured, nominal, cached_projector)
        record = QueryRecord(
            time_s,
            counteractive,
            None,
            float(np.max(np.abs(fresh - counteractive))),
            float(np.max(np.abs(stale - counteractive))),
        )
        self.records.append(record)
        if truth is not None:
            self._pending_truth = (record, self.client.query_async("decompose", [truth]))
        return counteractive

    def collect_truth(self) -> None:
        """Wait for the last ground-truth split asked for and put it in its `QueryRecord` (the
        loops call it at the end of a run; the next query tick calls it otherwise)."""
        if self._pending_truth is None:
            return
        record, pending = self._pending_truth
        self._pending_truth = None
        reply = pending.result()[0]
        record.counteractive_true = arm_wrenches(reply, self.scenario.arm_names, "counteractive")

    def _local_split(
        self, measured: FloatArray, nominal: FloatArray, projector: FloatArray | None
    ) -> FloatArray:
        assert projector is not None, "no D yet: initial_commands() queries it"
        n = self.scenario.arm_count
        return (projector @ (measured - nominal).reshape(6 * n)).reshape(n, 6)

    def is_query_tick(self, tick: int) -> bool:
        """Whether `tick` queries the service."""
        return tick % self.options.query_every == 0

    # -- one tick ------------------------------------------------------------------------------

    def update(
        self,
        tick: int,
        states: list[EffectorState],
        truth_request: dict[str, Any] | None = None,
    ) -> list[EffectorCommand]:
        """Read the states of tick `tick`, return the commands for the next tick.

        Parameters
        ----------
        tick
            Tick number k (time k · dt).
        states
            The robots' states, in arm order.
        truth_request
            On query ticks, an optional ground-truth decompose item (built by the simulation),
            sent once the controller's split is back and collected at the next query tick
            (`collect_truth`); its split is recorded, never used for control.
        """
        self.begin_update(tick, states, truth_request)
        return self.finish_update()

    def begin_update(
        self,
        tick: int,
        states: list[EffectorState],
        truth_request: dict[str, Any] | None = None,
    ) -> None:
        """The first half of `update`: read the states and, on a query tick, send the queries.

        `finish_update` then waits for the split and returns the commands. A loop whose
        commands take effect later (a command path with delay) does its own work in between,
        while the service computes; the result is the same as `update`'s, bit for bit.
        """
        if self._in_flight is not None:
            raise RuntimeError("begin_update() twice without finish_update()")
        time_s = tick * self.options.dt_s
        measured = self.measured_wrenches(states)
        pending = None
        cached = self.projector
        if self.is_query_tick(tick):
            self.collect_truth()
            self._collect_nominal(tick)
            self._issue_nominal(tick)
            nominal, _ = self.nominal(time_s)
            pending = self._send_split(tick, time_s, measured, nominal)
        else:
            nominal, _ = self.nominal(time_s)
        self._in_flight = _TickInFlight(time_s, measured, nominal, pending, truth_request, cached)

    def finish_update(self) -> list[EffectorCommand]:
        """The second half of `update` (see `begin_update`): the commands for the next tick."""
        tick = self._in_flight
        if tick is None:
            raise RuntimeError("finish_update() without begin_update()")
        self._in_flight = None
        dt = self.options.dt_s
        if tick.pending is not None:
            counteractive = self._absorb_split(
                tick.time_s,
                tick.measured,
                tick.nominal,
                tick.pending,
                tick.truth,
                tick.cached_projector,
            )
        else:
            counteractive = self._local_split(tick.measured, tick.nominal, self.projector)
        self.counteractive_local = counteractive
        self._internal_compliance(counteractive, dt)
        self._external_compliance(tick.measured, tick.time_s, dt)
        return self.commands(tick.time_s + dt)

    def _internal_compliance(self, counteractive: FloatArray, dt: float) -> None:
        if not self.options.internal_compliance:
            return
        compliance = counteractive / self.stiffness_diagonal  # W⁻¹ φ⁻, [m], [rad]
        if self.options.law == "damper":
            self.correction_rate = -compliance / self.options.damper_time_constant_s
        else:
            target = -self.options.spring_gain * compliance
            self.correction_rate = (target - self.correction) / self.options.spring_servo_time_s
        self.correction = self.correction + dt * self.correction_rate

    def _external_compliance(self, measured: FloatArray, time_s: float, dt: float) -> None:
        wall = self.scenario.wall
        if wall is None:
            return
        load = self.scenario.load_assumed
        _, com_acceleration = self.commanded_sample(time_s).com_motion(load.com_in_load)
        on_environment = measured[:, :3].sum(axis=0) + load.mass_kg * (
            GRAVITY_IN_TASK - com_acceleration
        )
        raw_n = float(wall.normal_in_task @ on_environment)
        blend = dt / (self.options.wall_filter_time_s + dt)
        self.contact_force_estimate_n += blend * (raw_n - self.contact_force_estimate_n)
        error_n = self.scenario.contact_force_n - self.contact_force_estimate_n
        self.wall_rate_m_per_s = error_n / self.options.wall_damping_ns_per_m
        self.wall_offset_m += dt * self.wall_rate_m_per_s

    def commands(self, time_s: float) -> list[EffectorCommand]:
        """Motion commands for `time_s`: eq. 2 with the model, + feed-forward, + compliance."""
        s = self.scenario
        sample = self.commanded_sample(time_s)
        nominal, nominal_rate = self.nominal(time_s)
        by_wrench = self.options.feedforward == "wrench"
        if by_wrench:
            offset, offset_rate = self.correction, self.correction_rate
        else:
            offset = nominal / self.stiffness_diagonal + self.correction
            offset_rate = nominal_rate / self.stiffness_diagonal + self.correction_rate
        load = sample.load_in_task
        wall_velocity = (
            self.wall_rate_m_per_s * s.wall.normal_in_task if s.wall is not None else np.zeros(3)
        )
        wall_shift = (
            self.wall_offset_m * s.wall.normal_in_task if s.wall is not None else np.zeros(3)
        )
        planned = self.plan.hands(time_s) if self.plan is not None else None
        weight, weight_rate, weight_acceleration = start_blend(time_s, self.options.start_blend_s)
        commands = []
        self._seq += 1
        for i, (name, base, base_inverse, grapple) in enumerate(
            zip(
                s.arm_names,
                s.bases_model_in_task,
                self._bases_inverse,
                s.grapples_model_in_load,
                strict=True,
            )
        ):
            rt = base.rotation.T
            if planned is not None:  # the service's eq. 2, + the wall loop's shift
                # in the base frame at once: p = p_plan + Rᵀ(shift + δp), R = Rᵀ exp(δθ) R R_plan
                hand_planned, twist_planned, acceleration_in_base = planned[i]
                twist_in_base = twist_planned + np.concatenate(
                    [rt @ (wall_velocity + offset_rate[i, :3]), rt @ offset_rate[i, 3:]]
                )
                hand_in_base = Pose(
                    hand_planned.position + rt @ (wall_shift + offset[i, :3]),
                    rt
                    @ rotation_from_rotvec(offset[i, 3:])
                    @ base.rotation
                    @ hand_planned.rotation,
                )
            else:
                grapple_in_task = load @ grapple
                lever = grapple_in_task.position - load.position
                linear = (
                    sample.velocity_in_task
                    + cross3(sample.angular_velocity_in_task, lever)
                    + wall_velocity
                    + offset_rate[i, :3]
                )
                angular = sample.angular_velocity_in_task + offset_rate[i, 3:]
                twist_in_base = np.concatenate([rt @ linear, rt @ angular])
                omega = sample.angular_velocity_in_task
                linear_acceleration = (
                    sample.acceleration_in_task
                    + cross3(sample.angular_acceleration_in_task, lever)
                    + cross3(omega, cross3(omega, lever))
                )
                acceleration_in_base = np.concatenate(
                    [rt @ linear_acceleration, rt @ sample.angular_acceleration_in_task]
                )
                hand_in_task = Pose(
                    grapple_in_task.position + offset[i, :3],
                    rotation_from_rotvec(offset[i, 3:]) @ grapple_in_task.rotation,
                )
                hand_in_base = base_inverse @ hand_in_task
            if weight > 0.0:  # bumpless start: from the measured pose to the plan's
                start = self.start_offset[i]
                hand_in_base = Pose(
                    hand_in_base.position + weight * start[:3],
                    rotation_from_rotvec(weight * start[3:]) @ hand_in_base.rotation,
                )
                twist_in_base = twist_in_base + weight_rate * start
                acceleration_in_base = acceleration_in_base + weight_acceleration * start
            executed: dict[str, Any] = {}
            if by_wrench:  # φ_nom as the hand's wrench, around the pose by the impedance
                executed = {
                    "wrench_in_base": np.concatenate([rt @ nominal[i, :3], rt @ nominal[i, 3:]]),
                    "stiffness": self._hand_stiffness,
                    "damping": self._hand_damping,
                }
            command = EffectorCommand(
                robot=name,
                seq=self._seq,
                time_s=time_s,
                modes=("compliance" if by_wrench else "motion",) * 6,
                hand_in_base=hand_in_base,
                twist_in_base=twist_in_base,
                acceleration_in_base=acceleration_in_base,
                **executed,
            )
            commands.append(command)
        return commands

    def send_plan(self, until_s: float) -> None:
        """Send the run's ``plan`` query (to `until_s` [s], with `arm_robots`) without waiting.

        `initial_commands` collects it: a world that knows its arms' initial joint states
        before it has built the rest of its scene sends it first, and the service plans while
        the scene is built.
        """
        horizon = max(until_s, 0.0) + 2 * self.options.query_every * self.options.dt_s
        self._pending_plan = self.client.query_async(
            "plan",
            plan_request(self.scenario, PLAN_RATE_HZ, horizon, "plan", self.arm_robots),
            PLAN_TIMEOUT_S,
        )

    def initial_commands(
        self, states: list[EffectorState] | None = None, until_s: float = 0.0
    ) -> list[EffectorCommand]:
        """Commands for t = 0, after one blocking solve for the first two knots and D at t = 0
        (``nominal_source`` ``plan``: after the run's plan, to `until_s` [s], and D; the plan
        `send_plan` sent earlier, if it did).

        With the measured `states` and `ControlOptions.start_blend_s` > 0 the start is bumpless:
        every hand's first reference is where its encoders say it is (a real arm does not jump
        to a reference its calibration errors put elsewhere), and the plan takes over smoothly.
        """
        knot_times = [0.0, self.options.query_every * self.options.dt_s]
        if self.options.nominal_source == "plan":
            if self._pending_plan is None:
                self.send_plan(until_s)
            assert self._pending_plan is not None
            reply = self._pending_plan.result()
            self._pending_plan = None
            self.plan = NominalPlan(reply, self.scenario.arm_names)
            self.planned_effort_ratio = [float(r) for r in self.plan.effort_ratio]
            knot_times = []
        self._absorb_nominal(
            knot_times, self.client.query("solve", self._nominal_requests(-1, knot_times, 0.0))
        )
        self.start_offset = np.zeros((self.scenario.arm_count, 6))
        if states is not None and self.options.start_blend_s > 0.0:
            for i, (state, planned) in enumerate(zip(states, self.commands(0.0), strict=True)):
                measured, reference = state.hand_in_base, planned.hand_in_base
                self.start_offset[i, :3] = measured.position - reference.position
                self.start_offset[i, 3:] = rotvec_from_rotation(
                    measured.rotation @ reference.rotation.T
                )
        return self.commands(0.0)
