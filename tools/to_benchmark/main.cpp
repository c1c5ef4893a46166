// to_benchmark: the paper's solver comparison (its Fig. 7 and Table I) on our models, and with
// --mpc the receding-horizon solve times. See tools/to_benchmark/README section in README.md.
//
//   to_benchmark [--csv PATH] [--png PATH] [--json PATH] [--mpc] [--mpc-solves N]
//                [--admm-iterations N] [--ddp-iterations N]   (the offline ADMM caps)
//                [--methods NAME,NAME]                        (a subset; default all six)
//                [--circle-period S]    (a faster lap, where the contact constraint binds)
//                [--rho-joint R] [--rho-torque R] [--rho-lambda R] [--relaxation A]
//                [--residual-balancing]                       (ADMM settings to explore)
//                [--ilqr-iterations N]  (ilqr_penalty's cap: to run it to convergence)
//   to_benchmark --problems LOG.csv [--problem-count K] [--problems-out FILE]
//                [--problem-task circle|eight|line] [--json PATH]
//                (horizon problems from a closed-loop run: tools/to_benchmark/horizon_problems.hpp)
//
// Every method solves the same problem (tools/reference/arm_task.hpp: the default circle at
// 3 N, N = 50, dt = 0.02, from the holding-torque guess) and is recorded after every DDP
// iteration (ADMM variants: after every ADMM iteration, at the DDP iterations used so far):
//   cost      the Formulation-1 cost of the method's dynamic trajectory / that of the guess
//   residual  ADMM: the RMS primal residual (Boyd 3.3); ilqr_penalty: the largest constraint
//             violation of its trajectory; ipopt_collocation: Ipopt's inf_pr (defects, bounds)
// `converged` / `time_s`: the first record with the residual <= 1e-2 AND the cost within 1 % of
// the method's own final cost (settled: a residual alone is met at once by a feasible guess);
// `time_to_residual_s`: the first record with the residual <= 1e-2, as literally in the paper.
// `time_to_feasible_s`: the first record whose dynamic trajectory violates no constraint by more
// than 1e-2 (one measure for every method: the ADMM's primal residual is a consistency measure,
// small at once from a consistent start, so it alone does not say the plan is feasible).
// ipopt_collocation optimises its own transcription (trapezoidal, continuous dynamics), so its
// cost is also given for its controls rolled out through the planner's discrete step
// (`final_cost_rollout`); ipopt_step optimises the planner's own problem (its discrete step as
// the defects), the optimum our solvers' costs compare with.

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "config/tools/to_benchmark.hpp"
#include "firmware/setup/command_line.hpp"
#include "firmware/setup/json.hpp"
#include "planner/ocp/penalty_problem.hpp"
#include "tools/baselines/ipopt_collocation.hpp"
#include "tools/reference/mpc_loop.hpp"
#include "tools/to_benchmark/horizon_problems.hpp"
#include "tools/to_benchmark/measures.hpp"

namespace {

using namespace planner;
using reference_task::kN;
using to_benchmark::admmStatus;
using to_benchmark::fullCost;
using to_benchmark::maxViolation;
using Clock = std::chrono::steady_clock;
constexpr double kResidualThreshold = config::admm::kPrimalTolerance;
constexpr double kCostWithin = 1.01;  // of the method's own final cost

/// [s] lap time of the circle every method solves (default: the configured one).
double g_circle_period = config::task::kCirclePeriod;
/// [-] ilqr_penalty's iteration cap.
int g_ilqr_cap = config::ilqr::kMaxIterations;

reference::Path circle() {
  const reference::Path c = reference::Path::fromConfig(reference::PathKind::kCircle);
  return {c.kind(), c.centre(), c.surfaceNormal(), c.e1(), c.size(), g_circle_period};
}

struct Record {
  int ddp_iterations;
  double time_s, cost, residual;
  double violation;  ///< largest constraint violation of the dynamic trajectory (all methods)
};

struct Method {
  std::string name;
  std::vector<Record> records;
  double final_cost = 0, final_residual = 0;
  double final_cost_rollout = std::nan("");  ///< Ipopt: its controls through our step
  int ddp_iterations = 0;
  std::string status;
};

double seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

Method runAdmm(const char* name, solver::AdmmVariant variant, double initial_cost,
               const solver::AdmmSettings& settings) {
  reference_task::ArmTask task(circle());
  Method m;
  m.name = name;
  auto admm = std::make_unique<ocp::ArmAdmm<kN>>(task.m, ocp::CostWeights::fromConfig(), settings);
  std::array<model::VecU, kN + 1> nominal;
  nominal.fill(task.hold);
  if (admm->setReference(task.ref, nominal) != reference::ReferenceStatus::kOk ||
      !admm->initialize(task.guess)) {
    m.status = "setup_failed";
    return m;
  }
  const double guess_violation = maxViolation(task, task.guess);
  m.records.push_back({0, 0.0, 1.0, 0.0, guess_violation});
  double observer_s = 0;  // time spent recording, taken out of the solver's clock
  const auto t0 = Clock::now();
  auto observe = [&](const ocp::ArmAdmm<kN>::Solver& s, const solver::AdmmInfo& info) {
    const auto a = Clock::now();
    const double c = fullCost(admm->fullProblem(), s.iterate().traj) / initial_cost;
    const double v = maxViolation(task, s.iterate().traj);
    m.records.push_back({info.ddp_iterations, seconds(t0, a) - observer_s, c, info.primal, v});
    observer_s += seconds(a, Clock::now());
  };
  solver::AdmmInfo info;
  const solver::AdmmStatus st = admm->solve(
      variant, task.guess.x[0], info, [] { return false; }, solver::Sequential{}, observe);
  m.records[0].residual = m.records.size() > 1 ? m.records[1].residual : 0.0;
  m.status = admmStatus(st);
  m.final_cost = m.records.back().cost;
  m.final_residual = info.primal;
  m.ddp_iterations = info.ddp_iterations;
  return m;
}

/// iLQR on the penalised cost; the record after k iterations is a fresh solve capped at k
/// (deterministic, so its trajectory and wall time are those of the first k iterations), for
/// k = 1..50 and then doubling up to the cap.
Method runPenalty(double initial_cost) {
  reference_task::ArmTask task(circle());
  Method m;
  m.name = "ilqr_penalty";
  ocp::PenaltyProblem<kN> problem = to_benchmark::penaltyProblem(task);
  auto traj = std::make_unique<reference_task::Solver::Traj>();
  solver::SolveInfo info;
  m.records.push_back({0, 0.0, 1.0, 0.0, 0.0});
  for (int cap = 1; cap <= g_ilqr_cap; cap = cap < 50 ? cap + 1 : std::min(2 * cap, g_ilqr_cap)) {
    *traj = task.guess;
    task.solver->settings().max_iterations = cap;
    const auto t0 = Clock::now();
    const solver::SolverStatus st = task.solver->solve(problem, *traj, info, [] { return false; });
    const double t = seconds(t0, Clock::now());
    if (st == solver::SolverStatus::kNonFinite) {
      m.status = "non_finite";
      break;
    }
    const double c = fullCost(*task.problem, *traj) / initial_cost;
    const double v = maxViolation(task, *traj);
    m.records.push_back({info.iterations, t, c, v, v});
    m.status = st == solver::SolverStatus::kConverged ? "converged" : "max_iterations";
    if (st != solver::SolverStatus::kMaxIterations) break;  // converged or no descent: done
    if (cap == g_ilqr_cap) break;
  }
  m.records[0].residual = m.records[0].violation = maxViolation(task, task.guess);
  m.final_cost = m.records.back().cost;
  m.final_residual = m.records.back().residual;
  m.ddp_iterations = m.records.back().ddp_iterations;
  return m;
}

Method runIpopt(double initial_cost, baselines::Transcription transcription) {
  reference_task::ArmTask task(circle());
  Method m;
  m.name =
      transcription == baselines::Transcription::kPlannerStep ? "ipopt_step" : "ipopt_collocation";
  baselines::CollocationProblem problem = baselines::armTaskProblem(task);
  problem.transcription = transcription;
  baselines::CollocationSettings settings;
  settings.print_level = 0;
  const baselines::CollocationResult r = baselines::solveCollocation(problem, {}, settings);
  for (const auto& it : r.history) {
    m.records.push_back(
        {it.iteration, it.time_s, it.objective / initial_cost, it.inf_pr, it.inf_pr});
  }
  m.status = r.message;
  m.final_cost = r.objective / initial_cost;
  auto rolled = std::make_unique<reference_task::Solver::Traj>(task.guess);
  bool ok = r.u.size() == static_cast<std::size_t>(kN) + 1;
  for (int k = 0; ok && k < kN; ++k) {
    const auto i = static_cast<std::size_t>(k);
    rolled->u[i] = r.u[i];
    ok = task.problem->step(k, rolled->x[i], rolled->u[i], rolled->x[i + 1]);
  }
  if (ok) m.final_cost_rollout = fullCost(*task.problem, *rolled) / initial_cost;
  m.final_residual = r.constraint_violation;
  m.ddp_iterations = r.iterations;
  return m;
}

struct Summary {
  bool converged = false;
  double time_s = std::nan(""), time_to_residual_s = std::nan("");
  double time_to_feasible_s = std::nan("");  ///< first violation <= 1e-2 (the common measure)
  int iterations = 0;
};

Summary summarise(const Method& m) {
  const double settled = m.final_cost;
  Summary s;
  for (const Record& r : m.records) {
    if (std::isnan(s.time_to_residual_s) && r.residual <= kResidualThreshold) {
      s.time_to_residual_s = r.time_s;
    }
    if (std::isnan(s.time_to_feasible_s) && r.violation <= kResidualThreshold) {
      s.time_to_feasible_s = r.time_s;
    }
    if (!s.converged && r.residual <= kResidualThreshold && r.cost <= kCostWithin * settled) {
      s.converged = true;
      s.time_s = r.time_s;
      s.iterations = r.ddp_iterations;
    }
  }
  return s;
}

std::string number(double v) {
  if (!std::isfinite(v)) return "null";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

struct MpcFigures {
  int solves = 0, failures = 0;
  double median_ms = 0, p99_ms = 0, max_ms = 0, primal_median = 0, primal_max = 0, dual_median = 0;
};

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1))];
}

MpcFigures runMpc(int solves) {
  MpcFigures f;
  reference_task::MpcLoop loop;
  if (!loop.ok()) {
    f.failures = solves;
    return f;
  }
  std::vector<double> ms, primal, dual;
  solver::AdmmInfo info;
  for (int i = 0; i < solves; ++i) {
    const auto t0 = Clock::now();
    const solver::AdmmStatus st = loop.step(info);
    ms.push_back(1e3 * seconds(t0, Clock::now()));
    primal.push_back(info.primal);
    dual.push_back(info.dual);
    f.failures += st != solver::AdmmStatus::kConverged && st != solver::AdmmStatus::kMaxIterations;
  }
  f.solves = solves;
  f.median_ms = quantile(ms, 0.5);
  f.p99_ms = quantile(ms, 0.99);
  f.max_ms = quantile(ms, 1.0);
  f.primal_median = quantile(primal, 0.5);
  f.primal_max = quantile(primal, 1.0);
  f.dual_median = quantile(dual, 0.5);
  return f;
}

/// --problems: every sample's problem by every solver, printed and, with a path, as JSON.
int runProblems(const std::string& samples_path, int count, const std::string& samples_out,
                const std::string& task_name, const std::string& json_path) {
  std::vector<to_benchmark::HorizonSample> samples;
  if (const std::string e = to_benchmark::readHorizonSamples(samples_path, count, samples);
      !e.empty()) {
    std::fprintf(stderr, "to_benchmark: %s\n", e.c_str());
    return 2;
  }
  if (!samples_out.empty()) {
    if (const std::string e = to_benchmark::writeHorizonSamples(samples_out, samples); !e.empty()) {
      std::fprintf(stderr, "to_benchmark: %s\n", e.c_str());
      return 2;
    }
  }
  reference::PathKind kind = reference::PathKind::kCircle;
  if (task_name == "eight") {
    kind = reference::PathKind::kEight;
  } else if (task_name == "line") {
    kind = reference::PathKind::kLine;
  } else if (task_name != "circle") {
    std::fprintf(stderr, "to_benchmark: --problem-task: circle, eight or line\n");
    return 2;
  }
  const reference::Path path = reference::Path::fromConfig(kind);
  const reference::ForceProfile force =
      reference::ForceProfile::fromConfig(reference::ForceProfileKind::kConstant);
  using firmware::setup::significant;
  const auto g6 = [](double v) { return significant(v, 6); };
  firmware::setup::Json json;
  json["samples"] = samples_path;
  json["task"] = task_name;
  json["problems"] = firmware::setup::Json::array();
  std::printf("%d horizon problems of %s (%s), N = %d; costs absolute\n",
              static_cast<int>(samples.size()), samples_path.c_str(), task_name.c_str(), kN);
  std::printf("%8s %10s | %10s %5s %8s | %10s %5s | %10s %5s %7s | %10s %10s | %s\n", "t_s",
              "guess", "ilqr", "its", "ilqr_s", "admm", "its", "ipopt", "its", "ipopt_s",
              "ipopt@ilqr", "ilqr@ipopt", "ilqr vs ipopt");
  auto answer = [&](const to_benchmark::SolverAnswer& a) {
    return firmware::setup::Json{{"status", a.status},
                                 {"cost", g6(a.cost)},
                                 {"violation", g6(a.violation)},
                                 {"iterations", a.iterations},
                                 {"time_s", g6(a.time_s)}};
  };
  for (const auto& sample : samples) {
    const to_benchmark::ProblemComparison c = to_benchmark::compareOnProblem(sample, path, force);
    const double gap = c.ilqr.cost / c.ipopt.cost - 1.0;
    std::printf(
        "%8.3f %10.4g | %10.4g %5d %8.3f | %10.4g %5d | %10.4g %5d %7.2f | %10.4g %10.4g |"
        " %+.2f %%\n",
        sample.task_time, c.guess_cost, c.ilqr.cost, c.ilqr.iterations, c.ilqr.time_s, c.admm.cost,
        c.admm.iterations, c.ipopt.cost, c.ipopt.iterations, c.ipopt.time_s, c.ipopt_from_ilqr.cost,
        c.ilqr_from_ipopt.cost, 100.0 * gap);
    std::fflush(stdout);
    json["problems"].push_back({{"task_time", g6(sample.task_time)},
                                {"surface_offset", g6(sample.surface_offset)},
                                {"guess_cost", g6(c.guess_cost)},
                                {"ilqr", answer(c.ilqr)},
                                {"admm", answer(c.admm)},
                                {"ipopt", answer(c.ipopt)},
                                {"ipopt_from_ilqr", answer(c.ipopt_from_ilqr)},
                                {"ilqr_from_ipopt", answer(c.ilqr_from_ipopt)},
                                {"ilqr_vs_ipopt", g6(gap)}});
  }
  if (!json_path.empty()) {
    if (!firmware::setup::writeJsonFile(json, json_path)) {
      std::fprintf(stderr, "to_benchmark: cannot write %s\n", json_path.c_str());
      return 1;
    }
  }
  return 0;
}

const char* const kUsage =
    "usage: to_benchmark [--csv PATH] [--png PATH] [--json PATH] [--mpc] [--mpc-solves N]\n"
    "                    [--admm-iterations N] [--ddp-iterations N] [--methods A,B]\n"
    "                    [--circle-period S] [--rho-joint R] [--rho-torque R] [--rho-lambda R]\n"
    "                    [--relaxation A] [--residual-balancing] [--ilqr-iterations N]\n"
    "       to_benchmark --problems LOG.csv [--problem-count K] [--problems-out FILE]\n"
    "                    [--problem-task circle|eight|line] [--json PATH]\n";

}  // namespace

int main(int argc, char** argv) {
  std::string csv_path = "to_benchmark.csv", png_path, json_path;
  bool mpc = false;
  int mpc_solves = 1000;
  std::string only;  // comma-separated method names; empty: all six
  std::string problems, problems_out, problem_task = "circle";
  int problem_count = config::to_benchmark::kProblemCount;
  solver::AdmmSettings admm_settings;
  {
    firmware::setup::CommandLine cl;
    auto text = [&cl](const char* name, std::string& out) {
      cl.option(name, [&out](std::string_view v) {
        out = v;
        return std::string();
      });
    };
    /// A positive number read as atoi / atof always read it.
    auto positive = [&cl](const char* name, auto& out) {
      cl.option(name, [name, &out](std::string_view v) {
        const std::string t(v);
        const auto value = static_cast<std::remove_reference_t<decltype(out)>>(
            std::is_integral_v<std::remove_reference_t<decltype(out)>> ? std::atoi(t.c_str())
                                                                       : std::atof(t.c_str()));
        if (!(value > 0)) return std::string(name) + " must be positive";
        out = value;
        return std::string();
      });
    };
    text("--csv", csv_path);
    text("--png", png_path);
    text("--json", json_path);
    cl.flag("--mpc", [&mpc] { mpc = true; });
    positive("--admm-iterations", admm_settings.max_iterations);
    positive("--ddp-iterations", admm_settings.ddp_iterations);
    positive("--rho-joint", admm_settings.rho_joint);
    positive("--rho-torque", admm_settings.rho_torque);
    positive("--rho-lambda", admm_settings.rho_lambda);
    positive("--circle-period", g_circle_period);
    positive("--ilqr-iterations", g_ilqr_cap);
    text("--problems", problems);
    text("--problems-out", problems_out);
    text("--problem-task", problem_task);
    positive("--problem-count", problem_count);
    cl.option("--relaxation", [&admm_settings](std::string_view v) {
      const double a = std::atof(std::string(v).c_str());
      if (!(a > 0 && a < 2)) return std::string("--relaxation must be in (0, 2)");
      admm_settings.relaxation = a;
      return std::string();
    });
    cl.flag("--residual-balancing", [&admm_settings] { admm_settings.residual_balancing = true; });
    cl.option("--methods", [&only](std::string_view v) {
      only = "," + std::string(v) + ",";
      return std::string();
    });
    positive("--mpc-solves", mpc_solves);
    const std::string error = cl.parse(firmware::setup::tokens(argc, argv));
    if (const auto status = firmware::setup::finish("to_benchmark", error, cl.help(), kUsage)) {
      return *status;
    }
  }

  if (!problems.empty()) {
    return runProblems(problems, problem_count, problems_out, problem_task, json_path);
  }
  reference_task::ArmTask task(circle());
  if (!task.ok) {
    std::fprintf(stderr, "to_benchmark: the reference could not be sampled\n");
    return 1;
  }
  auto guess = std::make_unique<reference_task::Solver::Traj>(task.guess);
  for (int k = 0; k < kN; ++k) {
    const auto i = static_cast<std::size_t>(k);
    if (!task.problem->step(k, guess->x[i], guess->u[i], guess->x[i + 1])) return 1;
  }
  const double initial_cost = fullCost(*task.problem, *guess);
  std::printf("problem: circle (%.1f s lap) at %.1f N, N = %d, dt = %.3f s; guess cost %.4g\n",
              g_circle_period, config::task::kNormalForce, kN, task.m.dt, initial_cost);

  auto wanted = [&](const char* name) {
    return only.empty() || only.find("," + std::string(name) + ",") != std::string::npos;
  };
  std::vector<Method> methods;
  if (wanted("admm3_consensus")) {
    methods.push_back(
        runAdmm("admm3_consensus", solver::AdmmVariant::k3Consensus, initial_cost, admm_settings));
  }
  if (wanted("admm3_sequential")) {
    methods.push_back(runAdmm("admm3_sequential", solver::AdmmVariant::k3Sequential, initial_cost,
                              admm_settings));
  }
  if (wanted("admm2_sequential")) {
    methods.push_back(runAdmm("admm2_sequential", solver::AdmmVariant::k2Sequential, initial_cost,
                              admm_settings));
  }
  if (wanted("ilqr_penalty")) methods.push_back(runPenalty(initial_cost));
  if (wanted("ipopt_collocation")) {
    methods.push_back(runIpopt(initial_cost, baselines::Transcription::kTrapezoidal));
  }
  if (wanted("ipopt_step")) {
    methods.push_back(runIpopt(initial_cost, baselines::Transcription::kPlannerStep));
  }

  std::FILE* csv = std::fopen(csv_path.c_str(), "w");
  if (csv == nullptr) {
    std::fprintf(stderr, "to_benchmark: cannot write %s\n", csv_path.c_str());
    return 1;
  }
  std::fprintf(csv, "method,ddp_iterations,time_s,normalised_cost,residual,violation\n");
  for (const Method& m : methods) {
    for (const Record& r : m.records) {
      std::fprintf(csv, "%s,%d,%.9g,%.9g,%.9g,%.9g\n", m.name.c_str(), r.ddp_iterations, r.time_s,
                   r.cost, r.residual, r.violation);
    }
  }
  std::fclose(csv);

  std::printf("%-18s %-10s %10s %12s %12s %10s %12s %12s  %s\n", "method", "converged", "time_s",
              "t_resid_s", "t_feas_s", "ddp_its", "final_cost", "final_resid", "status");
  using firmware::setup::significant;
  const auto g6 = [](double v) { return significant(v, 6); };  // "%.6g"; non-finite: null
  firmware::setup::Json json;
  json["problem"] = {{"N", kN}, {"dt", g6(task.m.dt)}, {"initial_cost", g6(initial_cost)}};
  json["methods"] = firmware::setup::Json::array();
  for (std::size_t i = 0; i < methods.size(); ++i) {
    const Method& m = methods[i];
    const Summary s = summarise(m);
    std::printf("%-18s %-10s %10s %12s %12s %10d %12.5g %12.3g  %s\n", m.name.c_str(),
                s.converged ? "yes" : "no", number(s.time_s).c_str(),
                number(s.time_to_residual_s).c_str(), number(s.time_to_feasible_s).c_str(),
                m.ddp_iterations, m.final_cost, m.final_residual, m.status.c_str());
    json["methods"].push_back({{"name", m.name},
                               {"converged", s.converged},
                               {"time_s", g6(s.time_s)},
                               {"time_to_residual_s", g6(s.time_to_residual_s)},
                               {"time_to_feasible_s", g6(s.time_to_feasible_s)},
                               {"ddp_iterations", s.converged ? s.iterations : m.ddp_iterations},
                               {"total_ddp_iterations", m.ddp_iterations},
                               {"final_cost", g6(m.final_cost)},
                               {"final_cost_rollout", g6(m.final_cost_rollout)},
                               {"final_residual", g6(m.final_residual)},
                               {"status", m.status}});
  }
  if (mpc) {
    const MpcFigures f = runMpc(mpc_solves);
    std::printf(
        "mpc: %d solves, wall time median %.3f ms, p99 %.3f ms, max %.3f ms; primal residual "
        "median %.2e, max %.2e; dual median %.2e; failures %d\n",
        f.solves, f.median_ms, f.p99_ms, f.max_ms, f.primal_median, f.primal_max, f.dual_median,
        f.failures);
    json["mpc"] = {{"solves", f.solves},
                   {"median_ms", g6(f.median_ms)},
                   {"p99_ms", g6(f.p99_ms)},
                   {"max_ms", g6(f.max_ms)},
                   {"primal_median", g6(f.primal_median)},
                   {"primal_max", g6(f.primal_max)},
                   {"dual_median", g6(f.dual_median)},
                   {"failures", f.failures}};
  }
  if (!json_path.empty() && !firmware::setup::writeJsonFile(json, json_path)) {
    std::fprintf(stderr, "to_benchmark: cannot write %s\n", json_path.c_str());
    return 1;
  }
  if (!png_path.empty()) {
    const std::string cmd = std::string("/usr/bin/python3 ") + SOFTMPC_SOURCE_DIR +
                            "/tools/scripts/plot_to_benchmark.py '" + csv_path + "' '" + png_path +
                            "'";
    if (std::system(cmd.c_str()) != 0) {
      std::fprintf(stderr, "to_benchmark: plotting failed (%s)\n", cmd.c_str());
      return 1;
    }
  }
  return 0;
}
