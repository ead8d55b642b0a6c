// Typed requests and replies of the wire contract v1 (schemas/*.schema.json, docs/design.md §4).
// SI units, task axes unless a field says otherwise; wrenches [force; torque]; quaternions
// [x, y, z, w]. Replies are open: unknown fields may be present and must be ignored.

export type Vec3 = [number, number, number];
export type Quaternion = [number, number, number, number];
export type RequestId = string | number;

export interface Pose { position?: Vec3; orientation?: Quaternion }
export interface Motion { linear?: Vec3; angular?: Vec3 }
export interface Wrench { force: Vec3; torque: Vec3 }

export interface Load {
  mass?: number;                 // [kg]
  inertia?: number[][];          // about the CoM, load axes [kg m^2]
  com?: Vec3;                    // in the load frame [m]
  pose?: Pose;                   // load frame in the task frame
  twist?: Motion;                // of the CoM, task axes
  acceleration?: Motion;         // desired, of the CoM, task axes
}

export type Cost = { diagonal: number[] } | { matrix: number[][] } | { weight: number };

export interface Arm {
  name: string;
  grapple: Pose;                 // in the load frame
  cost?: Cost;
  cost_frame?: "task" | "load" | "grapple";
  limits?: Record<string, unknown>;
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

export interface ArmWrench { name: string; force: Vec3; torque: Vec3 }
export interface Warning { code: string; message: string; condition_number?: number }

export interface SolveReply {
  id?: RequestId;
  schema_version: number;
  status: "optimal" | "infeasible" | "cross_check_failed";
  method: string;
  arms: ArmWrench[];             // on the load at the grapple origin, task axes
  required_wrench: Wrench;
  cost: number | null;
  residual: number | null;
  cross_check?: { solver: string; max_abs_diff: number; tolerance: number; agrees: boolean };
  active_limits?: { name: string; limits: string[] }[];
  unallocated_wrench?: Wrench;
  warnings: Warning[];
  distribution?: number[][];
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
  split: string;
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
  limits: Record<string, unknown>;
}

/** The error object: the service's codes, or a client-side one (timeout, no_service, ...). */
export interface ErrorBody { code: string; message: string; path?: string; index?: number }
