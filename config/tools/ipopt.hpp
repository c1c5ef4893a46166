#pragma once
// ipopt: the direct-collocation baseline (tools/baselines/ipopt_collocation.hpp), an offline
// comparison solved by Debian's Ipopt 3.11.9 with a limited-memory (L-BFGS) Hessian: Ipopt's
// tolerances [-] (constraints in the state's units), caps [-], CPU time [s]. A tool's
// settings: the firmware never includes this.

namespace config::ipopt {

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

}  // namespace config::ipopt
