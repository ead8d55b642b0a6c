//! Typed requests and replies of the wire contract v1 (schemas/*.schema.json, docs/design.md §4).
//!
//! Requests serialise only the fields that are set (the service rejects unknown fields, and an
//! omitted field takes the documented default). Replies are open: unknown fields are ignored, and
//! fields a reply may lack are `Option`s. Units follow the schemas: SI, task axes unless a field
//! says otherwise; wrenches are `[force; torque]`, quaternions `[x, y, z, w]`.

use serde::{Deserialize, Serialize};
use serde_json::Value;

/// A 3-vector [m], [N], [N m], [m/s] … as the field says.
pub type Vec3 = [f64; 3];
/// A unit quaternion `[x, y, z, w]`.
pub type Quaternion = [f64; 4];
/// A 3×3 matrix as rows.
pub type Matrix3 = [[f64; 3]; 3];

/// A request or reply id: a string or an integer, echoed by the service.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
#[serde(untagged)]
pub enum RequestId {
    Int(i64),
    Str(String),
}

impl From<&str> for RequestId {
    fn from(s: &str) -> Self {
        RequestId::Str(s.to_owned())
    }
}
impl From<i64> for RequestId {
    fn from(i: i64) -> Self {
        RequestId::Int(i)
    }
}

/// A frame's pose: position [m] and orientation; omitted parts are zero / identity.
#[derive(Serialize, Deserialize, Debug, Clone, Default, PartialEq)]
pub struct Pose {
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub position: Option<Vec3>,
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub orientation: Option<Quaternion>,
}

impl Pose {
    /// A pose at `position` [m] with the identity orientation.
    pub fn at(position: Vec3) -> Self {
        Pose {
            position: Some(position),
            orientation: None,
        }
    }
}

/// Linear [m/s or m/s²] and angular [rad/s or rad/s²] parts, task axes.
#[derive(Serialize, Deserialize, Debug, Clone, Default, PartialEq)]
pub struct Motion {
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub linear: Option<Vec3>,
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub angular: Option<Vec3>,
}

/// A wrench: force [N] and torque [N m].
#[derive(Serialize, Deserialize, Debug, Clone, Default, PartialEq)]
pub struct Wrench {
    pub force: Vec3,
    pub torque: Vec3,
}

/// The payload; see solve.request.schema.json for every field's frame and unit.
#[derive(Serialize, Deserialize, Debug, Clone, Default, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Load {
    /// [kg], > 0.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub mass: Option<f64>,
    /// About the CoM, load-frame axes [kg m²].
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub inertia: Option<Matrix3>,
    /// CoM in the load frame [m].
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub com: Option<Vec3>,
    /// Load frame in the task frame.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub pose: Option<Pose>,
    /// Of the CoM, task axes.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub twist: Option<Motion>,
    /// Desired, of the CoM, task axes.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub acceleration: Option<Motion>,
}

/// C_i: exactly one of the three forms.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
#[serde(rename_all = "snake_case")]
pub enum Cost {
    /// diag(d), 6 positive numbers, [force; torque].
    Diagonal([f64; 6]),
    /// A 6×6 SPD matrix as rows.
    Matrix([[f64; 6]; 6]),
    /// w · I.
    Weight(f64),
}

/// One arm's grasp, cost and limits.
#[derive(Serialize, Deserialize, Debug, Clone, Default, PartialEq)]
pub struct Arm {
    pub name: String,
    /// Grapple frame in the load frame.
    pub grapple: Pose,
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub cost: Option<Cost>,
    /// "task" (default), "load" or "grapple".
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub cost_frame: Option<String>,
    /// Bounds and friction, as in the schema's `limits` (kept as JSON: a v1 placeholder).
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub limits: Option<Value>,
}

impl Arm {
    /// An arm named `name` grasping at `position` in the load frame [m], identity cost.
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
pub struct SolveOptions {
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub method: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub solver: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub cross_check_solver: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub cross_check: Option<bool>,
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub strict: Option<bool>,
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub return_distribution: Option<bool>,
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub on_infeasible: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub deadline_ms: Option<f64>,
}

/// A `solve` request.
#[derive(Serialize, Deserialize, Debug, Clone, Default, PartialEq)]
pub struct SolveRequest {
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub id: Option<RequestId>,
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub schema_version: Option<u32>,
    pub load: Load,
    /// Task axes [m/s²]; default [0, 0, -9.81].
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub gravity: Option<Vec3>,
    /// What the load exerts ON the environment, at the CoM, task axes.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub task_wrench: Option<Wrench>,
    /// h itself (then the dynamics are not evaluated).
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub required_wrench: Option<Wrench>,
    pub arms: Vec<Arm>,
    /// φ_int, 6n numbers stacked like φ.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub internal_wrench: Option<Vec<f64>>,
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub options: Option<SolveOptions>,
}

/// One arm's wrench in a reply: on the load at the grapple origin, task axes.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct ArmWrench {
    pub name: String,
    pub force: Vec3,
    pub torque: Vec3,
}

/// `cross_check` of a solve reply.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct CrossCheck {
    pub solver: String,
    pub max_abs_diff: f64,
    pub tolerance: f64,
    pub agrees: bool,
}

/// A warning of a reply (e.g. `ill_conditioned`).
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct Warning {
    pub code: String,
    pub message: String,
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub condition_number: Option<f64>,
}

/// A `solve` reply (unknown fields ignored).
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct SolveReply {
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub id: Option<RequestId>,
    pub schema_version: u32,
    /// "optimal", "infeasible" or "cross_check_failed".
    pub status: String,
    pub method: String,
    pub arms: Vec<ArmWrench>,
    pub required_wrench: Wrench,
    /// φᵀCφ; None only when arms is empty.
    pub cost: Option<f64>,
    /// max |B·φ − h|; None only when arms is empty.
    pub residual: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub cross_check: Option<CrossCheck>,
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub active_limits: Option<Value>,
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub unallocated_wrench: Option<Wrench>,
    #[serde(default)]
    pub warnings: Vec<Warning>,
    /// D, 6n rows of 6, with options.return_distribution.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub distribution: Option<Vec<Vec<f64>>>,
}

/// A named wrench (measured or nominal) of a `decompose` request.
pub type NamedWrench = ArmWrench;

/// A `decompose` request: solve's geometry and costs plus the measured wrenches.
#[derive(Serialize, Deserialize, Debug, Clone, Default, PartialEq)]
pub struct DecomposeRequest {
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub id: Option<RequestId>,
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub schema_version: Option<u32>,
    pub load: Load,
    pub arms: Vec<Arm>,
    pub measured: Vec<NamedWrench>,
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub nominal: Option<Vec<NamedWrench>>,
    /// "physical" (default) or "euclidean".
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub split: Option<String>,
}

/// One arm of a `decompose` reply.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct ArmSplit {
    pub name: String,
    pub coactive: Wrench,
    pub counteractive: Wrench,
}

/// A `decompose` reply (unknown fields ignored).
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct DecomposeReply {
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub id: Option<RequestId>,
    pub schema_version: u32,
    pub split: String,
    pub arms: Vec<ArmSplit>,
    pub net_wrench: Wrench,
    pub counteractive_norm: f64,
    #[serde(default)]
    pub warnings: Vec<Warning>,
}

/// An `info` reply (unknown fields ignored).
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct InfoReply {
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub id: Option<RequestId>,
    pub name: String,
    pub version: String,
    pub schema_version: u32,
    pub instance_id: String,
    pub prefix: String,
    pub keys: Vec<String>,
    pub solvers: Vec<String>,
    pub default_solver: Option<String>,
    pub cross_check_solver: Option<String>,
    pub limits: Value,
}

/// The `error` object of an error reply (whole query, or one batch item with `index`).
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct ErrorBody {
    /// One of invalid_json, invalid_request, infeasible, solver_failed, too_large,
    /// unsupported_version, internal.
    pub code: String,
    pub message: String,
    /// JSON Pointer to the offending field.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub path: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub index: Option<u64>,
}

/// `{"error": {...}}`.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct ErrorReply {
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
        let request = SolveRequest {
            id: Some("t".into()),
            load: Load {
                mass: Some(10.0),
                ..Default::default()
            },
            arms: vec![arm],
            ..Default::default()
        };
        assert_eq!(
            serde_json::to_value(&request).unwrap(),
            json!({"id": "t", "load": {"mass": 10.0},
                   "arms": [{"name": "left", "grapple": {"position": [0.3, 0.0, 0.0]},
                             "cost": {"weight": 2.0}}]})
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
    }

    #[test]
    fn replies_ignore_unknown_fields() {
        let reply: SolveReply = serde_json::from_value(json!({
            "id": 7, "schema_version": 1, "status": "optimal", "method": "closed_form",
            "arms": [{"name": "a", "force": [0, 0, 1], "torque": [0, 0, 0]}],
            "required_wrench": {"force": [0, 0, 1], "torque": [0, 0, 0]},
            "cost": 1.0, "residual": 0.0, "warnings": [], "something_new": true
        }))
        .unwrap();
        assert_eq!(reply.id, Some(RequestId::Int(7)));
        assert_eq!(reply.arms[0].force, [0.0, 0.0, 1.0]);
    }
}
