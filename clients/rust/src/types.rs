//! Typed requests and replies of the wire contract v1 (the JSON Schemas in `schemas/`).
//!
//! Requests serialise only the fields that are set: the service rejects unknown fields, and an
//! omitted field takes the documented default. Replies are open: unknown fields are ignored, and
//! fields a reply may lack are `Option`s. Units follow the schemas: SI, task axes unless a field
//! says otherwise; wrenches are `[force; torque]`, quaternions `[x, y, z, w]`.
//!
//! Every struct and enum is `#[non_exhaustive]`, so that a later schema version can add a field
//! or a value without breaking code that uses this one: build a request with its constructor
//! (`SolveRequest::new`, `Load::new`, `Arm::at`, ...) or `Default::default()`, then set fields.

use std::fmt;

use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// A 3-vector [m], [N], [N m], [m/s] … as the field says.
pub type Vec3 = [f64; 3];
/// A unit quaternion `[x, y, z, w]`.
pub type Quaternion = [f64; 4];
/// A 3×3 matrix as rows.
pub type Matrix3 = [[f64; 3]; 3];
/// Three component bounds `[x, y, z]`; `None` is unbounded.
pub type Bound3 = [Option<f64>; 3];

/// A request or reply id: a string or an integer, echoed by the service.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq, Eq, Hash)]
#[serde(untagged)]
#[non_exhaustive]
pub enum RequestId {
    /// An integer id.
    Int(i64),
    /// A string id.
    Str(String),
}

impl From<&str> for RequestId {
    fn from(s: &str) -> Self {
        RequestId::Str(s.to_owned())
    }
}

impl From<String> for RequestId {
    fn from(s: String) -> Self {
        RequestId::Str(s)
    }
}

impl From<i64> for RequestId {
    fn from(i: i64) -> Self {
        RequestId::Int(i)
    }
}

/// A frame's pose: position [m] and orientation; omitted parts are zero / identity.
#[derive(Serialize, Deserialize, Debug, Clone, Default, PartialEq)]
#[non_exhaustive]
pub struct Pose {
    /// Origin of the frame [m]; default the origin.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub position: Option<Vec3>,
    /// Orientation as a unit quaternion `[x, y, z, w]`; default the identity.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub orientation: Option<Quaternion>,
}

impl Pose {
    /// A pose at `position` [m] with the identity orientation.
    #[must_use]
    pub fn at(position: Vec3) -> Self {
        Pose {
            position: Some(position),
            orientation: None,
        }
    }

    /// A pose at `position` [m] with `orientation` `[x, y, z, w]`.
    #[must_use]
    pub fn new(position: Vec3, orientation: Quaternion) -> Self {
        Pose {
            position: Some(position),
            orientation: Some(orientation),
        }
    }
}

/// Linear [m/s or m/s²] and angular [rad/s or rad/s²] parts, task axes; omitted parts are zero.
#[derive(Serialize, Deserialize, Debug, Clone, Default, PartialEq)]
#[non_exhaustive]
pub struct Motion {
    /// Linear part [m/s] (twist) or [m/s²] (acceleration).
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub linear: Option<Vec3>,
    /// Angular part [rad/s] (twist) or [rad/s²] (acceleration).
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub angular: Option<Vec3>,
}

impl Motion {
    /// Both parts given.
    #[must_use]
    pub fn new(linear: Vec3, angular: Vec3) -> Self {
        Motion {
            linear: Some(linear),
            angular: Some(angular),
        }
    }
}

/// A wrench: force [N] and torque [N m].
#[derive(Serialize, Deserialize, Debug, Clone, Default, PartialEq)]
#[non_exhaustive]
pub struct Wrench {
    /// Force [N].
    pub force: Vec3,
    /// Torque [N m].
    pub torque: Vec3,
}

impl Wrench {
    /// A wrench of `force` [N] and `torque` [N m].
    #[must_use]
    pub fn new(force: Vec3, torque: Vec3) -> Self {
        Wrench { force, torque }
    }
}

/// The payload.
#[derive(Serialize, Deserialize, Debug, Clone, Default, PartialEq)]
#[serde(deny_unknown_fields)]
#[non_exhaustive]
pub struct Load {
    /// Mass [kg], > 0.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub mass: Option<f64>,
    /// Inertia about the `CoM`, load-frame axes [kg m²], symmetric positive definite.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub inertia: Option<Matrix3>,
    /// `CoM` in the load frame [m]; default the load frame's origin.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub com: Option<Vec3>,
    /// Load frame in the task frame; default the identity.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub pose: Option<Pose>,
    /// Twist of the `CoM`, task axes; default zero.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub twist: Option<Motion>,
    /// Desired acceleration of the `CoM`, task axes; default zero.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub acceleration: Option<Motion>,
}

impl Load {
    /// A load of `mass` [kg] and `inertia` about its `CoM` [kg m²], at rest at the origin.
    #[must_use]
    pub fn new(mass: f64, inertia: Matrix3) -> Self {
        Load {
            mass: Some(mass),
            inertia: Some(inertia),
            ..Default::default()
        }
    }
}

/// An arm's cost `C_i`: exactly one of the three forms, [force; torque] order.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum Cost {
    /// diag(d): 6 positive numbers.
    Diagonal([f64; 6]),
    /// A 6×6 symmetric positive definite matrix as rows (boxed: 288 bytes).
    Matrix(Box<[[f64; 6]; 6]>),
    /// w · I, w > 0.
    Weight(f64),
}

/// Defines a string enum of the schema: serde names, `as_str` and `Display`.
macro_rules! wire_enum {
    ($(#[$meta:meta])* $name:ident { $($(#[$vmeta:meta])* $variant:ident => $text:literal,)+ }) => {
        $(#[$meta])*
        #[derive(Serialize, Deserialize, Debug, Clone, Copy, PartialEq, Eq, Hash)]
        #[non_exhaustive]
        pub enum $name {
            $($(#[$vmeta])* #[serde(rename = $text)] $variant,)+
        }

        impl $name {
            /// The value as the wire spells it.
            pub fn as_str(self) -> &'static str {
                match self {
                    $($name::$variant => $text,)+
                }
            }
        }

        impl fmt::Display for $name {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str(self.as_str())
            }
        }
    };
}

wire_enum! {
    /// The frame whose axes a cost (or a limit's component bounds) is stated in.
    Frame {
        /// The task frame R.
        Task => "task",
        /// The load frame L.
        Load => "load",
        /// The arm's grapple frame `G_i`.
        Grapple => "grapple",
    }
}

wire_enum! {
    /// How friction is modelled (the schema's `friction.model`).
    FrictionModel {
        /// The exact second-order cone (needs a cone solver).
        Cone => "cone",
        /// The inscribed pyramid: the true cone always holds.
        Pyramid => "pyramid",
        /// The circumscribed pyramid: may exceed the true cone.
        PyramidOuter => "pyramid_outer",
        /// The contact wrench cone of a rectangular patch (`Friction::patch`).
        Surface => "surface",
    }
}

wire_enum! {
    /// How a solve is answered (`options.method`).
    Method {
        /// The closed form when no limit needs a solver, else a solver.
        Auto => "auto",
        /// The closed form φ = D·h only.
        ClosedForm => "closed_form",
        /// A QP solver.
        Qp => "qp",
    }
}

wire_enum! {
    /// What a solve reports when no φ meets the limits (`options.on_infeasible`).
    OnInfeasible {
        /// Status `infeasible`, no answer.
        Report => "report",
        /// The least-squares compromise, with the wrench it leaves unallocated.
        LeastSquares => "least_squares",
    }
}

wire_enum! {
    /// The outcome of a solve (`status`).
    Status {
        /// The certified optimum.
        Optimal => "optimal",
        /// No φ satisfies B·φ = h and the limits.
        Infeasible => "infeasible",
        /// The cross-check solver disagreed with the answer.
        CrossCheckFailed => "cross_check_failed",
    }
}

wire_enum! {
    /// Which split of measured wrenches a `decompose` uses.
    Split {
        /// The C-orthogonal split: the counter-active part lies in null B (the default).
        Physical => "physical",
        /// The paper's Euclidean split.
        Euclidean => "euclidean",
    }
}

wire_enum! {
    /// The code of an error reply (the schema's closed list).
    ErrorCode {
        /// The payload is not JSON.
        InvalidJson => "invalid_json",
        /// The payload is JSON but not a valid request (`path` names the field).
        InvalidRequest => "invalid_request",
        /// No answer meets the limits (with `options.strict`).
        Infeasible => "infeasible",
        /// The solver failed.
        SolverFailed => "solver_failed",
        /// The payload exceeds a size limit of the service.
        TooLarge => "too_large",
        /// A `schema_version` newer than the service's.
        UnsupportedVersion => "unsupported_version",
        /// The service holds as many queries as it may; nothing was computed, send again later.
        Overloaded => "overloaded",
        /// A fault of the service.
        Internal => "internal",
    }
}

/// What produced a solve reply's wrenches (`method`): the closed form or a named solver.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum SolvedBy {
    /// φ = D·h, no solver call.
    ClosedForm,
    /// The solver of this name, as in `info`'s `solvers`.
    Solver(String),
}

impl SolvedBy {
    /// The value as the wire spells it.
    #[must_use]
    pub fn as_str(&self) -> &str {
        match self {
            SolvedBy::ClosedForm => "closed_form",
            SolvedBy::Solver(name) => name,
        }
    }
}

impl fmt::Display for SolvedBy {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl Serialize for SolvedBy {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_str(self.as_str())
    }
}

impl<'de> Deserialize<'de> for SolvedBy {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let text = String::deserialize(deserializer)?;
        Ok(if text == "closed_form" {
            SolvedBy::ClosedForm
        } else {
            SolvedBy::Solver(text)
        })
    }
}

/// A unilateral frictional contact at the grapple origin, grapple axes (normal +z into the load).
#[derive(Serialize, Deserialize, Debug, Clone, Default, PartialEq)]
#[serde(deny_unknown_fields)]
#[non_exhaustive]
pub struct Friction {
    /// Coulomb coefficient μ: |`f_t`| ≤ `μ·f_n` [-], ≥ 0.
    pub mu: f64,
    /// Lower bound on the normal force [N]; default 0 (the arm may not pull).
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub normal_min: Option<f64>,
    /// Upper bound on the normal force [N]; default none.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub normal_max: Option<f64>,
    /// The cone or a pyramid; default the cone.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub model: Option<FrictionModel>,
    /// Faces of a pyramid model (≥ 3); default 4.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub facets: Option<u32>,
    /// The rectangle of a `surface` contact (required there, ignored otherwise).
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub patch: Option<Patch>,
    /// Torsional friction γ: |`τ_n`| ≤ `γ·f_n` [m]; default none.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub torsion_mu: Option<f64>,
}

/// A rectangular contact patch centred on the grapple origin, grapple axes.
#[derive(Serialize, Deserialize, Debug, Clone, Default, PartialEq)]
#[serde(deny_unknown_fields)]
#[non_exhaustive]
pub struct Patch {
    /// Half extent along `x_G` [m], ≥ 0.
    pub half_length: f64,
    /// Half extent along `y_G` [m], ≥ 0.
    pub half_width: f64,
}

impl Patch {
    /// A patch of `2 half_length` × `2 half_width` [m].
    #[must_use]
    pub fn new(half_length: f64, half_width: f64) -> Self {
        Patch {
            half_length,
            half_width,
        }
    }
}

/// The robot model of an arm: its joint torques join the answer (and its effort limits the
/// limits). Exactly one of `model` and `urdf`.
#[derive(Serialize, Deserialize, Debug, Clone, Default, PartialEq)]
#[serde(deny_unknown_fields)]
#[non_exhaustive]
pub struct Robot {
    /// A name listed by `info`'s robots (e.g. `ur5`).
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub model: Option<String>,
    /// URDF text (kinematics and dynamics; meshes are ignored).
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub urdf: Option<String>,
    /// The model frame held rigidly at the grapple; default the named model's.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub frame: Option<String>,
    /// That frame in the grapple frame; default the identity.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub frame_in_grapple: Option<Pose>,
    /// The model's root frame in the task frame; default the identity.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub base: Option<Pose>,
    /// Joint configuration, model order, length nq [rad or m].
    pub q: Vec<f64>,
    /// Joint velocities, length nv [rad/s or m/s]; default zero.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub dq: Option<Vec<f64>>,
    /// Joint accelerations, length nv [rad/s² or m/s²]; default zero.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub ddq: Option<Vec<f64>>,
    /// Override of the URDF's effort limits, length nv, `None` entries unbounded [N m or N].
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub effort_limit: Option<Vec<Option<f64>>>,
    /// Whether −limit ≤ τ ≤ limit joins the limits; default true.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub enforce_effort_limit: Option<bool>,
}

impl Robot {
    /// The registry model `model` at joint configuration `q`.
    #[must_use]
    pub fn named(model: &str, q: Vec<f64>) -> Self {
        Robot {
            model: Some(model.to_owned()),
            q,
            ..Default::default()
        }
    }
}

impl Friction {
    /// A contact with coefficient `mu`, the other members at their defaults.
    #[must_use]
    pub fn new(mu: f64) -> Self {
        Friction {
            mu,
            ..Default::default()
        }
    }
}

/// Per-arm limits on the wrench the arm applies to the load; omitted members impose nothing.
#[derive(Serialize, Deserialize, Debug, Clone, Default, PartialEq)]
#[serde(deny_unknown_fields)]
#[non_exhaustive]
pub struct Limits {
    /// Axes of the component bounds; default the grapple frame.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub frame: Option<Frame>,
    /// Lower bounds on the force components [N].
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub force_min: Option<Bound3>,
    /// Upper bounds on the force components [N].
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub force_max: Option<Bound3>,
    /// Lower bounds on the torque components about the grapple origin [N m].
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub torque_min: Option<Bound3>,
    /// Upper bounds on the torque components about the grapple origin [N m].
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub torque_max: Option<Bound3>,
    /// Bound on |f| [N], > 0.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub force_norm_max: Option<f64>,
    /// Bound on |t| [N m], > 0.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub torque_norm_max: Option<f64>,
    /// A frictional contact.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub friction: Option<Friction>,
}

/// One arm's grasp, cost and limits.
#[derive(Serialize, Deserialize, Debug, Clone, Default, PartialEq)]
#[non_exhaustive]
pub struct Arm {
    /// Unique name of the arm.
    pub name: String,
    /// Grapple frame in the load frame.
    pub grapple: Pose,
    /// `C_i`; default the identity.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub cost: Option<Cost>,
    /// The frame the cost is stated in; default the task frame.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub cost_frame: Option<Frame>,
    /// Bounds and friction; default none.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub limits: Option<Limits>,
    /// The arm's robot model; default none.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub robot: Option<Robot>,
}

impl Arm {
    /// An arm named `name` grasping at `position` in the load frame [m], identity cost.
    #[must_use]
    pub fn at(name: &str, position: Vec3) -> Self {
        Arm {
            name: name.to_owned(),
            grapple: Pose::at(position),
            ..Default::default()
        }
    }
}

/// Solve options; `None` fields take the service's defaults.
#[derive(Serialize, Deserialize, Debug, Clone, Default, PartialEq)]
#[non_exhaustive]
pub struct SolveOptions {
    /// Closed form, QP, or whichever the limits need; default auto.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub method: Option<Method>,
    /// The solver for a QP/SOCP, a name from `info`'s `solvers`; default the fastest exact one.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub solver: Option<String>,
    /// The solver of the cross-check; default the service's.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub cross_check_solver: Option<String>,
    /// Re-solve with a second solver and compare; default on for a lone request.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub cross_check: Option<bool>,
    /// Make `infeasible` an error reply instead of a status; default false.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub strict: Option<bool>,
    /// Include D (6n × 6) in the reply; default false.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub return_distribution: Option<bool>,
    /// What to answer when no φ meets the limits; default report.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub on_infeasible: Option<OnInfeasible>,
    /// Time budget of the solve [ms]; default none.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub deadline_ms: Option<f64>,
}

/// A `solve` request.
#[derive(Serialize, Deserialize, Debug, Clone, Default, PartialEq)]
#[non_exhaustive]
pub struct SolveRequest {
    /// Echoed in the reply.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub id: Option<RequestId>,
    /// The contract version the request is written for; default the service's.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub schema_version: Option<u32>,
    /// The payload and its motion.
    pub load: Load,
    /// Gravity, task axes [m/s²]; default [0, 0, -9.81].
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub gravity: Option<Vec3>,
    /// What the load exerts ON the environment, at the `CoM`, task axes; default zero.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub task_wrench: Option<Wrench>,
    /// h itself (then the dynamics are not evaluated).
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub required_wrench: Option<Wrench>,
    /// The arms holding the load.
    pub arms: Vec<Arm>,
    /// A commanded squeeze `φ_int`, 6n numbers stacked like φ, projected onto null B.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub internal_wrench: Option<Vec<f64>>,
    /// Method, solver, cross-check and strictness.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub options: Option<SolveOptions>,
}

impl SolveRequest {
    /// A request for `load` held by `arms`, everything else at its default.
    #[must_use]
    pub fn new(load: Load, arms: Vec<Arm>) -> Self {
        SolveRequest {
            load,
            arms,
            ..Default::default()
        }
    }
}

/// A named wrench: on the load at the grapple origin, task axes.
#[derive(Serialize, Deserialize, Debug, Clone, Default, PartialEq)]
#[non_exhaustive]
pub struct ArmWrench {
    /// The arm's name.
    pub name: String,
    /// Force [N].
    pub force: Vec3,
    /// Torque about the grapple origin [N m].
    pub torque: Vec3,
    /// In a reply, for an arm with a robot: its joint torques, model order [N m or N].
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub joint_torques: Option<Vec<f64>>,
    /// In a reply, for an arm with a robot: max |`τ_j`| / `limit_j` (> 1: beyond a limit); `None`
    /// when no joint has a limit.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub effort_ratio: Option<f64>,
}

impl ArmWrench {
    /// The wrench of arm `name`.
    #[must_use]
    pub fn new(name: &str, force: Vec3, torque: Vec3) -> Self {
        ArmWrench {
            name: name.to_owned(),
            force,
            torque,
            ..Default::default()
        }
    }
}

/// `cross_check` of a solve reply.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct CrossCheck {
    /// The solver that re-solved the problem.
    pub solver: String,
    /// Largest difference between the two answers [N or N m].
    pub max_abs_diff: f64,
    /// The tolerance that solver meets.
    pub tolerance: f64,
    /// Whether the difference is within the tolerance.
    pub agrees: bool,
}

/// The limits active at an arm's answer.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct ActiveLimits {
    /// The arm's name.
    pub name: String,
    /// The active members, e.g. `force_max.z`, `friction_cone`.
    pub limits: Vec<String>,
}

/// A non-fatal finding of a reply (e.g. `ill_conditioned`).
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct Warning {
    /// Machine-readable, `snake_case`.
    pub code: String,
    /// Human-readable.
    pub message: String,
    /// With `ill_conditioned`: the 2-norm condition number of B C⁻¹ Bᵀ [-].
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub condition_number: Option<f64>,
}

/// A `solve` reply (unknown fields ignored).
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct SolveReply {
    /// The request's id, if it had one.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub id: Option<RequestId>,
    /// The contract version of the reply.
    pub schema_version: u32,
    /// Optimal, infeasible, or a failed cross-check.
    pub status: Status,
    /// The closed form or the solver that produced `arms`.
    pub method: SolvedBy,
    /// Per arm (request order), the wrench it applies to the load.
    pub arms: Vec<ArmWrench>,
    /// h: the net wrench the arms must apply, at the `CoM`, task axes.
    pub required_wrench: Wrench,
    /// φᵀCφ; `None` only when arms is empty.
    pub cost: Option<f64>,
    /// max |B·φ − h|; `None` only when arms is empty.
    pub residual: Option<f64>,
    /// The cross-check, when one ran.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub cross_check: Option<CrossCheck>,
    /// Per arm, the active limits, when limits were given.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub active_limits: Option<Vec<ActiveLimits>>,
    /// What a least-squares answer leaves unallocated.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub unallocated_wrench: Option<Wrench>,
    /// Non-fatal findings.
    #[serde(default)]
    pub warnings: Vec<Warning>,
    /// D, 6n rows of 6, with `options.return_distribution`.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub distribution: Option<Vec<Vec<f64>>>,
}

/// A `decompose` request: solve's geometry and costs plus the measured wrenches.
#[derive(Serialize, Deserialize, Debug, Clone, Default, PartialEq)]
#[non_exhaustive]
pub struct DecomposeRequest {
    /// Echoed in the reply.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub id: Option<RequestId>,
    /// The contract version the request is written for.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub schema_version: Option<u32>,
    /// The payload (pose and `CoM` matter).
    pub load: Load,
    /// The arms, with grapples and costs.
    pub arms: Vec<Arm>,
    /// The measured wrenches, in solve's convention.
    pub measured: Vec<ArmWrench>,
    /// Nominal wrenches to split relative to; default zero.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub nominal: Option<Vec<ArmWrench>>,
    /// Which split; default physical.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub split: Option<Split>,
}

impl DecomposeRequest {
    /// A request to split `measured` for `load` held by `arms`.
    #[must_use]
    pub fn new(load: Load, arms: Vec<Arm>, measured: Vec<ArmWrench>) -> Self {
        DecomposeRequest {
            load,
            arms,
            measured,
            ..Default::default()
        }
    }
}

/// One arm of a `decompose` reply.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct ArmSplit {
    /// The arm's name.
    pub name: String,
    /// The part that moves the load.
    pub coactive: Wrench,
    /// The part the arms only push against each other with.
    pub counteractive: Wrench,
}

/// A `decompose` reply (unknown fields ignored).
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct DecomposeReply {
    /// The request's id, if it had one.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub id: Option<RequestId>,
    /// The contract version of the reply.
    pub schema_version: u32,
    /// The split used.
    pub split: Split,
    /// Per arm (request order).
    pub arms: Vec<ArmSplit>,
    /// B·φ, at the `CoM`, task axes.
    pub net_wrench: Wrench,
    /// Norm of the stacked counter-active wrenches.
    pub counteractive_norm: f64,
    /// Non-fatal findings.
    #[serde(default)]
    pub warnings: Vec<Warning>,
}

/// Size limits of a service; beyond them a query gets `too_large`.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub struct ServiceLimits {
    /// Largest accepted payload [bytes].
    pub max_payload_bytes: u64,
    /// Most arms in one request.
    pub max_arms: u64,
    /// Most requests in one batch.
    pub max_batch: u64,
    /// Deepest JSON nesting accepted.
    pub max_depth: u64,
}

/// An `info` reply (unknown fields ignored).
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct InfoReply {
    /// The request's id, if it had one.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub id: Option<RequestId>,
    /// Always `allocsvc`.
    pub name: String,
    /// The service's version.
    pub version: String,
    /// The newest contract version it serves.
    pub schema_version: u32,
    /// The id of the instance that answered.
    pub instance_id: String,
    /// Its key prefix.
    pub prefix: String,
    /// The keys it serves.
    pub keys: Vec<String>,
    /// The solvers it can use.
    pub solvers: Vec<String>,
    /// The solver a QP uses by default.
    pub default_solver: Option<String>,
    /// The solver of the default cross-check.
    pub cross_check_solver: Option<String>,
    /// Its size limits.
    pub limits: ServiceLimits,
}

/// The `error` object of an error reply (whole query, or one batch item with `index`).
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct ErrorBody {
    /// Why the payload was refused.
    pub code: ErrorCode,
    /// Human-readable.
    pub message: String,
    /// JSON Pointer to the offending field.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub path: Option<String>,
    /// The batch item this error belongs to.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub index: Option<u64>,
}

/// `{"error": {...}}`.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct ErrorReply {
    /// The error.
    pub error: ErrorBody,
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn requests_serialise_only_what_is_set() {
        let mut arm = Arm::at("left", [0.3, 0.0, 0.0]);
        arm.cost = Some(Cost::Weight(2.0));
        arm.cost_frame = Some(Frame::Grapple);
        let mut request = SolveRequest::new(
            Load {
                mass: Some(10.0),
                ..Default::default()
            },
            vec![arm],
        );
        request.id = Some("t".into());
        assert_eq!(
            serde_json::to_value(&request).unwrap(),
            json!({"id": "t", "load": {"mass": 10.0},
                   "arms": [{"name": "left", "grapple": {"position": [0.3, 0.0, 0.0]},
                             "cost": {"weight": 2.0}, "cost_frame": "grapple"}]})
        );
    }

    #[test]
    fn costs_have_the_three_wire_forms() {
        assert_eq!(
            serde_json::to_value(Cost::Diagonal([1.0; 6])).unwrap(),
            json!({"diagonal": [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]})
        );
        let cost: Cost = serde_json::from_value(json!({"weight": 3})).unwrap();
        assert_eq!(cost, Cost::Weight(3.0));
        let identity: Vec<Vec<f64>> = (0..6)
            .map(|i| (0..6).map(|j| f64::from(u8::from(i == j))).collect())
            .collect();
        let cost: Cost = serde_json::from_value(json!({ "matrix": identity })).unwrap();
        assert!(matches!(cost, Cost::Matrix(m) if m[5][5] == 1.0 && m[0][1] == 0.0));
    }

    #[test]
    fn limits_serialise_with_the_schema_names() {
        let mut friction = Friction::new(0.5);
        friction.model = Some(FrictionModel::Surface);
        friction.patch = Some(Patch::new(0.05, 0.02));
        let limits = Limits {
            frame: Some(Frame::Task),
            force_max: Some([None, None, Some(40.0)]),
            friction: Some(friction),
            ..Default::default()
        };
        assert_eq!(
            serde_json::to_value(&limits).unwrap(),
            json!({"frame": "task", "force_max": [null, null, 40.0],
                   "friction": {"mu": 0.5, "model": "surface",
                                "patch": {"half_length": 0.05, "half_width": 0.02}}})
        );
    }

    #[test]
    fn replies_parse_into_the_closed_sets_and_ignore_unknown_fields() {
        let reply: SolveReply = serde_json::from_value(json!({
            "id": 7, "schema_version": 1, "status": "cross_check_failed", "method": "daqp",
            "arms": [{"name": "a", "force": [0, 0, 1], "torque": [0, 0, 0]}],
            "required_wrench": {"force": [0, 0, 1], "torque": [0, 0, 0]},
            "cost": 1.0, "residual": 0.0, "warnings": [], "something_new": true,
            "active_limits": [{"name": "a", "limits": ["force_max.z"]}]
        }))
        .unwrap();
        assert_eq!(reply.id, Some(RequestId::Int(7)));
        assert_eq!(reply.status, Status::CrossCheckFailed);
        assert_eq!(reply.method, SolvedBy::Solver("daqp".into()));
        assert_eq!(reply.arms[0].force, [0.0, 0.0, 1.0]);
        assert_eq!(reply.active_limits.unwrap()[0].limits, ["force_max.z"]);
        let closed: SolvedBy = serde_json::from_value(json!("closed_form")).unwrap();
        assert_eq!(closed, SolvedBy::ClosedForm);
        assert!(serde_json::from_value::<Status>(json!("fine")).is_err());
    }

    #[test]
    fn error_codes_round_trip() {
        let body: ErrorBody = serde_json::from_value(
            json!({"code": "unsupported_version", "message": "m", "path": "/schema_version"}),
        )
        .unwrap();
        assert_eq!(body.code, ErrorCode::UnsupportedVersion);
        assert_eq!(body.code.to_string(), "unsupported_version");
    }
}
