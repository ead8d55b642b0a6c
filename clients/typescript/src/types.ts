// Typed requests and replies of the wire contract v1 (schemas/*.schema.json, docs/design.md §4).
// SI units, task axes unless a field says otherwise; wrenches [force; torque]; quaternions
// [x, y, z, w]. Replies are open: unknown fields may be present and must be ignored.

/** A 3-vector [m], [N], [N m], [m/s] ... as the field says. */
export type Vec3 = [number, number, number];
/** A unit quaternion [x, y, z, w]. */
export type Quaternion = [number, number, number, number];
/** A 3x3 matrix as rows. */
export type Matrix3 = [Vec3, Vec3, Vec3];
/** Six numbers, [force; torque] order. */
export type Vec6 = [number, number, number, number, number, number];
/** A 6x6 matrix as rows. */
export type Matrix6 = [Vec6, Vec6, Vec6, Vec6, Vec6, Vec6];
/** Three component bounds [x, y, z]; null is unbounded. */
export type Bound3 = [number | null, number | null, number | null];
export type RequestId = string | number;
/** The frame a cost or a limit's component bounds are stated in. */
export type Frame = "task" | "load" | "grapple";

export interface Pose { position?: Vec3; orientation?: Quaternion }
export interface Motion { linear?: Vec3; angular?: Vec3 }
export interface Wrench { force: Vec3; torque: Vec3 }

export interface Load {
  mass?: number;                 // [kg]
  inertia?: Matrix3;             // about the CoM, load axes [kg m^2]
  com?: Vec3;                    // in the load frame [m]
  pose?: Pose;                   // load frame in the task frame
  twist?: Motion;                // of the CoM, task axes
  acceleration?: Motion;         // desired, of the CoM, task axes
}

/** An arm's cost C_i: exactly one of the three forms. */
export type Cost = { diagonal: Vec6 } | { matrix: Matrix6 } | { weight: number };

/** A unilateral frictional contact at the grapple origin, grapple axes (normal +z). */
export interface Friction {
  mu: number;                                   // |f_t| <= mu f_n [-]
  normal_min?: number;                          // [N], default 0
  normal_max?: number | null;                   // [N], default none
  model?: "cone" | "pyramid" | "pyramid_outer" | "surface";
  facets?: number;                              // pyramid faces, default 4
  patch?: { half_length: number; half_width: number };  // [m], for model surface
  torsion_mu?: number | null;                   // |tau_n| <= torsion_mu f_n [m]
}

/** Limits on the wrench an arm applies to the load; omitted members impose nothing. */
export interface Limits {
  frame?: Frame;                 // axes of the component bounds, default grapple
  force_min?: Bound3;            // [N]
  force_max?: Bound3;
  torque_min?: Bound3;           // [N m], about the grapple origin
  torque_max?: Bound3;
  force_norm_max?: number;       // [N]
  torque_norm_max?: number;      // [N m]
  friction?: Friction;
}

/** An arm's robot model: a registry `model` or `urdf` text, at joint configuration `q`. */
export interface Robot {
  model?: string;
  urdf?: string;
  frame?: string;
  frame_in_grapple?: Pose;
  base?: Pose;
  q: number[];                   // length nq [rad or m]
  dq?: number[];
  ddq?: number[];
  effort_limit?: (number | null)[] | null;
  enforce_effort_limit?: boolean;
}

export interface Arm {
  name: string;
  grapple: Pose;                 // in the load frame
  cost?: Cost;
  cost_frame?: Frame;
  limits?: Limits;
  robot?: Robot;
}

export interface SolveOptions {
  method?: "auto" | "closed_form" | "qp";
  solver?: string | null;
  cross_check_solver?: string | null;
  cross_check?: boolean | null;
  strict?: boolean;
  return_distribution?: boolean;
  on_infeasible?: "report" | "least_squares";
  deadline_ms?: number | null;
}

export interface SolveRequest {
  id?: RequestId;
  schema_version?: number;
  load: Load;
  gravity?: Vec3;
  task_wrench?: Wrench;
  required_wrench?: Wrench;
  arms: Arm[];
  internal_wrench?: number[] | null;
  options?: SolveOptions;
}

export interface ArmWrench {
  name: string;
  force: Vec3;                   // [N]
  torque: Vec3;                  // [N m]
  joint_torques?: number[];      // in a reply, with a robot
  effort_ratio?: number | null;  // in a reply, with a robot
}
export interface Warning { code: string; message: string; condition_number?: number }

export interface SolveReply {
  id?: RequestId;
  schema_version: number;
  status: "optimal" | "infeasible" | "cross_check_failed";
  method: "closed_form" | (string & {}); // the closed form, or the solver's name
  arms: ArmWrench[];             // on the load at the grapple origin, task axes
  required_wrench: Wrench;
  cost: number | null;
  residual: number | null;
  cross_check?: { solver: string; max_abs_diff: number; tolerance: number; agrees: boolean };
  active_limits?: { name: string; limits: string[] }[];
  unallocated_wrench?: Wrench;
  warnings: Warning[];
  distribution?: Vec6[];         // D, 6n rows of 6
}

export interface DecomposeRequest {
  id?: RequestId;
  schema_version?: number;
  load: Load;
  arms: Arm[];
  measured: ArmWrench[];
  nominal?: ArmWrench[];
  split?: "physical" | "euclidean";
}

export interface DecomposeReply {
  id?: RequestId;
  schema_version: number;
  split: "physical" | "euclidean";
  arms: { name: string; coactive: Wrench; counteractive: Wrench }[];
  net_wrench: Wrench;
  counteractive_norm: number;
  warnings: Warning[];
}

export interface InfoReply {
  id?: RequestId;
  name: string;
  version: string;
  schema_version: number;
  instance_id: string;
  prefix: string;
  keys: string[];
  solvers: string[];
  default_solver: string | null;
  cross_check_solver: string | null;
  limits: { max_payload_bytes: number; max_arms: number; max_batch: number; max_depth: number };
}

/** The service's error codes (the contract's closed list). */
export type ServiceErrorCode =
  | "invalid_json" | "invalid_request" | "infeasible" | "solver_failed" | "too_large"
  | "unsupported_version" | "overloaded" | "internal";

/** The error object: the service's code, or a client-side one (timeout, no_service, ...). */
export interface ErrorBody { code: string; message: string; path?: string; index?: number }
