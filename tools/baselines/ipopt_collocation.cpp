#include "tools/baselines/ipopt_collocation.hpp"

#include <IpIpoptApplication.hpp>
#include <IpSolveStatistics.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "tools/reference/arm_task.hpp"

namespace baselines {
namespace {

namespace model = planner::model;
namespace ocp = planner::ocp;
using model::kNq;
using model::kNu;
using model::kNx;
using model::kStateF;
using model::kStateQd;

constexpr int kBlock = kNx + kNu;  // variables per knot: x_k then u_k
constexpr double kInf = std::numeric_limits<double>::infinity();  // no bound, for Ipopt

int xIndex(int k) { return kBlock * k; }
int uIndex(int k) { return kBlock * k + kNx; }

std::size_t at(int k) { return static_cast<std::size_t>(k); }

double secondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

/// Why the problem cannot be handed to Ipopt, or an empty string.
std::string inputError(const CollocationProblem& p) {
  const int N = p.horizon();
  if (N < 1) return "bad input: a horizon needs at least two knots";
  const auto knots = at(N + 1);
  if (p.path.size() != knots || p.x_guess.size() != knots || p.u_guess.size() != knots) {
    return "bad input: targets, path, x_guess and u_guess need N + 1 entries each";
  }
  if (!(std::isfinite(p.model.dt) && p.model.dt > 0)) return "bad input: dt not positive";
  if (!p.x0.allFinite()) return "bad input: non-finite initial state";
  for (std::size_t k = 0; k < knots; ++k) {
    const ocp::KnotTarget& t = p.targets[k];
    if (!(t.p_d.allFinite() && std::isfinite(t.F_d) && t.u_nom.allFinite())) {
      return "bad input: non-finite target at knot " + std::to_string(k);
    }
    if (!(p.path[k].normal.allFinite() && std::isfinite(p.path[k].kappa))) {
      return "bad input: non-finite path normal or curvature at knot " + std::to_string(k);
    }
    if (!(p.x_guess[k].allFinite() && p.u_guess[k].allFinite())) {
      return "bad input: non-finite initial guess at knot " + std::to_string(k);
    }
  }
  const ocp::Bounds& b = p.bounds;
  if (!((b.q_min.array() <= b.q_max.array()).all() && (b.qd_max.array() >= 0).all() &&
        (b.tau_max.array() >= 0).all() && b.F_n_min <= b.F_n_max)) {
    return "bad input: unordered bounds";
  }
  return {};
}

CollocationStatus statusOf(Ipopt::ApplicationReturnStatus s) {
  switch (s) {
    case Ipopt::Solve_Succeeded:
      return CollocationStatus::kSolved;
    case Ipopt::Solved_To_Acceptable_Level:
      return CollocationStatus::kAcceptable;
    case Ipopt::Infeasible_Problem_Detected:
      return CollocationStatus::kInfeasible;
    case Ipopt::Maximum_Iterations_Exceeded:
    case Ipopt::Maximum_CpuTime_Exceeded:
      return CollocationStatus::kMaxIterations;
    case Ipopt::User_Requested_Stop:
      return CollocationStatus::kStopped;
    case Ipopt::Search_Direction_Becomes_Too_Small:
    case Ipopt::Diverging_Iterates:
    case Ipopt::Feasible_Point_Found:
    case Ipopt::Restoration_Failed:
    case Ipopt::Error_In_Step_Computation:
      return CollocationStatus::kNotConverged;
    case Ipopt::Invalid_Number_Detected:
      return CollocationStatus::kEvaluationFailed;
    default:
      return CollocationStatus::kSolverError;
  }
}

}  // namespace

// ---- the NLP --------------------------------------------------------------------------------

struct CollocationNlp::Knot {
  VecX x = VecX::Zero();
  VecU u = VecU::Zero();
  VecX f = VecX::Zero();  // continuous dynamics, or the next state of the planner's step
  model::MatXX A = model::MatXX::Zero();  // of f
  model::MatXU B = model::MatXU::Zero();
  ocp::CostDerivatives cost;
  model::ContactConstraintValue contact;
};

CollocationNlp::CollocationNlp(const CollocationProblem& problem,
                               const CollocationSettings& settings,
                               const IterationCallback& callback, CollocationResult& result)
    : problem_(problem),
      callback_(callback),
      result_(result),
      data_(problem_.model),
      knots_(at(problem.horizon() + 1)),
      scaling_floor_(settings.scaling_floor),
      start_(std::chrono::steady_clock::now()) {}

CollocationNlp::~CollocationNlp() = default;

int CollocationNlp::variables() const noexcept { return kBlock * (problem_.horizon() + 1); }

int CollocationNlp::constraints() const noexcept {
  const int N = problem_.horizon();
  return kNx + kNx * N + 2 * (N + 1);  // initial state, defects, force rows, contact rows
}

int CollocationNlp::jacobianNonZeros() const noexcept {
  int count = 0;
  forEachJacobianEntry([&count](int, int, double) { ++count; });
  return count;
}

/// Visits the Jacobian's entries (row, column, value) in a fixed order, so that the structure
/// and the values that Ipopt asks for separately always agree. Values are those of the last
/// evaluate() (zeros before the first).
template <class Emit>
void CollocationNlp::forEachJacobianEntry(Emit&& emit) const {
  const int N = problem_.horizon();
  const double h = 0.5 * problem_.model.dt;
  for (int i = 0; i < kNx; ++i) emit(i, xIndex(0) + i, 1.0);
  for (int k = 0; k < N; ++k) {
    const int row = kNx + kNx * k;
    const Knot& a = knots_[at(k)];
    const Knot& b = knots_[at(k + 1)];
    if (problem_.transcription == Transcription::kPlannerStep) {
      // x_{k+1} - step(x_k, u_k): the step's Jacobians are dense in x_k and u_k.
      for (int i = 0; i < kNx; ++i) {
        for (int j = 0; j < kNx; ++j) emit(row + i, xIndex(k) + j, -a.A(i, j));
        for (int j = 0; j < kNu; ++j) emit(row + i, uIndex(k) + j, -a.B(i, j));
        emit(row + i, xIndex(k + 1) + i, 1.0);
      }
      continue;
    }
    // q rows: d q / dt = qd, so A's q rows are [0 I 0] and B's are zero.
    for (int i = 0; i < kNq; ++i) {
      const int qd = static_cast<int>(kStateQd) + i;
      emit(row + i, xIndex(k) + i, -1.0 - h * a.A(i, i));
      emit(row + i, xIndex(k) + qd, -h * a.A(i, qd));
      emit(row + i, xIndex(k + 1) + i, 1.0 - h * b.A(i, i));
      emit(row + i, xIndex(k + 1) + qd, -h * b.A(i, qd));
    }
    for (int i = kNq; i < kNx; ++i) {
      for (int j = 0; j < kNx; ++j) emit(row + i, xIndex(k) + j, -(i == j) - h * a.A(i, j));
      for (int j = 0; j < kNu; ++j) emit(row + i, uIndex(k) + j, -h * a.B(i, j));
      for (int j = 0; j < kNx; ++j) emit(row + i, xIndex(k + 1) + j, (i == j) - h * b.A(i, j));
      for (int j = 0; j < kNu; ++j) emit(row + i, uIndex(k + 1) + j, -h * b.B(i, j));
    }
  }
  const int force_row = kNx + kNx * N;
  const int contact_row = force_row + N + 1;
  const Vec3& n = problem_.model.contact.n;
  for (int k = 0; k <= N; ++k) {
    for (int j = 0; j < model::kNf; ++j) {
      emit(force_row + k, xIndex(k) + static_cast<int>(kStateF) + j, n[j]);
    }
  }
  for (int k = 0; k <= N; ++k) {
    const auto& dg = knots_[at(k)].contact.dg_dx;
    for (int j = 0; j < kNx; ++j) emit(contact_row + k, xIndex(k) + j, dg[j]);
  }
}

/// Dynamics with their Jacobians, cost with its gradient and the contact constraint with its
/// gradient at every knot, once per new point (Ipopt asks for f, g and their derivatives at the
/// same point in separate calls).
bool CollocationNlp::evaluate(const Number* z, bool new_z) {
  if (new_z) evaluated_ = false;
  if (evaluated_) return evaluation_ok_;
  const int N = problem_.horizon();
  bool ok = true;
  for (int k = 0; k <= N && ok; ++k) {
    Knot& kn = knots_[at(k)];
    kn.x = Eigen::Map<const VecX>(z + xIndex(k));
    kn.u = Eigen::Map<const VecU>(z + uIndex(k));
    if (problem_.transcription == Transcription::kTrapezoidal) {
      ok = model::continuousLinearization(problem_.model, data_, kn.x, kn.u, kn.f, kn.A, kn.B) ==
           model::ModelStatus::kOk;
    } else if (k < N) {  // the last knot starts no step
      ok = model::stepLinearization(problem_.model, data_, kn.x, kn.u, kn.f, kn.A, kn.B) ==
           model::ModelStatus::kOk;
    }
    const ocp::KnotTarget& target = problem_.targets[at(k)];
    const ocp::CostStatus cs =
        k < N ? ocp::stageCost(problem_.model, data_, problem_.weights, kn.x, kn.u, target, kn.cost)
              : ocp::terminalCost(problem_.model, data_, problem_.weights, kn.x, target, kn.cost);
    ok = ok && cs == ocp::CostStatus::kOk;
    const KnotPath& path = problem_.path[at(k)];
    ok = ok && model::contactConstraint(problem_.model, data_, kn.x, path.normal, path.kappa,
                                        kn.contact) == model::ModelStatus::kOk;
  }
  evaluated_ = true;
  evaluation_ok_ = ok;
  return ok;
}

bool CollocationNlp::get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag,
                                  IndexStyleEnum& index_style) {
  n = variables();
  m = constraints();
  nnz_jac_g = jacobianNonZeros();
  nnz_h_lag = 0;  // limited-memory Hessian
  index_style = C_STYLE;
  return true;
}

bool CollocationNlp::get_bounds_info(Index n, Number* x_l, Number* x_u, Index m, Number* g_l,
                                     Number* g_u) {
  if (n != variables() || m != constraints()) return false;
  const int N = problem_.horizon();
  const ocp::Bounds& b = problem_.bounds;
  for (int k = 0; k <= N; ++k) {
    Eigen::Map<VecX> lo(x_l + xIndex(k)), hi(x_u + xIndex(k));
    model::positions(lo) = b.q_min;
    model::positions(hi) = b.q_max;
    model::velocities(lo) = -b.qd_max;
    model::velocities(hi) = b.qd_max;
    model::force(lo).setConstant(-kInf);  // the force bounds are rows of g (n.F, any n)
    model::force(hi).setConstant(kInf);
    Eigen::Map<VecU>(x_l + uIndex(k)) = -b.tau_max;
    Eigen::Map<VecU>(x_u + uIndex(k)) = b.tau_max;
  }
  if (problem_.transcription == Transcription::kPlannerStep) {  // u_N: in no defect, fixed
    Eigen::Map<VecU>(x_l + uIndex(N)) = problem_.u_guess[at(N)];
    Eigen::Map<VecU>(x_u + uIndex(N)) = problem_.u_guess[at(N)];
  }
  const int force_row = kNx + kNx * N;
  std::fill(g_l, g_l + force_row, 0.0);  // initial state and defects
  std::fill(g_u, g_u + force_row, 0.0);
  for (int k = 0; k <= N; ++k) {
    g_l[force_row + k] = b.F_n_min;
    g_u[force_row + k] = b.F_n_max;
    g_l[force_row + N + 1 + k] = -kInf;  // contact: g <= 0
    g_u[force_row + N + 1 + k] = 0.0;
  }
  return true;
}

bool CollocationNlp::get_starting_point(Index n, bool init_x, Number* x, bool init_z, Number*,
                                        Number*, Index, bool init_lambda, Number*) {
  if (n != variables() || !init_x || init_z || init_lambda) return false;  // no dual warm start
  for (int k = 0; k <= problem_.horizon(); ++k) {
    Eigen::Map<VecX>(x + xIndex(k)) = problem_.x_guess[at(k)];
    Eigen::Map<VecU>(x + uIndex(k)) = problem_.u_guess[at(k)];
  }
  return true;
}

/// Scales each variable by the square root of its diagonal entry in the cost's Gauss-Newton
/// Hessian at the guess (floored), so that the objective's curvature is about one in every
/// scaled variable: L-BFGS starts from a multiple of the identity, which in the raw variables
/// spans seven orders of magnitude (1e4 / m^2 on the tip, 1e-3 / (N m)^2 on the torques).
bool CollocationNlp::get_scaling_parameters(Number& obj_scaling, bool& use_x_scaling, Index n,
                                            Number* x_scaling, bool& use_g_scaling, Index,
                                            Number*) {
  if (!(scaling_floor_ > 0) || n != variables()) return false;
  const int N = problem_.horizon();
  ocp::CostDerivatives c;
  for (int k = 0; k <= N; ++k) {
    const VecX& x = problem_.x_guess[at(k)];
    const ocp::KnotTarget& t = problem_.targets[at(k)];
    const ocp::CostStatus s =
        k < N ? ocp::stageCost(problem_.model, data_, problem_.weights, x, problem_.u_guess[at(k)],
                               t, c)
              : ocp::terminalCost(problem_.model, data_, problem_.weights, x, t, c);
    if (s != ocp::CostStatus::kOk) return false;
    Eigen::Map<VecX>(x_scaling + xIndex(k)) = c.lxx.diagonal().cwiseSqrt().cwiseMax(scaling_floor_);
    Eigen::Map<VecU>(x_scaling + uIndex(k)) = c.luu.diagonal().cwiseSqrt().cwiseMax(scaling_floor_);
  }
  obj_scaling = 1.0;
  use_x_scaling = true;
  use_g_scaling = false;
  return true;
}

bool CollocationNlp::eval_f(Index n, const Number* x, bool new_x, Number& obj_value) {
  if (n != variables() || !evaluate(x, new_x)) return false;
  obj_value = 0;
  for (const Knot& kn : knots_) obj_value += kn.cost.value;
  return true;
}

bool CollocationNlp::eval_grad_f(Index n, const Number* x, bool new_x, Number* grad_f) {
  if (n != variables() || !evaluate(x, new_x)) return false;
  for (int k = 0; k <= problem_.horizon(); ++k) {
    const Knot& kn = knots_[at(k)];
    Eigen::Map<VecX>(grad_f + xIndex(k)) = kn.cost.lx;
    Eigen::Map<VecU>(grad_f + uIndex(k)) = kn.cost.lu;  // zero at the terminal knot
  }
  return true;
}

bool CollocationNlp::eval_g(Index n, const Number* x, bool new_x, Index m, Number* g) {
  if (n != variables() || m != constraints() || !evaluate(x, new_x)) return false;
  const int N = problem_.horizon();
  const double h = 0.5 * problem_.model.dt;
  Eigen::Map<VecX> initial(g);
  initial = knots_[0].x - problem_.x0;
  for (int k = 0; k < N; ++k) {
    const Knot& a = knots_[at(k)];
    const Knot& b = knots_[at(k + 1)];
    const int row = kNx + kNx * k;
    Eigen::Map<VecX>(g + row) = problem_.transcription == Transcription::kPlannerStep
                                    ? VecX(b.x - a.f)
                                    : VecX(b.x - a.x - h * (a.f + b.f));
  }
  const int force_row = kNx + kNx * N;
  for (int k = 0; k <= N; ++k) {
    const Knot& kn = knots_[at(k)];
    g[force_row + k] = problem_.model.contact.n.dot(model::force(kn.x));
    g[force_row + N + 1 + k] = kn.contact.g;
  }
  return true;
}

bool CollocationNlp::eval_jac_g(Index n, const Number* x, bool new_x, Index m, Index nele_jac,
                                Index* iRow, Index* jCol, Number* values) {
  if (n != variables() || m != constraints() || nele_jac != jacobianNonZeros()) return false;
  int e = 0;
  if (values == nullptr) {
    forEachJacobianEntry([&](int row, int col, double) {
      iRow[e] = row;
      jCol[e] = col;
      ++e;
    });
    return true;
  }
  if (!evaluate(x, new_x)) return false;
  forEachJacobianEntry([&](int, int, double v) { values[e++] = v; });
  return true;
}

bool CollocationNlp::intermediate_callback(Ipopt::AlgorithmMode mode, Index iter, Number obj_value,
                                           Number inf_pr, Number inf_du, Number mu, Number, Number,
                                           Number, Number, Index, const Ipopt::IpoptData*,
                                           Ipopt::IpoptCalculatedQuantities*) {
  CollocationIterate it;
  it.iteration = iter;
  it.objective = obj_value;
  it.inf_pr = inf_pr;
  it.inf_du = inf_du;
  it.mu = mu;
  it.restoration = mode == Ipopt::RestorationPhaseMode;
  it.time_s = secondsSince(start_);
  result_.history.push_back(it);
  return !callback_ || callback_(it);
}

void CollocationNlp::finalize_solution(Ipopt::SolverReturn, Index n, const Number* x, const Number*,
                                       const Number*, Index m, const Number* g, const Number*,
                                       Number obj_value, const Ipopt::IpoptData*,
                                       Ipopt::IpoptCalculatedQuantities*) {
  if (n != variables() || m != constraints()) return;
  const int N = problem_.horizon();
  const ocp::Bounds& b = problem_.bounds;
  result_.x.resize(at(N + 1));
  result_.u.resize(at(N + 1));
  double violation = 0;
  for (int k = 0; k <= N; ++k) {
    const VecX xk = Eigen::Map<const VecX>(x + xIndex(k));
    const VecU uk = Eigen::Map<const VecU>(x + uIndex(k));
    result_.x[at(k)] = xk;
    result_.u[at(k)] = uk;
    const model::VecQ q = model::positions(xk);
    const model::VecQ qd = model::velocities(xk);
    violation =
        std::max({violation, (b.q_min - q).maxCoeff(), (q - b.q_max).maxCoeff(),
                  (qd.cwiseAbs() - b.qd_max).maxCoeff(), (uk.cwiseAbs() - b.tau_max).maxCoeff()});
  }
  const int force_row = kNx + kNx * N;
  for (int r = 0; r < force_row; ++r) violation = std::max(violation, std::abs(g[r]));
  for (int k = 0; k <= N; ++k) {
    const double F_n = g[force_row + k];
    violation = std::max({violation, b.F_n_min - F_n, F_n - b.F_n_max, g[force_row + N + 1 + k]});
  }
  result_.objective = obj_value;
  result_.constraint_violation = violation;
}

// ---- the solve ------------------------------------------------------------------------------

CollocationResult solveCollocation(const CollocationProblem& problem,
                                   const IterationCallback& callback,
                                   const CollocationSettings& settings) {
  CollocationResult result;
  result.x = problem.x_guess;
  result.u = problem.u_guess;
  result.message = inputError(problem);
  if (!result.message.empty()) {
    result.status = CollocationStatus::kBadInput;
    return result;
  }

  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  Ipopt::OptionsList& o = *app->Options();
  o.SetStringValue("hessian_approximation", "limited-memory");
  o.SetIntegerValue("limited_memory_max_history", settings.limited_memory_history);
  o.SetStringValue("linear_solver", settings.linear_solver);
  o.SetNumericValue("tol", settings.tolerance);
  o.SetNumericValue("constr_viol_tol", settings.constraint_tolerance);
  o.SetNumericValue("acceptable_tol", settings.acceptable_tolerance);
  o.SetNumericValue("acceptable_constr_viol_tol", settings.constraint_tolerance);
  o.SetIntegerValue("acceptable_iter", settings.acceptable_iterations);
  o.SetIntegerValue("max_iter", settings.max_iterations);
  o.SetNumericValue("max_cpu_time", settings.max_cpu_time);
  o.SetIntegerValue("print_level", settings.print_level);
  o.SetStringValue("mu_strategy", settings.adaptive_barrier ? "adaptive" : "monotone");
  o.SetStringValue("nlp_scaling_method",
                   settings.scaling_floor > 0 ? "user-scaling" : "gradient-based");
  o.SetStringValue("sb", "yes");                  // no banner: library code does not print
  o.SetStringValue("inf_pr_output", "original");  // the history's inf_pr in our units
  // An empty file name: no ipopt.opt is read from the working directory.
  Ipopt::ApplicationReturnStatus status = app->Initialize("");
  if (status == Ipopt::Solve_Succeeded) {
    Ipopt::SmartPtr<CollocationNlp> nlp = new CollocationNlp(problem, settings, callback, result);
    const auto start = std::chrono::steady_clock::now();
    status = app->OptimizeTNLP(Ipopt::SmartPtr<Ipopt::TNLP>(Ipopt::GetRawPtr(nlp)));
    result.wall_time_s = secondsSince(start);
  }
  result.ipopt_status = static_cast<int>(status);
  result.message = ipoptStatusName(result.ipopt_status);
  result.status = statusOf(status);
  const Ipopt::SmartPtr<Ipopt::SolveStatistics> stats = app->Statistics();
  if (Ipopt::IsValid(stats)) {
    result.iterations = stats->IterationCount();
    result.cpu_time_s = stats->TotalCpuTime();
  } else if (!result.history.empty()) {
    result.iterations = result.history.back().iteration;
  }
  return result;
}

bool collocationObjective(const CollocationProblem& problem, const std::vector<VecX>& x,
                          const std::vector<VecU>& u, double& objective) {
  const int N = problem.horizon();
  if (N < 1 || x.size() != at(N + 1) || u.size() < at(N)) return false;
  model::CoupledData data(problem.model);
  ocp::CostDerivatives d;
  double sum = 0;
  for (int k = 0; k <= N; ++k) {
    const ocp::KnotTarget& t = problem.targets[at(k)];
    const ocp::CostStatus s =
        k < N ? ocp::stageCost(problem.model, data, problem.weights, x[at(k)], u[at(k)], t, d)
              : ocp::terminalCost(problem.model, data, problem.weights, x[at(k)], t, d);
    if (s != ocp::CostStatus::kOk) return false;
    sum += d.value;
  }
  objective = sum;
  return true;
}

// ---- the arm task ---------------------------------------------------------------------------

CollocationProblem armTaskProblem(const reference_task::ArmTask& task) {
  const int N = reference_task::kN;
  CollocationProblem p;
  p.model = task.m;
  p.bounds = ocp::Bounds::fromRobot(p.model.robot);
  p.x0 = task.guess.x[0];
  p.targets.assign(task.problem->targets.begin(), task.problem->targets.end());
  p.path.resize(at(N + 1));
  for (std::size_t k = 0; k < p.path.size(); ++k) {
    p.path[k] = {task.ref[k].path.normal, task.ref[k].path.kappa};
  }
  p.u_guess.assign(task.guess.u.begin(), task.guess.u.end());
  p.u_guess.push_back(task.guess.u.back());  // u_N: keep holding
  p.x_guess.assign(at(N + 1), VecX::Constant(std::numeric_limits<double>::quiet_NaN()));
  p.x_guess[0] = p.x0;
  model::CoupledData data(p.model);
  for (int k = 0; k < N; ++k) {
    // A failed step leaves NaN, which solveCollocation rejects as bad input.
    if (model::step(p.model, data, p.x_guess[at(k)], p.u_guess[at(k)], p.x_guess[at(k + 1)]) !=
        model::ModelStatus::kOk) {
      break;
    }
  }
  return p;
}

std::string ipoptStatusName(int status) {
  switch (status) {
    case Ipopt::Solve_Succeeded:
      return "Solve_Succeeded";
    case Ipopt::Solved_To_Acceptable_Level:
      return "Solved_To_Acceptable_Level";
    case Ipopt::Infeasible_Problem_Detected:
      return "Infeasible_Problem_Detected";
    case Ipopt::Search_Direction_Becomes_Too_Small:
      return "Search_Direction_Becomes_Too_Small";
    case Ipopt::Diverging_Iterates:
      return "Diverging_Iterates";
    case Ipopt::User_Requested_Stop:
      return "User_Requested_Stop";
    case Ipopt::Feasible_Point_Found:
      return "Feasible_Point_Found";
    case Ipopt::Maximum_Iterations_Exceeded:
      return "Maximum_Iterations_Exceeded";
    case Ipopt::Restoration_Failed:
      return "Restoration_Failed";
    case Ipopt::Error_In_Step_Computation:
      return "Error_In_Step_Computation";
    case Ipopt::Maximum_CpuTime_Exceeded:
      return "Maximum_CpuTime_Exceeded";
    case Ipopt::Not_Enough_Degrees_Of_Freedom:
      return "Not_Enough_Degrees_Of_Freedom";
    case Ipopt::Invalid_Problem_Definition:
      return "Invalid_Problem_Definition";
    case Ipopt::Invalid_Option:
      return "Invalid_Option";
    case Ipopt::Invalid_Number_Detected:
      return "Invalid_Number_Detected";
    case Ipopt::Unrecoverable_Exception:
      return "Unrecoverable_Exception";
    case Ipopt::NonIpopt_Exception_Thrown:
      return "NonIpopt_Exception_Thrown";
    case Ipopt::Insufficient_Memory:
      return "Insufficient_Memory";
    case Ipopt::Internal_Error:
      return "Internal_Error";
    default:
      return "unknown Ipopt status " + std::to_string(status);
  }
}

}  // namespace baselines
