package allocsvc

// Typed requests and replies of the wire contract v1. SI units, task axes unless a field says
// otherwise; wrenches are [force; torque], quaternions [x, y, z, w]. Requests omit what is not
// set (nil pointers, empty strings and slices): the service then takes the documented default.
// Replies ignore fields they do not know.

// Vec3 is a 3-vector [m], [N], [N m], [m/s] ... as the field says.
type Vec3 = [3]float64

// Quaternion is a unit quaternion [x, y, z, w].
type Quaternion = [4]float64

// Matrix3 is a 3x3 matrix as rows.
type Matrix3 = [3][3]float64

// Bound3 holds three component bounds [x, y, z]; nil entries are unbounded.
type Bound3 = [3]*float64

// Frame names the frame a cost or a limit's component bounds are stated in.
type Frame string

// The frames of the contract.
const (
	FrameTask    Frame = "task"
	FrameLoad    Frame = "load"
	FrameGrapple Frame = "grapple"
)

// Status is the outcome of a solve.
type Status string

// The statuses of a solve reply.
const (
	StatusOptimal          Status = "optimal"
	StatusInfeasible       Status = "infeasible"
	StatusCrossCheckFailed Status = "cross_check_failed"
)

// Method chooses how a solve is answered.
type Method string

// The methods of options.method.
const (
	MethodAuto       Method = "auto"
	MethodClosedForm Method = "closed_form"
	MethodQP         Method = "qp"
)

// MethodClosedFormUsed is a reply's Method when no solver ran (otherwise the solver's name).
const MethodClosedFormUsed = "closed_form"

// OnInfeasible chooses what a solve answers when no wrench meets the limits.
type OnInfeasible string

// The choices of options.on_infeasible.
const (
	OnInfeasibleReport       OnInfeasible = "report"
	OnInfeasibleLeastSquares OnInfeasible = "least_squares"
)

// Split chooses the split of measured wrenches.
type Split string

// The splits of decompose.
const (
	SplitPhysical  Split = "physical"
	SplitEuclidean Split = "euclidean"
)

// FrictionModel chooses how friction is modelled.
type FrictionModel string

// The friction models.
const (
	FrictionCone         FrictionModel = "cone"
	FrictionPyramid      FrictionModel = "pyramid"
	FrictionPyramidOuter FrictionModel = "pyramid_outer"
	FrictionSurface      FrictionModel = "surface"
)

// Pose is a frame's position [m] and orientation; nil parts are zero / identity.
type Pose struct {
	Position    *Vec3       `json:"position,omitempty"`
	Orientation *Quaternion `json:"orientation,omitempty"`
}

// At is a pose at position [m] with the identity orientation.
func At(position Vec3) Pose { return Pose{Position: &position} }

// Motion is a twist [m/s, rad/s] or an acceleration [m/s^2, rad/s^2]; nil parts are zero.
type Motion struct {
	Linear  *Vec3 `json:"linear,omitempty"`
	Angular *Vec3 `json:"angular,omitempty"`
}

// Wrench is a force [N] and a torque [N m].
type Wrench struct {
	Force  Vec3 `json:"force"`
	Torque Vec3 `json:"torque"`
}

// Load is the payload: mass [kg], inertia about the CoM in load axes [kg m^2], CoM in the load
// frame [m], pose in the task frame, twist and desired acceleration of the CoM.
type Load struct {
	Mass         float64  `json:"mass,omitempty"`
	Inertia      *Matrix3 `json:"inertia,omitempty"`
	Com          *Vec3    `json:"com,omitempty"`
	Pose         *Pose    `json:"pose,omitempty"`
	Twist        *Motion  `json:"twist,omitempty"`
	Acceleration *Motion  `json:"acceleration,omitempty"`
}

// Cost is an arm's C_i: set exactly one of Diagonal, Matrix (rows) and Weight.
type Cost struct {
	Diagonal *[6]float64    `json:"diagonal,omitempty"`
	Matrix   *[6][6]float64 `json:"matrix,omitempty"`
	Weight   *float64       `json:"weight,omitempty"`
}

// Weight is the cost w I.
func Weight(w float64) *Cost { return &Cost{Weight: &w} }

// Friction is a unilateral frictional contact at the grapple origin, grapple axes.
type Friction struct {
	Mu        float64       `json:"mu"`                   // |f_t| <= Mu f_n [-]
	NormalMin *float64      `json:"normal_min,omitempty"` // [N], default 0
	NormalMax *float64      `json:"normal_max,omitempty"` // [N], default none
	Model     FrictionModel `json:"model,omitempty"`      // default cone
	Facets    int           `json:"facets,omitempty"`     // pyramid faces, default 4
	Patch     *Patch        `json:"patch,omitempty"`      // for FrictionSurface
	TorsionMu *float64      `json:"torsion_mu,omitempty"` // |tau_n| <= TorsionMu f_n [m]
}

// Patch is the rectangle of a surface contact: half extents along x_G and y_G [m].
type Patch struct {
	HalfLength float64 `json:"half_length"`
	HalfWidth  float64 `json:"half_width"`
}

// Limits bound the wrench an arm applies to the load; nil members impose nothing.
type Limits struct {
	Frame         Frame     `json:"frame,omitempty"` // axes of the component bounds, default grapple
	ForceMin      *Bound3   `json:"force_min,omitempty"`
	ForceMax      *Bound3   `json:"force_max,omitempty"`
	TorqueMin     *Bound3   `json:"torque_min,omitempty"`
	TorqueMax     *Bound3   `json:"torque_max,omitempty"`
	ForceNormMax  *float64  `json:"force_norm_max,omitempty"`
	TorqueNormMax *float64  `json:"torque_norm_max,omitempty"`
	Friction      *Friction `json:"friction,omitempty"`
}

// Robot is an arm's robot model (a registry Model or URDF text) at joint configuration Q.
type Robot struct {
	Model              string     `json:"model,omitempty"`
	URDF               string     `json:"urdf,omitempty"`
	Frame              string     `json:"frame,omitempty"`
	FrameInGrapple     *Pose      `json:"frame_in_grapple,omitempty"`
	Base               *Pose      `json:"base,omitempty"`
	Q                  []float64  `json:"q"`
	DQ                 []float64  `json:"dq,omitempty"`
	DDQ                []float64  `json:"ddq,omitempty"`
	EffortLimit        []*float64 `json:"effort_limit,omitempty"`
	EnforceEffortLimit *bool      `json:"enforce_effort_limit,omitempty"`
}

// Arm is one arm's grasp (grapple frame in the load frame), cost, limits and robot.
type Arm struct {
	Name      string  `json:"name"`
	Grapple   Pose    `json:"grapple"`
	Cost      *Cost   `json:"cost,omitempty"`
	CostFrame Frame   `json:"cost_frame,omitempty"`
	Limits    *Limits `json:"limits,omitempty"`
	Robot     *Robot  `json:"robot,omitempty"`
}

// SolveOptions are a solve's options; zero values take the service's defaults.
type SolveOptions struct {
	Method             Method       `json:"method,omitempty"`
	Solver             string       `json:"solver,omitempty"`
	CrossCheckSolver   string       `json:"cross_check_solver,omitempty"`
	CrossCheck         *bool        `json:"cross_check,omitempty"`
	Strict             bool         `json:"strict,omitempty"`
	ReturnDistribution bool         `json:"return_distribution,omitempty"`
	OnInfeasible       OnInfeasible `json:"on_infeasible,omitempty"`
	DeadlineMs         *float64     `json:"deadline_ms,omitempty"`
}

// SolveRequest asks for the optimal force distribution. ID, a string or an integer, is echoed.
type SolveRequest struct {
	ID             any           `json:"id,omitempty"`
	SchemaVersion  int           `json:"schema_version,omitempty"`
	Load           Load          `json:"load"`
	Gravity        *Vec3         `json:"gravity,omitempty"`         // default [0, 0, -9.81]
	TaskWrench     *Wrench       `json:"task_wrench,omitempty"`     // on the environment, at the CoM
	RequiredWrench *Wrench       `json:"required_wrench,omitempty"` // h itself
	Arms           []Arm         `json:"arms"`
	InternalWrench []float64     `json:"internal_wrench,omitempty"` // 6n, a commanded squeeze
	Options        *SolveOptions `json:"options,omitempty"`
}

// ArmWrench is the wrench an arm applies to the load at its grapple origin, task axes; in a
// reply, with a robot, also its joint torques and effort ratio.
type ArmWrench struct {
	Name         string    `json:"name"`
	Force        Vec3      `json:"force"`
	Torque       Vec3      `json:"torque"`
	JointTorques []float64 `json:"joint_torques,omitempty"`
	EffortRatio  *float64  `json:"effort_ratio,omitempty"`
}

// CrossCheck is the comparison with a second solver.
type CrossCheck struct {
	Solver     string  `json:"solver"`
	MaxAbsDiff float64 `json:"max_abs_diff"`
	Tolerance  float64 `json:"tolerance"`
	Agrees     bool    `json:"agrees"`
}

// ActiveLimits names the limits active at an arm's answer (e.g. "force_max.z").
type ActiveLimits struct {
	Name   string   `json:"name"`
	Limits []string `json:"limits"`
}

// Warning is a non-fatal finding (e.g. ill_conditioned).
type Warning struct {
	Code            string   `json:"code"`
	Message         string   `json:"message"`
	ConditionNumber *float64 `json:"condition_number,omitempty"`
}

// SolveReply is the answer to a SolveRequest.
type SolveReply struct {
	ID                any            `json:"id,omitempty"`
	SchemaVersion     int            `json:"schema_version"`
	Status            Status         `json:"status"`
	Method            string         `json:"method"` // MethodClosedFormUsed or a solver's name
	Arms              []ArmWrench    `json:"arms"`
	RequiredWrench    Wrench         `json:"required_wrench"`
	Cost              *float64       `json:"cost"`
	Residual          *float64       `json:"residual"`
	CrossCheck        *CrossCheck    `json:"cross_check,omitempty"`
	ActiveLimits      []ActiveLimits `json:"active_limits,omitempty"`
	UnallocatedWrench *Wrench        `json:"unallocated_wrench,omitempty"`
	Warnings          []Warning      `json:"warnings"`
	Distribution      [][]float64    `json:"distribution,omitempty"`
}

// DecomposeRequest asks for the split of measured wrenches.
type DecomposeRequest struct {
	ID            any         `json:"id,omitempty"`
	SchemaVersion int         `json:"schema_version,omitempty"`
	Load          Load        `json:"load"`
	Arms          []Arm       `json:"arms"`
	Measured      []ArmWrench `json:"measured"`
	Nominal       []ArmWrench `json:"nominal,omitempty"`
	Split         Split       `json:"split,omitempty"`
}

// ArmSplit is one arm's co-active and counter-active parts.
type ArmSplit struct {
	Name          string `json:"name"`
	Coactive      Wrench `json:"coactive"`
	Counteractive Wrench `json:"counteractive"`
}

// DecomposeReply is the answer to a DecomposeRequest.
type DecomposeReply struct {
	ID                any        `json:"id,omitempty"`
	SchemaVersion     int        `json:"schema_version"`
	Split             Split      `json:"split"`
	Arms              []ArmSplit `json:"arms"`
	NetWrench         Wrench     `json:"net_wrench"`
	CounteractiveNorm float64    `json:"counteractive_norm"`
	Warnings          []Warning  `json:"warnings"`
}

// ServiceLimits are a service's size limits; beyond them a query gets too_large.
type ServiceLimits struct {
	MaxPayloadBytes int `json:"max_payload_bytes"`
	MaxArms         int `json:"max_arms"`
	MaxBatch        int `json:"max_batch"`
	MaxDepth        int `json:"max_depth"`
}

// InfoReply describes the instance that answered.
type InfoReply struct {
	ID               any           `json:"id,omitempty"`
	Name             string        `json:"name"`
	Version          string        `json:"version"`
	SchemaVersion    int           `json:"schema_version"`
	InstanceID       string        `json:"instance_id"`
	Prefix           string        `json:"prefix"`
	Keys             []string      `json:"keys"`
	Solvers          []string      `json:"solvers"`
	DefaultSolver    *string       `json:"default_solver"`
	CrossCheckSolver *string       `json:"cross_check_solver"`
	Limits           ServiceLimits `json:"limits"`
}
