#pragma once
// The direct-collocation baseline of the solver comparison (issue 3): Formulation 1 on the
// planner's models as a trapezoidal collocation NLP, solved by Ipopt (Debian's 3.11.9, MUMPS,
// limited-memory Hessian). Offline only: it allocates, and Ipopt's timing is not real time.
//
// Decision variables z = [x_0, u_0, x_1, u_1, ..., x_N, u_N] (24 per knot). Trapezoidal
// collocation needs the control at both ends of every interval, so there are N + 1 controls;
// u_N enters only the last defect (not the cost, which like the iLQR's counts u_0..u_{N-1}).
//   min  sum_{k<N} l(x_k, u_k, target_k) + l_N(x_N, target_N)          (planner/ocp/cost.hpp)
//   s.t. x_0 = x0
//        x_{k+1} - x_k - dt/2 (f(x_k, u_k) + f(x_{k+1}, u_{k+1})) = 0,  f = continuousDynamics
//        F_n_min <= n.F_k <= F_n_max,   g(x_k; e_k, kappa_k) <= 0       (contact_constraint.hpp)
//        q_min <= q_k <= q_max,  |qd_k| <= qd_max,  |u_k| <= tau_max    (variable bounds)
// The constraint Jacobian is exact (continuousLinearization, the cost and contact gradients)
// and declared with its exact sparsity: the q rows of a defect touch only q and qd of its two
// knots (q-dot = qd), the qd and F rows are dense in both knots' x and u.
//
// Transcription::kPlannerStep replaces the trapezoidal defects by the planner's own discrete
// step, x_{k+1} - step(x_k, u_k) = 0 (model::stepLinearization, exact Jacobians), so that Ipopt
// solves exactly the problem the planner's solvers solve (their costs then compare; the
// trapezoidal problem's optimum is another discretisation's). u_N is then fixed at its guess
// (no defect uses it).
//
// Debian's Ipopt 3.11.9 has no TNLP::get_curr_iterate (3.14+): the per-iteration history holds
// the scalars Ipopt passes to intermediate_callback, not the iterates.

#include <IpTNLP.hpp>
#include <chrono>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "config/tools/ipopt.hpp"
#include "planner/model/contact_constraint.hpp"
#include "planner/model/continuous_linearization.hpp"
#include "planner/ocp/cost.hpp"
#include "planner/ocp/projection.hpp"

namespace reference_task {
struct ArmTask;
}

namespace baselines {

using planner::model::Vec3;
using planner::model::VecU;
using planner::model::VecX;

/// The path geometry the contact constraint needs at one knot.
struct KnotPath {
  Vec3 normal = Vec3::Zero();  ///< unit, in the surface plane, towards the centre of curvature
  double kappa = 0.0;          ///< [1/m] curvature
};

/// How the dynamics become constraints.
enum class Transcription : std::uint8_t {
  kTrapezoidal,  ///< x_{k+1} - x_k - dt/2 (f(x_k, u_k) + f(x_{k+1}, u_{k+1})) = 0
  kPlannerStep,  ///< x_{k+1} - step(x_k, u_k) = 0, the planner's discrete dynamics
};

/// One problem instance; the horizon N is targets.size() - 1 (any N >= 1, so that tests can
/// use short horizons), at model.dt.
struct CollocationProblem {
  planner::model::CoupledModel model = planner::model::CoupledModel::fromConfig();
  planner::ocp::CostWeights weights = planner::ocp::CostWeights::fromConfig();
  planner::ocp::Bounds bounds = planner::ocp::Bounds::fromRobot(model.robot);
  VecX x0 = VecX::Zero();                         ///< initial state
  std::vector<planner::ocp::KnotTarget> targets;  ///< N + 1
  std::vector<KnotPath> path;                     ///< N + 1
  std::vector<VecX> x_guess;                      ///< N + 1, initial guess of the states
  std::vector<VecU> u_guess;                      ///< N + 1, initial guess of the controls
  Transcription transcription = Transcription::kTrapezoidal;

  [[nodiscard]] int horizon() const noexcept { return static_cast<int>(targets.size()) - 1; }
};

/// The arm task of tools/reference/arm_task.hpp as a collocation problem: its start state, its
/// circle targets and path geometry, its holding torques as u_guess (u_N = u_{N-1}) and the
/// states rolled out from them with model::step as x_guess.
CollocationProblem armTaskProblem(const reference_task::ArmTask& task);

/// Ipopt's options (config::ipopt by default).
struct CollocationSettings {
  double tolerance = config::ipopt::kTolerance;
  double constraint_tolerance = config::ipopt::kConstraintTolerance;
  double acceptable_tolerance = config::ipopt::kAcceptableTolerance;
  int acceptable_iterations = config::ipopt::kAcceptableIterations;
  int max_iterations = config::ipopt::kMaxIterations;
  double max_cpu_time = config::ipopt::kMaxCpuTime;  ///< [s]
  int limited_memory_history = config::ipopt::kLimitedMemoryHistory;
  int print_level = config::ipopt::kPrintLevel;
  std::string linear_solver = config::ipopt::kLinearSolver;
  bool adaptive_barrier = config::ipopt::kAdaptiveBarrier;
  /// Variable scaling sqrt(diag of the cost's Gauss-Newton Hessian at the guess), floored;
  /// 0 leaves Ipopt's gradient-based scaling.
  double scaling_floor = config::ipopt::kScalingFloor;
};

/// Ipopt's ApplicationReturnStatus, grouped.
enum class CollocationStatus : std::uint8_t {
  kSolved,            ///< Solve_Succeeded
  kAcceptable,        ///< Solved_To_Acceptable_Level
  kInfeasible,        ///< Infeasible_Problem_Detected
  kMaxIterations,     ///< Maximum_Iterations_Exceeded or Maximum_CpuTime_Exceeded
  kStopped,           ///< User_Requested_Stop (the iteration callback returned false)
  kNotConverged,      ///< small search direction, diverging, restoration failed, feasible point
  kEvaluationFailed,  ///< Invalid_Number_Detected (a model evaluation failed or was non-finite)
  kSolverError,       ///< Ipopt's set-up or internal errors (options, memory, exceptions)
  kBadInput           ///< the problem was rejected before calling Ipopt (message says why)
};

/// One Ipopt iteration as intermediate_callback reports it.
struct CollocationIterate {
  int iteration = 0;
  double objective = 0;      ///< unscaled objective
  double inf_pr = 0;         ///< unscaled max constraint violation of the original problem
  double inf_du = 0;         ///< scaled dual infeasibility
  double mu = 0;             ///< barrier parameter
  bool restoration = false;  ///< in the restoration phase
  double time_s = 0;         ///< [s] wall time since the solve started
};

/// Called after every iteration; return false to stop the solve (kStopped).
using IterationCallback = std::function<bool(const CollocationIterate&)>;

struct CollocationResult {
  CollocationStatus status = CollocationStatus::kBadInput;
  int ipopt_status = 0;  ///< Ipopt's ApplicationReturnStatus (0 when Ipopt was not called)
  std::string message;   ///< Ipopt's name of its status, or why the input was rejected
  std::vector<VecX> x;   ///< N + 1, the last iterate (the guess if Ipopt was not called)
  std::vector<VecU> u;   ///< N + 1
  double objective = 0;
  /// Max violation at x, u of the equalities (|.|), the inequality rows and the variable
  /// bounds, evaluated by us on the unscaled problem.
  double constraint_violation = 0;
  int iterations = 0;
  double wall_time_s = 0;                   ///< [s] of the Ipopt call
  double cpu_time_s = 0;                    ///< [s] Ipopt's count of its process CPU time
  std::vector<CollocationIterate> history;  ///< one entry per iteration, from iteration 0
};

/// Solves the problem from its guess. Non-finite or inconsistent input returns kBadInput
/// without calling Ipopt.
CollocationResult solveCollocation(const CollocationProblem& problem,
                                   const IterationCallback& callback = {},
                                   const CollocationSettings& settings = {});

/// The objective of the problem at (x, u) (for the guess's cost, say). Returns false if a cost
/// evaluation failed.
bool collocationObjective(const CollocationProblem& problem, const std::vector<VecX>& x,
                          const std::vector<VecU>& u, double& objective);

/// The NLP in Ipopt's TNLP form; exposed for tests (its Jacobian against finite differences of
/// its eval_g), for a problem that solveCollocation accepts. Holds a copy of the problem;
/// writes into `result` in intermediate_callback and finalize_solution.
class CollocationNlp final : public Ipopt::TNLP {
 public:
  using Index = Ipopt::Index;
  using Number = Ipopt::Number;

  CollocationNlp(const CollocationProblem& problem, const CollocationSettings& settings,
                 const IterationCallback& callback, CollocationResult& result);
  ~CollocationNlp() override;
  CollocationNlp(const CollocationNlp&) = delete;
  CollocationNlp& operator=(const CollocationNlp&) = delete;

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag,
                    IndexStyleEnum& index_style) override;
  bool get_bounds_info(Index n, Number* x_l, Number* x_u, Index m, Number* g_l,
                       Number* g_u) override;
  bool get_starting_point(Index n, bool init_x, Number* x, bool init_z, Number* z_L, Number* z_U,
                          Index m, bool init_lambda, Number* lambda) override;
  bool get_scaling_parameters(Number& obj_scaling, bool& use_x_scaling, Index n, Number* x_scaling,
                              bool& use_g_scaling, Index m, Number* g_scaling) override;
  bool eval_f(Index n, const Number* x, bool new_x, Number& obj_value) override;
  bool eval_grad_f(Index n, const Number* x, bool new_x, Number* grad_f) override;
  bool eval_g(Index n, const Number* x, bool new_x, Index m, Number* g) override;
  bool eval_jac_g(Index n, const Number* x, bool new_x, Index m, Index nele_jac, Index* iRow,
                  Index* jCol, Number* values) override;
  bool intermediate_callback(Ipopt::AlgorithmMode mode, Index iter, Number obj_value, Number inf_pr,
                             Number inf_du, Number mu, Number d_norm, Number regularization_size,
                             Number alpha_du, Number alpha_pr, Index ls_trials,
                             const Ipopt::IpoptData* ip_data,
                             Ipopt::IpoptCalculatedQuantities* ip_cq) override;
  void finalize_solution(Ipopt::SolverReturn status, Index n, const Number* x, const Number* z_L,
                         const Number* z_U, Index m, const Number* g, const Number* lambda,
                         Number obj_value, const Ipopt::IpoptData* ip_data,
                         Ipopt::IpoptCalculatedQuantities* ip_cq) override;

  [[nodiscard]] int variables() const noexcept;
  [[nodiscard]] int constraints() const noexcept;
  [[nodiscard]] int jacobianNonZeros() const noexcept;

 private:
  struct Knot;  // the model's values and derivatives at one knot
  bool evaluate(const Number* z, bool new_z);
  template <class Emit>
  void forEachJacobianEntry(Emit&& emit) const;

  CollocationProblem problem_;
  IterationCallback callback_;
  CollocationResult& result_;
  planner::model::CoupledData data_;
  std::vector<Knot> knots_;
  bool evaluated_ = false;  // knots_ belong to the current point
  bool evaluation_ok_ = false;
  double scaling_floor_;
  std::chrono::steady_clock::time_point start_;  // of the solve, for the history's time_s
};

/// Ipopt's name for an ApplicationReturnStatus value.
std::string ipoptStatusName(int status);

}  // namespace baselines
