#pragma once
// The header the customer edits: every tunable of the controller, grouped by concern, in SI
// units, each group checked by static_asserts so that an invalid value fails to compile.
// Groups: robot | contact | task | ik | horizon | cost | integration | ilqr | projection | admm |
// penalty | link | sim_link | ipopt | jitter | sim. (Later groups: joint impedance, admittance
// compliance, safety limits, rates.)

#include "config/checks.hpp"
#include "config/types.hpp"

namespace config {

// ---------------------------------------------------------------------------------------------
// robot: KUKA LBR iiwa 14 R820 (kinematics and inertias from the public Drake iiwa14 model,
// limits from KUKA's technical data; see data/iiwa14/PARAMETERS.md).
// ---------------------------------------------------------------------------------------------
namespace robot {

inline constexpr int kNq = 7;

/// [m/s^2] gravity in the base frame (z up).
inline constexpr Vec3 kGravity{0.0, 0.0, -9.81};

// clang-format off
inline constexpr std::array<LinkSpec, kNq> kLinks{{
  // pos                    quat              mass  com                       inertia diag             inertia quat    q_min       q_max       qd_max      tau_max viscous
  {{0, 0, 0.1575},       {1, 0, 0, 0}, 5.76, {0, -0.03, 0.12},        {0.0333, 0.033, 0.0123},  {1, 0, 0, 0}, deg(-170), deg(170), deg(85),  320.0, 0.0},
  {{0, 0, 0.2025},       {0, 0, 1, 1}, 6.35, {0.0003, 0.059, 0.042},  {0.0305, 0.0304, 0.011},  {0, 0, 1, 1}, deg(-120), deg(120), deg(85),  320.0, 0.0},
  {{0, 0.2045, 0},       {0, 0, 1, 1}, 3.5,  {0, 0.03, 0.13},         {0.025, 0.0238, 0.0076},  {1, 0, 0, 0}, deg(-170), deg(170), deg(100), 176.0, 0.0},
  {{0, 0, 0.2155},       {1, 1, 0, 0}, 3.5,  {0, 0.067, 0.034},       {0.017, 0.0164, 0.006},   {1, 1, 0, 0}, deg(-120), deg(120), deg(75),  176.0, 0.0},
  {{0, 0.1845, 0},       {0, 0, 1, 1}, 3.5,  {0.0001, 0.021, 0.076},  {0.01, 0.0087, 0.00449},  {1, 0, 0, 0}, deg(-170), deg(170), deg(130), 110.0, 0.0},
  {{0, 0, 0.2155},       {1, 1, 0, 0}, 1.8,  {0, 0.0006, 0.0004},     {0.0049, 0.0047, 0.0036}, {1, 1, 0, 0}, deg(-120), deg(120), deg(135), 40.0,  0.0},
  {{0, 0.081, 0},        {0, 0, 1, 1}, 1.2,  {0, 0, 0.02},            {0.001, 0.001, 0.001},    {1, 0, 0, 0}, deg(-175), deg(175), deg(135), 40.0,  0.0},
}};
// clang-format on

/// Sphere-tipped probe on the flange (the paper's tool; the simulator's MJCF uses the same).
inline constexpr ToolSpec kTool{
    .flange_pos = {0, 0, 0.045},
    .mass = 0.2,
    .com = {0, 0, 0.05},
    .inertia_diag = {2e-4, 2e-4, 5e-5},
    .tip_center = {0, 0, 0.1},
    .tip_radius = 0.015,
};

/// [kg m^2] rotor inertia of each joint's motor through its gear (MuJoCo's armature), which
/// the arm's links do not carry: no public source gives the iiwa's (data/iiwa14/PARAMETERS.md);
/// kuka_sim's MJCF assumes 0.05 per joint, and left out of the planner's model it makes the
/// wrist 10-50 times heavier than planned (the closed loop then oscillates within seconds).
/// Identify it on the robot; the firmware must stay stable for a value somewhat off.
inline constexpr std::array<double, kNq> kRotorInertia{0.05, 0.05, 0.05, 0.05, 0.05, 0.05, 0.05};

static_assert(kNq == 7, "the iiwa has seven joints; the model is sized from kNq");
static_assert(validChain(kLinks), "robot: masses, inertias and limits must be physical/ordered");
static_assert(validTool(kTool), "robot: tool mass/inertia physical and tip radius positive");
static_assert(norm2(kGravity) > 0, "robot: gravity vector");

}  // namespace robot

// ---------------------------------------------------------------------------------------------
// contact: the soft surface (Hertz contact of the rigid tip sphere on a soft half-space).
// ---------------------------------------------------------------------------------------------
namespace contact {

inline constexpr double kYoungModulus = 50e3;  ///< [Pa] E of the surface (silicone 30-100 kPa)
inline constexpr double kPoisson = 0.49;       ///< [-] nu of the surface, 0 <= nu < 0.5
inline constexpr double kFriction = 0.4512;    ///< [-] mu, sliding (paper's EcoFlex value)
inline constexpr double kDamping = 13.13;      ///< [N s/m] k_d, tangential viscous term

/// Surface as a plane: unit normal n (pointing out of the surface) through a point p_s.
inline constexpr Vec3 kNormal{0.0, 0.0, 1.0};
inline constexpr Vec3 kPoint{0.55, 0.0, 0.11};  ///< [m] top of the pad in the simulator model

/// Smoothing of the singular points of the law, so that exact derivatives exist:
/// |v_t| -> sqrt(|v_t|^2 + eps_v^2) in the sliding direction, and
/// F_n -> eps_F ln(1 + exp(F_n / eps_F)) (a softplus, smooth max(F_n, 0)) in K(F_n), d(F_n)
/// and the friction magnitude.
/// With these values the smoothed law is within 1 % of the exact one for F_n >= 0.5 N and
/// |v_t| >= 0.01 m/s (tested).
inline constexpr double kVelocityEps = 1e-3;  ///< [m/s]
inline constexpr double kForceEps = 0.05;     ///< [N]

static_assert(validContact(kYoungModulus, kPoisson, kFriction, kDamping, kNormal, kVelocityEps,
                           kForceEps),
              "contact: E > 0, 0 <= nu < 0.5, mu >= 0, k_d >= 0, |n| = 1, eps > 0");

}  // namespace contact

// ---------------------------------------------------------------------------------------------
// task: the force-modulation task (later: paths, speeds and force profiles).
// ---------------------------------------------------------------------------------------------
namespace task {

inline constexpr double kNormalForce = 3.0;  ///< [N] desired normal force (paper: 3 N constant)

// Paths on the surface plane, centred on config::contact::kPoint (the paper's and issue 6's).
inline constexpr double kCircleRadius = 0.05;  ///< [m]
inline constexpr double kCirclePeriod = 20.0;  ///< [s] one lap
inline constexpr double kEightSize = 0.05;     ///< [m] lemniscate of Gerono half-width
inline constexpr double kEightPeriod = 20.0;   ///< [s] one figure
inline constexpr double kLineLength = 0.10;    ///< [m] there and back
inline constexpr double kLinePeriod = 20.0;    ///< [s] there and back
/// In-plane direction of the line and of the figure-eight's long axis (projected onto the
/// surface plane and normalised).
inline constexpr Vec3 kPathAxis{1.0, 0.0, 0.0};
/// [m] a customer's table path (firmware --task FILE.csv) runs periodically: its last point
/// must be this close to its first.
inline constexpr double kTablePathClosure = 1e-3;

// Force profiles.
inline constexpr double kForceRampTime = 2.0;        ///< [s] 0 -> kNormalForce for the ramp
inline constexpr double kForceSineAmplitude = 1.0;   ///< [N]
inline constexpr double kForceSineFrequency = 0.25;  ///< [Hz]
/// [rad] a posture above the pad with the tool roughly normal to it: the start of IK searches.
inline constexpr std::array<double, robot::kNq> kNominalPosture{0.0, 0.6, 0.0, -1.5, 0.0, 1.0, 0.0};

static_assert(kNormalForce > 0, "task: the desired normal force presses (F_n > 0)");
static_assert(kCircleRadius > 0 && kCirclePeriod > 0 && kEightSize > 0 && kEightPeriod > 0 &&
                  kLineLength > 0 && kLinePeriod > 0 && norm2(kPathAxis) > 0 &&
                  kTablePathClosure > 0,
              "task: path sizes, periods and axis");
static_assert(notParallel(contact::kNormal, kPathAxis),
              "task: kPathAxis must not be along the surface normal");
static_assert(kForceRampTime > 0 && kForceSineAmplitude >= 0 && kForceSineFrequency >= 0 &&
                  kForceSineAmplitude < kNormalForce,
              "task: force profiles stay pressing");

}  // namespace task

// ---------------------------------------------------------------------------------------------
// ik: damped least-squares inverse kinematics (posture search of the demo; later the IK block).
// ---------------------------------------------------------------------------------------------
namespace ik {

inline constexpr int kIterations = 200;      ///< [-] cap
inline constexpr double kDamping = 1e-6;     ///< [m^2] Levenberg damping of J J^T
inline constexpr double kTolerance = 1e-12;  ///< [m], [rad] on the pose error

// The ADMM's IK block (planner/solver/differential_ik.hpp), per knot and call.
inline constexpr int kBlockIterations = 20;     ///< [-] damped least-squares steps per knot
inline constexpr double kStepTolerance = 1e-7;  ///< [rad] on |dq|_inf (0.1 um at the tip)
inline constexpr int kLineSearchSteps = 20;     ///< [-] halvings of a step

static_assert(kIterations > 0 && kDamping >= 0 && kTolerance > 0, "ik: cap, damping, tolerance");
static_assert(kBlockIterations > 0 && kStepTolerance > 0 && kLineSearchSteps > 0,
              "ik: block caps and tolerances");

}  // namespace ik

// ---------------------------------------------------------------------------------------------
// horizon: the planner's time grid.
// ---------------------------------------------------------------------------------------------
namespace horizon {

inline constexpr double kDt = 0.02;  ///< [s] planner knot spacing (paper: 0.02 s)
inline constexpr int kKnots = 50;    ///< [-] N, knots over the horizon (paper: 1 s)

static_assert(validHorizon(kDt, kKnots), "horizon: dt and N positive");

}  // namespace horizon

// ---------------------------------------------------------------------------------------------
// offline: the paper's open-loop case (firmware modes offline and offline_fc): the whole task
// optimised once by the ADMM before the run, then executed without replanning.
// ---------------------------------------------------------------------------------------------
namespace offline {

/// [-] knots of the whole-task plan: 20 s at horizon::kDt, the paper's tasks (a task of the
/// offline modes may be at most this long).
inline constexpr int kKnots = 1000;
/// [-] ADMM iterations of that solve (DDP iterations per ADMM iteration: config::admm's):
/// each costs ~70 ms on the 1000 knots here.
inline constexpr int kAdmmIterations = 30;

static_assert(kKnots >= horizon::kKnots && kAdmmIterations > 0,
              "offline: the whole task is at least one horizon; iterations positive");

}  // namespace offline

// ---------------------------------------------------------------------------------------------
// cost: weights of the optimal control problem (paper Formulation 1), planner/ocp/cost.hpp.
// ---------------------------------------------------------------------------------------------
namespace cost {

inline constexpr double kForce = 10.0;        ///< [1/N^2] Q_F on (F_n - F_d)^2
inline constexpr double kPosition = 1e4;      ///< [1/m^2] W_p on |p_c - p_d|^2
inline constexpr double kOrientation = 10.0;  ///< [-] on |z_tool + n|^2 (tool normal to the pad)
inline constexpr double kVelocity = 1e-2;     ///< [s^2/rad^2] on |qd|^2 (damps the null space)
/// [1/(N m)^2] R on (u - u_nominal)^2 per joint; u_nominal is the gravity torque of the knot.
inline constexpr std::array<double, robot::kNq> kTorque{1e-3, 1e-3, 1e-3, 1e-3, 1e-2, 1e-2, 1e-2};
inline constexpr double kTerminalScale = 10.0;  ///< [-] terminal weights = scale x stage

/// [N] bounds of the normal force in the optimal control problem (the force set of the paper).
inline constexpr double kNormalForceMin = 0.0;
inline constexpr double kNormalForceMax = 15.0;

static_assert(kNormalForceMin >= 0 && kNormalForceMin < kNormalForceMax, "cost: force bounds");
static_assert(kForce >= 0 && kPosition >= 0 && kOrientation >= 0 && kVelocity >= 0 &&
                  kTerminalScale >= 0 && allNonNegative(kTorque),
              "cost: weights are non-negative");

}  // namespace cost

// ---------------------------------------------------------------------------------------------
// integration: the planner's discrete coupled dynamics (planner/model/coupled_dynamics.hpp).
// ---------------------------------------------------------------------------------------------
namespace integration {

/// The friction channel is implicit in each step (a 3x3 Newton solve): near sticking the
/// smoothed friction acts as a damper of mu F_n / eps_v (~1000 N s/m) that an explicit step
/// at 0.02 s would amplify.
inline constexpr int kFrictionNewtonIterations = 30;       ///< [-] cap per step
inline constexpr double kFrictionNewtonTolerance = 1e-10;  ///< [N] on the residual force
inline constexpr int kFrictionLineSearchHalvings = 30;     ///< [-] backtracking cap per iterate
inline constexpr double kFrictionArmijo = 1e-4;  ///< [-] sufficient decrease of |r| per step

static_assert(kFrictionNewtonIterations >= 1 && kFrictionNewtonTolerance > 0 &&
                  kFrictionLineSearchHalvings >= 0 && kFrictionArmijo > 0 && kFrictionArmijo < 1,
              "integration: Newton caps and tolerance positive");

}  // namespace integration

// ---------------------------------------------------------------------------------------------
// ilqr: the DDP/iLQR solver (planner/solver/ilqr.hpp).
// ---------------------------------------------------------------------------------------------
namespace ilqr {

inline constexpr int kMaxIterations = 50;            ///< [-]
inline constexpr double kCostTolerance = 1e-9;       ///< [-] relative cost change to stop
inline constexpr double kGradientTolerance = 1e-8;   ///< [-] max |k| of the feed-forward to stop
inline constexpr double kRegularizationInit = 1e-6;  ///< [-] Levenberg-Marquardt mu on Q_uu
inline constexpr double kRegularizationMin = 1e-9;
inline constexpr double kRegularizationMax = 1e9;
inline constexpr double kRegularizationFactor = 10.0;  ///< [-] raise/lower factor
inline constexpr int kLineSearchSteps = 10;            ///< [-] halvings of the step
inline constexpr double kLineSearchArmijo = 1e-4;      ///< [-] accepted fraction of the prediction

static_assert(kMaxIterations > 0 && kCostTolerance > 0 && kGradientTolerance > 0 &&
                  kRegularizationMin > 0 && kRegularizationMin <= kRegularizationInit &&
                  kRegularizationInit <= kRegularizationMax && kRegularizationFactor > 1 &&
                  kLineSearchSteps >= 1 && kLineSearchArmijo > 0 && kLineSearchArmijo < 1,
              "ilqr: caps, tolerances and regularisation ordered");

}  // namespace ilqr

// ---------------------------------------------------------------------------------------------
// projection: the ADMM projection block (planner/ocp/projection.hpp).
// ---------------------------------------------------------------------------------------------
namespace projection {

inline constexpr int kConeNewtonIterations = 100;  ///< [-] cap on the cone multiplier's Newton
inline constexpr double kConeTolerance = 1e-14;    ///< [-] on phi, relative to the point's scale

/// The box-constrained QP inside the knot projection (7 velocities; an active-set method).
inline constexpr int kBoxQpIterations = 50;  ///< [-] cap (a 7-variable QP needs a handful)

/// [rad], [rad/s] how far outside its joint boxes a measured initial state may be before the
/// planner refuses it (encoder noise at a limit is not an infeasible state).
inline constexpr double kInitialStateTolerance = 1e-3;

static_assert(kBoxQpIterations >= 1, "projection: box QP cap");
static_assert(kInitialStateTolerance >= 0, "projection: initial state tolerance");

}  // namespace projection

// ---------------------------------------------------------------------------------------------
// admm: the three-block ADMM of the paper (planner/solver/admm.hpp), scaled form.
// ---------------------------------------------------------------------------------------------
namespace admm {

/// Penalties of the consistency constraints (paper rho_j, rho_u, rho_f).
/// rho_j near the pose weight seen in joint space (W_p x lever^2 ~ 1e4 x 0.5^2): smaller and
/// the IK block's pose reaches the DDP block only slowly; rho_f small, or the copy of a
/// still start pins the velocities.
inline constexpr double kRhoJoint = 3e3;    ///< [1/rad^2] q = q_bar, q_hat = q_bar
inline constexpr double kRhoTorque = 1e-2;  ///< [1/(N m)^2] u = u_bar
inline constexpr double kRhoLambda = 1e-1;  ///< [-] (qd, F) = lambda_bar (rad/s and N mixed)

/// Stopping (Boyd et al. 2011, sec. 3.3) on the root-mean-square residuals over the horizon:
/// |r|_2 / sqrt(p) <= eps_abs + eps_rel max(|Ax|, |Bz|) / sqrt(p) for the primal (a
/// consistency violation in rad, N m, rad/s, N) and |s|_2 / sqrt(n) <= eps_dual for the dual
/// (s = rho dz, a cost gradient). Both are needed: from a consistent start the primal residual
/// is small at once while the copies still move (the dual catches that).
inline constexpr double kPrimalTolerance = 1e-2;  ///< paper: 1e-2
inline constexpr double kDualTolerance = 1e-2;
inline constexpr double kRelativeTolerance = 0.0;

/// Caps of an offline solve (the solver comparison) ...
inline constexpr int kMaxIterations = 100;  ///< [-] ADMM iterations
inline constexpr int kDdpIterations = 10;   ///< [-] DDP iterations per ADMM iteration (paper)
/// ... and of one MPC solve (warm started; paper: 5 ADMM x 10 DDP). Warm started, one DDP
/// iteration per ADMM iteration suffices (primal residual ~3e-5 at every solve of the circle).
inline constexpr int kMpcIterations = 4;
inline constexpr int kMpcDdpIterations = 1;

/// Over-relaxation (Boyd et al. 2011, sec. 3.4.3): alpha x + (1 - alpha) z_old replaces the
/// blocks' outputs in the projection and dual updates; 1 is plain ADMM, 1.5-1.8 often faster.
inline constexpr double kRelaxation = 1.0;

/// Residual balancing (Boyd et al. 2011, sec. 3.4.1): rho_b *= tau when the primal residual of
/// block b exceeds ratio x its dual residual, rho_b /= tau in the opposite case.
inline constexpr bool kResidualBalancing = false;
inline constexpr double kBalanceRatio = 10.0;  ///< [-] mu
inline constexpr double kBalanceFactor = 2.0;  ///< [-] tau

static_assert(kRhoJoint > 0 && kRhoTorque > 0 && kRhoLambda > 0, "admm: penalties positive");
static_assert(kPrimalTolerance > 0 && kDualTolerance > 0 && kRelativeTolerance >= 0,
              "admm: tolerances");
static_assert(kMaxIterations > 0 && kDdpIterations > 0 && kMpcIterations > 0 &&
                  kMpcDdpIterations > 0,
              "admm: caps");
static_assert(kBalanceRatio > 1 && kBalanceFactor > 1, "admm: residual balancing");
static_assert(kRelaxation > 0 && kRelaxation < 2, "admm: over-relaxation in (0, 2)");

}  // namespace admm

// ---------------------------------------------------------------------------------------------
// mpc: the asynchronous receding-horizon planner (planner/mpc, run by the firmware's planner
// thread; paper Fig. 5).
// ---------------------------------------------------------------------------------------------
namespace mpc {

/// [s] a plan starts this long after the measurement it was solved from (the expected solve
/// time; the control thread drops the knots already past). A warm MPC solve takes ~2.3 ms here.
inline constexpr double kExpectedSolveTime = 0.005;
/// [Hz] the planner replans at least this often; a solve longer than 1 / kMinRate is stopped,
/// discarded and counted (the last good plan goes on). Paper: 5 Hz; ours: 50 Hz or more.
inline constexpr double kMinRate = 50.0;
/// [Hz] and at most this often (0: as fast as it can); spares the planner's core on a fast PC.
inline constexpr double kMaxRate = 200.0;
/// [-] caps of one MPC solve in the firmware: ADMM iterations, DDP iterations per ADMM
/// iteration. config::admm's MPC caps (4 x 1, the solver benchmark's) keep the open-loop
/// receding-horizon test on the nominal model on the path, but not the closed loop on the
/// simulator: with one DDP iteration per ADMM iteration each plan moves too little towards the
/// measured state and the redundant joints drift until a fault (measured on the 3 N circle:
/// 4 x 1, 6 x 2 and 20 x 1 fault within 2-3 s; 2 x 3, 3 x 2, 3 x 3 and 1 x 5 track with a
/// force RMSE of 0.05-0.08 N). 3 x 3 leaves a margin on both.
inline constexpr int kAdmmIterations = 3;
inline constexpr int kDdpIterations = 3;
/// [-] ADMM variant of the MPC: 0 3-block consensus (the paper's), 1 3-block sequential,
/// 2 2-block sequential.
inline constexpr int kVariant = 0;

static_assert(kExpectedSolveTime >= 0 && kExpectedSolveTime < horizon::kDt * horizon::kKnots,
              "mpc: the solve delay fits in the horizon");
static_assert(kMinRate > 0 && (kMaxRate == 0 || kMaxRate >= kMinRate), "mpc: rates");
static_assert(kVariant >= 0 && kVariant <= 2, "mpc: variant 0, 1 or 2");
static_assert(kAdmmIterations >= 1 && kDdpIterations >= 1, "mpc: solve caps");

}  // namespace mpc

// ---------------------------------------------------------------------------------------------
// penalty: the "vanilla DDP" baseline, every constraint as a quadratic penalty on its violation
// (planner/ocp/penalty_problem.hpp). Large enough that a violation of 1e-2 costs more than the
// tracking terms gain from it.
// ---------------------------------------------------------------------------------------------
namespace penalty {

inline constexpr double kJoint = 1e6;     ///< [1/rad^2]
inline constexpr double kVelocity = 1e5;  ///< [s^2/rad^2]
inline constexpr double kTorque = 1e3;    ///< [1/(N m)^2]
inline constexpr double kForce = 1e4;     ///< [1/N^2]
inline constexpr double kContact = 1e4;   ///< [1/N^2]

static_assert(kJoint > 0 && kVelocity > 0 && kTorque > 0 && kForce > 0 && kContact > 0,
              "penalty: weights positive");

}  // namespace penalty

// ---------------------------------------------------------------------------------------------
// link: the robot and sensor links on their real wire formats (firmware/link, WIRE.md): UDP
// endpoints, the F/T sensor's calibration and how old its data may get.
// ---------------------------------------------------------------------------------------------
namespace link {

/// True if text is a dotted quad "a.b.c.d" with each part 0..255 (the layering keeps config
/// free of rt/, so this does not use rt::parseIpv4; the link checks it again at start-up).
template <std::size_t N>
constexpr bool dottedQuad(const char (&text)[N]) {
  int parts = 0;
  int digits = 0;
  int value = 0;
  for (std::size_t i = 0; i + 1 < N; ++i) {
    const char c = text[i];
    if (c == '.') {
      if (digits == 0) return false;
      ++parts;
      digits = 0;
      value = 0;
    } else if (c >= '0' && c <= '9') {
      value = value * 10 + (c - '0');
      if (++digits > 3 || value > 255) return false;
    } else {
      return false;
    }
  }
  return digits > 0 && parts == 3 && text[N - 1] == '\0';
}

/// KUKA FRI 1.x: the client binds kFriLocalPort and talks to the controller (its KONI port).
inline constexpr char kRobotAddress[] = "192.170.10.2";  ///< KUKA's default KONI address
inline constexpr char kFriBindAddress[] = "0.0.0.0";     ///< local interface of the client
inline constexpr int kFriRobotPort = 30200;              ///< FRI default, both ends
inline constexpr int kFriLocalPort = 30200;
/// [s] no monitoring message for this long: the link reports the robot lost (5 periods at the
/// slowest sendPeriod of 10 ms; KUKA's torque example wants a command at least every 5 ms).
inline constexpr double kFriReceiveTimeout = 0.05;
/// Kernel arrival stamps on the FRI socket (SO_TIMESTAMPNS): the firmware then reports how long
/// each monitoring message waited before the control thread took it (its wake-up latency, which
/// the robot counts against the answer but the thread's own clock cannot see).
inline constexpr bool kFriReceiveTimestamps = true;
/// The control thread waits for the robot's message by re-reading the socket instead of
/// sleeping (rt::UdpOptions::spin_wait; firmware --spin-wait): no wake-up from an idle CPU, at
/// the price of its whole core. Off by default: right for an isolated core only.
inline constexpr bool kFriSpinWait = false;

/// ATI Net F/T box, RDT over UDP.
inline constexpr char kSensorAddress[] = "192.168.1.1";  ///< ATI's factory default
inline constexpr int kRdtPort = 49152;                   ///< RDT port, fixed by ATI
/// [counts/N], [counts/(N m)] from the box's calibration page (1e6 is the common default).
inline constexpr double kCountsPerForce = 1e6;
inline constexpr double kCountsPerTorque = 1e6;
/// [-] RDT sample count of the start request (0 = stream until stopped).
inline constexpr int kRdtSampleCount = 0;
/// [s] F/T data older than this is stale (a supervisor fault): 10 samples at the typical
/// 1 kHz, short against the contact dynamics the force loop reacts to.
inline constexpr double kFtStaleTimeout = 0.01;
/// [-] RDT datagrams one poll drains at most (the newest kept, the rest superseded): bounds the
/// cost of a flood to one cycle (about a microsecond each); 64 covers 7 kHz streaming polled at
/// 1 kHz with a 9 ms stall queued.
inline constexpr int kRdtMaxDrainPerPoll = 64;

static_assert(dottedQuad(kRobotAddress) && dottedQuad(kFriBindAddress) &&
                  dottedQuad(kSensorAddress),
              "link: addresses must be dotted quads a.b.c.d with parts 0..255");
static_assert(kFriRobotPort > 0 && kFriRobotPort <= 65535 && kFriLocalPort > 0 &&
                  kFriLocalPort <= 65535 && kRdtPort > 0 && kRdtPort <= 65535,
              "link: ports in 1..65535");
static_assert(kCountsPerForce > 0 && kCountsPerTorque > 0, "link: counts per unit positive");
static_assert(kRdtSampleCount >= 0, "link: RDT sample count >= 0 (0 = infinite)");
static_assert(kFriReceiveTimeout > 0 && kFtStaleTimeout > 0, "link: timeouts positive");
static_assert(kRdtMaxDrainPerPoll >= 1, "link: an RDT poll drains at least one datagram");

}  // namespace link

// ---------------------------------------------------------------------------------------------
// sim_link: the simulator's side of the links (tools/kuka_sim: the KUKA controller's FRI side,
// the ATI box's RDT side, fault injection, clocks). KUKA publishes no quality thresholds, so
// these are the simulator's own choices (see tools/kuka_sim/fri_robot_side.hpp).
// ---------------------------------------------------------------------------------------------
namespace sim_link {

inline constexpr int kSendPeriodMs = 1;       ///< [ms] FRI sendPeriod (1, 2, 5 or 10)
inline constexpr int kReceiveMultiplier = 1;  ///< [-] the client answers every M periods
/// [s] commanding with no valid command for this long ends commanding and holds the arm
/// (KUKA's torque example: a command at least every 5 ms).
inline constexpr double kCommandTimeout = 0.005;
/// [-] periods over which the client's timeliness is graded (WIRE.md: the last 100).
inline constexpr int kQualityWindow = 100;
/// [-] fractions of on-time periods in the window for each quality grade (below FAIR: POOR).
inline constexpr double kQualityExcellent = 0.99;
inline constexpr double kQualityGood = 0.95;
inline constexpr double kQualityFair = 0.80;
/// [-] consecutive valid, on-time commands that move COMMANDING_WAIT to COMMANDING_ACTIVE.
inline constexpr int kCommandingEntryCount = 10;
/// [-] monitoring messages whose send times are kept to match reflected counters (a power of
/// two; an answer reflecting an older message is stale).
inline constexpr int kSendHistory = 128;
/// The simulated robot's FRI endpoint (loopback) and the client it talks to.
inline constexpr char kRobotBindAddress[] = "127.0.0.1";
inline constexpr int kRobotPort = 30201;  ///< not 30200: the client binds that on loopback
inline constexpr char kClientAddress[] = "127.0.0.1";
inline constexpr int kClientPort = 30200;
/// The simulated Net F/T box's endpoint.
inline constexpr char kSensorBindAddress[] = "127.0.0.1";
inline constexpr int kSensorPort = 49152;
inline constexpr double kRdtRate = 1000.0;  ///< [Hz] record rate (ATI: up to 7000)
/// [N], [N m] Gaussian noise sigma of each force / torque axis (a mini45 reads about 0.02 N).
inline constexpr double kForceNoiseSigma = 0.02;
inline constexpr double kTorqueNoiseSigma = 0.0005;
inline constexpr unsigned long long kNoiseSeed = 1;  ///< [-] sensor noise PRNG seed
inline constexpr unsigned long long kFaultSeed = 2;  ///< [-] fault injection PRNG seed
/// [-] datagrams a fault filter can hold back at once (delay, reorder, duplicate).
inline constexpr int kFaultMaxHeld = 32;
/// [-] datagrams one receive pump drains at most (bounds what a flood costs a period).
inline constexpr int kMaxDrainPerPeriod = 64;
/// [s] lockstep: wall time the simulator waits for the answer before advancing anyway, so that
/// a silent client still sees simulated time pass (and the command timeout fires).
inline constexpr double kLockstepWallTimeout = 0.02;

static_assert(kSendPeriodMs == 1 || kSendPeriodMs == 2 || kSendPeriodMs == 5 || kSendPeriodMs == 10,
              "sim_link: sendPeriod of 1, 2, 5 or 10 ms");
static_assert(kReceiveMultiplier >= 1 && kCommandTimeout > 0, "sim_link: multiplier, timeout");
static_assert(kQualityWindow >= 1 && kQualityFair > 0 && kQualityFair <= kQualityGood &&
                  kQualityGood <= kQualityExcellent && kQualityExcellent <= 1,
              "sim_link: quality thresholds 0 < fair <= good <= excellent <= 1");
static_assert(kCommandingEntryCount >= 1, "sim_link: commanding entry count >= 1");
static_assert(kSendHistory >= 2 && (kSendHistory & (kSendHistory - 1)) == 0,
              "sim_link: send history a power of two");
static_assert(link::dottedQuad(kRobotBindAddress) && link::dottedQuad(kClientAddress) &&
                  link::dottedQuad(kSensorBindAddress),
              "sim_link: addresses must be dotted quads");
static_assert(kRobotPort > 0 && kRobotPort <= 65535 && kClientPort > 0 && kClientPort <= 65535 &&
                  kSensorPort > 0 && kSensorPort <= 65535,
              "sim_link: ports in 1..65535");
static_assert(kRdtRate > 0 && kRdtRate <= 7000, "sim_link: RDT rate in (0, 7000] Hz");
static_assert(kForceNoiseSigma >= 0 && kTorqueNoiseSigma >= 0, "sim_link: noise sigma >= 0");
static_assert(kFaultMaxHeld >= 2 && kMaxDrainPerPeriod >= 1 && kLockstepWallTimeout > 0,
              "sim_link: fault queue, drain, lockstep timeout");

}  // namespace sim_link

// ---------------------------------------------------------------------------------------------
// ipopt: the direct-collocation baseline (tools/baselines/ipopt_collocation.hpp), an offline
// comparison solved by Debian's Ipopt 3.11.9 with a limited-memory (L-BFGS) Hessian.
// ---------------------------------------------------------------------------------------------
namespace ipopt {

inline constexpr double kTolerance = 1e-6;  ///< [-] tol: scaled overall KKT error to converge
/// [state units: rad, rad/s, N] constr_viol_tol: the unscaled constraint violation (defects,
/// initial state, force and contact rows) at convergence, acceptable or not.
inline constexpr double kConstraintTolerance = 1e-8;
inline constexpr double kAcceptableTolerance = 1e-4;  ///< [-] acceptable_tol
inline constexpr int kAcceptableIterations = 15;      ///< [-] acceptable_iter in a row to stop
inline constexpr int kMaxIterations = 5000;           ///< [-] max_iter (N = 50: ~2200 needed)
inline constexpr double kMaxCpuTime = 600.0;          ///< [s] max_cpu_time
inline constexpr int kLimitedMemoryHistory = 6;       ///< [-] L-BFGS pairs kept
inline constexpr int kPrintLevel = 0;                 ///< [-] 0 (silent) .. 12
/// mu_strategy adaptive (else monotone): on the arm task the monotone barrier stalls.
inline constexpr bool kAdaptiveBarrier = true;
/// [-] floor of the variable scaling by sqrt(diag of the cost's Gauss-Newton Hessian) at the
/// guess (0: Ipopt's gradient-based scaling). Without it L-BFGS does not converge in 3000
/// iterations on the arm task; with it in about 1000-2500.
inline constexpr double kScalingFloor = 0.1;
/// The only sparse solver of Debian's build (HSL's ma27/ma57 are not packaged).
inline constexpr char kLinearSolver[] = "mumps";

static_assert(kTolerance > 0 && kConstraintTolerance > 0 && kAcceptableTolerance >= kTolerance &&
                  kAcceptableIterations >= 0 && kMaxIterations > 0 && kMaxCpuTime > 0 &&
                  kLimitedMemoryHistory >= 1 && kPrintLevel >= 0 && kPrintLevel <= 12 &&
                  kScalingFloor >= 0 && sizeof(kLinearSolver) > 1,
              "ipopt: tolerances and caps positive, print level 0..12, a linear solver named");

}  // namespace ipopt

// ---------------------------------------------------------------------------------------------
// jitter: defaults of the wake-up latency test tools/rt_jitter (cyclictest's defaults where it
// has them: -i 1000, one thread), each overridable on its command line.
// ---------------------------------------------------------------------------------------------
namespace jitter {

inline constexpr int kPeriodUs = 1000;      ///< [us] measurement period (cyclictest -i)
inline constexpr int kPriority = 80;        ///< [-] SCHED_FIFO priority, the control thread's
inline constexpr double kDurationS = 10.0;  ///< [s] per measurement (ours, then cyclictest's)
inline constexpr int kThreads = 1;          ///< [-] measurement threads
/// [-] 1 us bins, so 0..10 ms; later samples go to an overflow bin (max stays exact). Also
/// cyclictest's -h, so that both percentiles come from the same bins.
inline constexpr std::size_t kHistogramBins = 10000;
inline constexpr std::size_t kStackBytes = 262144;  ///< [B] (256 KiB) per thread, prefaulted

static_assert(kPeriodUs > 0 && kDurationS > 0 && kThreads >= 1,
              "jitter: period, duration, threads");
static_assert(kPriority >= 1 && kPriority <= 99, "jitter: SCHED_FIFO priority in 1..99");
static_assert(kHistogramBins >= static_cast<std::size_t>(kPeriodUs),
              "jitter: the histogram covers at least one period (misses are counted from it)");
static_assert(kStackBytes >= 65536, "jitter: stack of at least 64 KiB");

}  // namespace jitter

// ---------------------------------------------------------------------------------------------
// sim: the MuJoCo plant of tools/kuka_sim (plant.hpp): the FRI torque-mode emulation, the
// explicit contact law's extra parameters (beyond config::contact) and the pad's pulsing.
// ---------------------------------------------------------------------------------------------
namespace sim {

inline constexpr double kTimeStep = 0.001;  ///< [s] plant step = FRI sendPeriod (1 ms)

/// Joint impedance about q_cmd in FRI torque mode, as a Sunrise application would set it for
/// torque control: soft, so that the torque overlay (the planner's) does the work.
/// [N m/rad] K_j and [N m s/rad] D_j.
inline constexpr std::array<double, robot::kNq> kJointStiffness{200, 200, 150, 150, 50, 30, 30};
inline constexpr std::array<double, robot::kNq> kJointDamping{20, 20, 10, 10, 4, 2, 2};
/// Position mode: a stiff PD about q_cmd (plus gravity), standing in for KUKA's position servo.
/// [N m/rad] and [N m s/rad]; explicit at 1 ms with the 0.05 kg m^2 armature: stable.
inline constexpr std::array<double, robot::kNq> kPositionStiffness{2e4, 2e4, 1e4, 1e4,
                                                                   5e3, 2e3, 2e3};
inline constexpr std::array<double, robot::kNq> kPositionDamping{200, 200, 100, 100, 40, 15, 15};

/// [s/m] Hunt-Crossley alpha: F_n = F_hertz (1 + 3/2 alpha dd/dt); silicone rubbers: 0.1-1.
inline constexpr double kHuntCrossleyDamping = 0.5;
/// [N/m] tangential (bristle) stiffness of the stick phase: at 3 N and mu 0.45 the tip sticks
/// within 0.14 mm of travel, well below the 1 mm scale of the paths' errors.
inline constexpr double kBristleStiffness = 1e4;

/// The pad's pulsing along its normal (the paper's non-static case is 3 mm at 1 Hz).
inline constexpr double kPulseFrequency = 1.0;  ///< [Hz]
inline constexpr double kPulseAmplitude = 0.0;  ///< [m] 0 = static surface (paper: 0.003)
/// The pad's servo (1 kg on its slide): PD + gravity + acceleration feed-forward, critically
/// damped at 200 rad/s (0.2 rad per 1 ms step: the explicit loop is far from unstable).
inline constexpr double kPadStiffness = 4e4;  ///< [N/m]
inline constexpr double kPadDamping = 400.0;  ///< [N s/m]

/// [m] the simulator starts the arm at rest with the tip centre this far above the task's
/// contact point along the pad normal (plus the tip radius): clear of the pad, inside the
/// firmware's approach.
inline constexpr double kStartClearance = 0.05;
/// [-] the ground-truth CSV takes every k-th period (1: all, 1 kHz).
inline constexpr int kTruthEvery = 1;

static_assert(kTimeStep > 0 && kTimeStep <= 0.01, "sim: step in (0, 10 ms]");
static_assert(kStartClearance >= 0 && kTruthEvery >= 1, "sim: start clearance, truth decimation");
static_assert(allNonNegative(kJointStiffness) && allNonNegative(kJointDamping) &&
                  allNonNegative(kPositionStiffness) && allNonNegative(kPositionDamping),
              "sim: joint gains non-negative");
static_assert(kHuntCrossleyDamping >= 0 && kBristleStiffness > 0, "sim: contact law parameters");
static_assert(kPulseFrequency > 0 && kPulseAmplitude >= 0 && kPadStiffness > 0 && kPadDamping >= 0,
              "sim: pulse and pad servo");

}  // namespace sim

// ---------------------------------------------------------------------------------------------
// sysid: identification of the pad (tools/sysid, paper section VI-B): E from indentation by
// non-linear least squares on the Hertz law, mu and k_d from sliding by robust least squares.
// ---------------------------------------------------------------------------------------------
namespace sysid {

/// [N] a sample is in contact above this normal force: 10 sigma of the F/T noise (0.02 N), so
/// the flat foot of the Hertz law, where the contact height is ill-determined, stays out.
inline constexpr double kContactForce = 0.2;
/// [-] fewer in-contact samples than this: the data has no contact to fit (a status).
inline constexpr int kMinSamples = 20;
/// [m/s] sliding samples below this speed are sticking, not sliding, and left out.
inline constexpr double kMinSlidingSpeed = 0.002;
/// [-] Levenberg-Marquardt iterations of the Hertz fit, and its relative step to stop.
inline constexpr int kHertzIterations = 100;
inline constexpr double kHertzTolerance = 1e-12;
/// [-] Huber's tuning constant, in robust standard deviations (1.345: 95 % efficiency on
/// Gaussian noise), its IRLS iterations and relative change to stop.
inline constexpr double kHuberK = 1.345;
inline constexpr int kIrlsIterations = 1000;
inline constexpr double kIrlsTolerance = 1e-8;
/// [-] two-sided 95 % normal quantile of the confidence intervals (samples number hundreds).
inline constexpr double kConfidenceZ = 1.959964;

/// [rows] half-width of the central difference that gives the contact point's speed from a
/// 1 kHz log: +-10 ms, long against the position noise, short against the slide's period.
inline constexpr int kSpeedWindow = 10;
/// [m] after the sliding direction reverses (or the tip stops), the contact sticks while the
/// pad's surface shears (pre-sliding; the simulator's bristle alone takes mu F_n / 1e4 N/m,
/// 0.2 mm at 5 N, but its contact also sticks now and then for a while after), so the friction
/// law is fitted only after this much travel. Measured on the simulator's slide task (truth
/// mu 0.4512, k_d 13.13): 2 mm gives mu -2.8 % and k_d +11 %, 5 mm -2.1 % / +9.4 %, 10 mm
/// -0.9 % / +5.5 % (R^2 0.98).
inline constexpr double kPreslidingTravel = 0.01;
/// [-] steady sliding: rows whose contact-point speed differs from its reference's by more than
/// this fraction are left out (a stick just released runs ahead, a sticking contact lags).
/// Measured on the slide task (truth mu 0.4512, k_d 13.13): no limit mu -0.9 % / k_d +5.5 %,
/// 0.5 +0.2 % / +1.8 %, 0.2 +0.8 % / -0.04 % (R^2 0.993), 0.05 +1.1 % / -0.7 %.
inline constexpr double kSteadySlidingTolerance = 0.2;
/// The firmware's `probe` task: cyclic indentation at the configured contact point, the
/// desired force a sine between kProbeMeanForce -/+ kProbeForceAmplitude (released to a light
/// touch, so the arm keeps contact and the pad's top is not lost), slow enough that the
/// Hunt-Crossley damping stays a small part of the force.
inline constexpr double kProbeMeanForce = 3.5;       ///< [N]
inline constexpr double kProbeForceAmplitude = 3.0;  ///< [N] 0.5 .. 6.5 N
inline constexpr double kProbeFrequency = 0.2;       ///< [Hz]
inline constexpr int kProbeCycles = 3;               ///< [-] the task's default duration
/// The firmware's `slide` task: the line there and back (config::task::kLineLength) at a
/// faster period, so that its cosine speed profile spans 0 .. pi L / T, under a slow force sine
/// of an incommensurate period, so that speeds and normal forces combine.
inline constexpr double kSlidePeriod = 8.0;           ///< [s] there and back: up to 3.9 cm/s
inline constexpr int kSlideCycles = 2;                ///< [-] the task's default duration
inline constexpr double kSlideMeanForce = 3.5;        ///< [N]
inline constexpr double kSlideForceAmplitude = 1.5;   ///< [N] 2 .. 5 N
inline constexpr double kSlideForceFrequency = 0.07;  ///< [Hz]

static_assert(kContactForce > 0 && kMinSamples >= 3 && kMinSlidingSpeed > 0 && kSpeedWindow >= 1 &&
                  kPreslidingTravel >= 0 && kSteadySlidingTolerance > 0,
              "sysid: data");
static_assert(kProbeMeanForce - kProbeForceAmplitude >= kContactForce && kProbeFrequency > 0 &&
                  kProbeCycles >= 1,
              "sysid: the probe keeps contact");
static_assert(kSlidePeriod > 0 && kSlideCycles >= 1 && kSlideForceFrequency > 0 &&
                  kSlideMeanForce - kSlideForceAmplitude >= kContactForce,
              "sysid: the slide keeps contact");
static_assert(kHertzIterations > 0 && kHertzTolerance > 0 && kHuberK > 0 && kIrlsIterations > 0 &&
                  kIrlsTolerance > 0 && kConfidenceZ > 0,
              "sysid: fits");

}  // namespace sysid

}  // namespace config
