#pragma once
// solver: the planner's solvers, as iteration caps [-], tolerances (in their quantities'
// units, given per value) and penalties: the damped least-squares IK (config::ik), the DDP/iLQR
// (config::ilqr), the ADMM's projection block (config::projection) and the three-block ADMM
// itself (config::admm).

// ---------------------------------------------------------------------------------------------
// ik: damped least-squares inverse kinematics: the task's start posture
// (planner/mpc/task_posture.hpp) and the ADMM's IK block (planner/solver/differential_ik.hpp).
// ---------------------------------------------------------------------------------------------
namespace config::ik {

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

}  // namespace config::ik

// ---------------------------------------------------------------------------------------------
// ilqr: the DDP/iLQR solver (planner/solver/ilqr.hpp).
// ---------------------------------------------------------------------------------------------
namespace config::ilqr {

inline constexpr int kMaxIterations = 50;            ///< [-]
inline constexpr double kCostTolerance = 1e-9;       ///< [-] relative cost change to stop
inline constexpr double kGradientTolerance = 1e-8;   ///< [-] max |k| of the feed-forward to stop
inline constexpr double kRegularizationInit = 1e-6;  ///< [-] Levenberg-Marquardt mu on Q_uu
inline constexpr double kRegularizationMin = 1e-9;
inline constexpr double kRegularizationMax = 1e9;
inline constexpr double kRegularizationFactor = 10.0;  ///< [-] raise/lower factor
inline constexpr int kLineSearchSteps = 10;            ///< [-] halvings of the step
inline constexpr double kLineSearchArmijo = 1e-4;      ///< [-] accepted fraction of the prediction
/// [-] the real-time iteration's full step is taken unless its rollout costs more than this
/// many times the prepared nominal's (a diverging step); then halved (kLineSearchSteps).
inline constexpr double kRtiCostGrowth = 10.0;

static_assert(kMaxIterations > 0 && kCostTolerance > 0 && kGradientTolerance > 0 &&
                  kRegularizationMin > 0 && kRegularizationMin <= kRegularizationInit &&
                  kRegularizationInit <= kRegularizationMax && kRegularizationFactor > 1 &&
                  kLineSearchSteps >= 1 && kLineSearchArmijo > 0 && kLineSearchArmijo < 1 &&
                  kRtiCostGrowth >= 1,
              "ilqr: caps, tolerances and regularisation ordered");

}  // namespace config::ilqr

// ---------------------------------------------------------------------------------------------
// projection: the ADMM projection block (planner/ocp/projection.hpp).
// ---------------------------------------------------------------------------------------------
namespace config::projection {

inline constexpr int kConeNewtonIterations = 100;  ///< [-] cap on the cone multiplier's Newton
inline constexpr double kConeTolerance = 1e-14;    ///< [-] on phi, relative to the point's scale

/// The box-constrained QP inside the knot projection (7 velocities; an active-set method).
inline constexpr int kBoxQpIterations = 50;  ///< [-] cap (a 7-variable QP needs a handful)

/// [rad], [rad/s] how far outside its joint boxes a measured initial state may be before the
/// planner refuses it (encoder noise at a limit is not an infeasible state).
inline constexpr double kInitialStateTolerance = 1e-3;

static_assert(kBoxQpIterations >= 1, "projection: box QP cap");
static_assert(kInitialStateTolerance >= 0, "projection: initial state tolerance");

}  // namespace config::projection

// ---------------------------------------------------------------------------------------------
// admm: the three-block ADMM of the paper (planner/solver/admm.hpp), scaled form.
// ---------------------------------------------------------------------------------------------
namespace config::admm {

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

}  // namespace config::admm
