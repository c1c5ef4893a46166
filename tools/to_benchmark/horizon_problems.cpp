#include "tools/to_benchmark/horizon_problems.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <sstream>

#include "config/tools/to_benchmark.hpp"
#include "tools/baselines/ipopt_collocation.hpp"
#include "tools/to_benchmark/measures.hpp"

namespace to_benchmark {
namespace {

using Clock = std::chrono::steady_clock;
using Traj = reference_task::Solver::Traj;
namespace cfg = config::to_benchmark;

double secondsSince(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream stream(line);
  std::string cell;
  while (std::getline(stream, cell, ',')) out.push_back(cell);
  return out;
}

/// The sample's columns in the firmware log's names: task_time, state, then x0, then the offset.
std::vector<std::string> sampleColumns() {
  std::vector<std::string> names = {"task_time", "state"};
  for (const char* part : {"q", "qd"}) {
    for (int j = 1; j <= model::kNq; ++j) names.push_back(part + std::to_string(j));
  }
  for (const char* axis : {"force_x", "force_y", "force_z"}) names.emplace_back(axis);
  names.emplace_back("surface_offset");
  return names;
}

const char* ilqrStatus(solver::SolverStatus s) {
  switch (s) {
    case solver::SolverStatus::kConverged:
      return "converged";
    case solver::SolverStatus::kMaxIterations:
      return "max_iterations";
    case solver::SolverStatus::kStopped:
      return "stopped";
    case solver::SolverStatus::kNonFinite:
      return "non_finite";
    case solver::SolverStatus::kNoDescent:
      return "no_descent";
  }
  return "?";
}

/// The penalty iLQR to convergence from `start` (x[0] and u used).
SolverAnswer solveIlqr(const reference_task::ArmTask& task, const Traj& start, Traj& out) {
  ocp::PenaltyProblem<kN> problem = penaltyProblem(task);
  solver::IlqrSettings s;
  s.max_iterations = cfg::kConvergedIterations;
  s.cost_tolerance = cfg::kConvergedCostTolerance;
  s.gradient_tolerance = cfg::kConvergedGradientTolerance;
  auto ilqr = std::make_unique<reference_task::Solver>(s);
  out = start;
  solver::SolveInfo info;
  const auto t0 = Clock::now();
  const solver::SolverStatus st = ilqr->solve(problem, out, info, [] { return false; });
  SolverAnswer a;
  a.time_s = secondsSince(t0);
  a.status = ilqrStatus(st);
  a.iterations = info.iterations;
  a.cost = fullCost(*task.problem, out);
  a.violation = maxViolation(task, out);
  return a;
}

/// The consensus ADMM from the guess with the offline caps (config::admm).
SolverAnswer solveAdmm(const reference_task::ArmTask& task) {
  auto admm = std::make_unique<ocp::ArmAdmm<kN>>(task.m, ocp::CostWeights::fromConfig());
  std::array<model::VecU, kN + 1> nominal;
  nominal.fill(task.hold);
  SolverAnswer a;
  if (admm->setReference(task.ref, nominal) != planner::reference::ReferenceStatus::kOk ||
      !admm->initialize(task.guess)) {
    a.status = "setup_failed";
    return a;
  }
  solver::AdmmInfo info;
  const auto t0 = Clock::now();
  const solver::AdmmStatus st =
      admm->solve(solver::AdmmVariant::k3Consensus, task.guess.x[0], info, [] { return false; });
  a.time_s = secondsSince(t0);
  a.status = admmStatus(st);
  a.iterations = info.ddp_iterations;
  const Traj& traj = admm->solver().state().traj;
  a.cost = fullCost(*task.problem, traj);
  a.violation = maxViolation(task, traj);
  return a;
}

/// Ipopt on the planner's step from (x_guess, u_guess); its controls rolled through the step
/// into `out` (the defects are below Ipopt's tolerance: the rollout is its trajectory).
SolverAnswer solveIpopt(const reference_task::ArmTask& task, const Traj* start, Traj& out) {
  baselines::CollocationProblem p = baselines::armTaskProblem(task);
  p.transcription = baselines::Transcription::kPlannerStep;
  if (start != nullptr) {
    for (std::size_t k = 0; k <= static_cast<std::size_t>(kN); ++k) p.x_guess[k] = start->x[k];
    for (std::size_t k = 0; k < static_cast<std::size_t>(kN); ++k) p.u_guess[k] = start->u[k];
  }
  const baselines::CollocationResult r = baselines::solveCollocation(p);
  SolverAnswer a;
  a.status = r.message;
  a.iterations = r.iterations;
  a.time_s = r.wall_time_s;
  out = task.guess;
  bool ok = r.u.size() == static_cast<std::size_t>(kN) + 1;
  for (int k = 0; ok && k < kN; ++k) {
    const auto i = static_cast<std::size_t>(k);
    out.u[i] = r.u[i];
    ok = task.problem->step(k, out.x[i], out.u[i], out.x[i + 1]);
  }
  a.cost = ok ? fullCost(*task.problem, out) : std::nan("");
  a.violation = ok ? maxViolation(task, out) : std::nan("");
  return a;
}

}  // namespace

std::string readHorizonSamples(const std::string& path, int count,
                               std::vector<HorizonSample>& out) {
  std::ifstream in(path);
  std::string line;
  if (!in || !std::getline(in, line)) return "cannot read " + path;
  const std::vector<std::string> header = split(line);
  const std::vector<std::string> names = sampleColumns();
  std::vector<std::size_t> col;
  for (const std::string& name : names) {
    std::size_t i = 0;
    while (i < header.size() && header[i] != name) ++i;
    if (i == header.size()) return path + ": no column " + name + " (not a firmware log?)";
    col.push_back(i);
  }
  std::vector<HorizonSample> tracking;
  int row = 1;
  while (std::getline(in, line)) {
    ++row;
    const std::vector<std::string> cells = split(line);
    double v[2 * model::kNq + model::kNf + 2] = {};
    for (std::size_t i = 0; i < col.size(); ++i) {
      if (col[i] >= cells.size()) return path + ": row " + std::to_string(row) + " is short";
      if (i == 1) continue;  // the state's name
      const std::string& cell = cells[col[i]];
      char* end = nullptr;
      v[i == 0 ? 0 : i - 1] = std::strtod(cell.c_str(), &end);
      if (end == cell.c_str()) {
        return path + ": row " + std::to_string(row) + ", " + names[i] + " is not a number";
      }
    }
    if (cells[col[1]] != "track") continue;
    HorizonSample s;
    s.task_time = v[0];
    for (int j = 0; j < model::kNx; ++j) s.x0[j] = v[1 + j];
    s.surface_offset = v[1 + model::kNx];
    if (!(std::isfinite(s.task_time) && s.x0.allFinite() && std::isfinite(s.surface_offset))) {
      return path + ": row " + std::to_string(row) + " is not finite";
    }
    tracking.push_back(s);
  }
  if (tracking.empty()) return path + ": no tracking rows";
  if (count < 1) return "the problem count must be positive";
  out.clear();
  const std::size_t n = tracking.size();
  const auto wanted = static_cast<std::size_t>(count) < n ? static_cast<std::size_t>(count) : n;
  for (std::size_t i = 0; i < wanted; ++i) {
    // Evenly spaced, the first and the last tracking rows included.
    const std::size_t at = wanted == 1 ? 0 : i * (n - 1) / (wanted - 1);
    out.push_back(tracking[at]);
  }
  return {};
}

std::string writeHorizonSamples(const std::string& path,
                                const std::vector<HorizonSample>& samples) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (f == nullptr) return "cannot write " + path;
  const std::vector<std::string> names = sampleColumns();
  for (std::size_t i = 0; i < names.size(); ++i) {
    std::fprintf(f, "%s%s", i == 0 ? "" : ",", names[i].c_str());
  }
  std::fprintf(f, "\n");
  for (const HorizonSample& s : samples) {
    std::fprintf(f, "%.9f,track", s.task_time);
    for (int j = 0; j < model::kNx; ++j) std::fprintf(f, ",%.17g", s.x0[j]);
    std::fprintf(f, ",%.17g\n", s.surface_offset);
  }
  return std::fclose(f) == 0 ? std::string() : "cannot write " + path;
}

ProblemComparison compareOnProblem(const HorizonSample& sample,
                                   const planner::reference::Path& path,
                                   const planner::reference::ForceProfile& force) {
  ProblemComparison c;
  c.sample = sample;
  const auto task = std::make_unique<reference_task::ArmTask>(path, force, sample.task_time,
                                                              sample.x0, sample.surface_offset);
  if (!task->ok) {
    c.ilqr.status = c.admm.status = c.ipopt.status = "bad_problem";
    return c;
  }
  auto rolled = std::make_unique<Traj>(task->guess);
  for (int k = 0; k < kN; ++k) {
    const auto i = static_cast<std::size_t>(k);
    if (!task->problem->step(k, rolled->x[i], rolled->u[i], rolled->x[i + 1])) break;
  }
  c.guess_cost = fullCost(*task->problem, *rolled);
  auto ilqr = std::make_unique<Traj>();
  auto ipopt = std::make_unique<Traj>();
  auto scratch = std::make_unique<Traj>();
  c.ilqr = solveIlqr(*task, task->guess, *ilqr);
  c.admm = solveAdmm(*task);
  c.ipopt = solveIpopt(*task, nullptr, *ipopt);
  c.ipopt_from_ilqr = solveIpopt(*task, ilqr.get(), *scratch);
  c.ilqr_from_ipopt = solveIlqr(*task, *ipopt, *scratch);
  return c;
}

}  // namespace to_benchmark
