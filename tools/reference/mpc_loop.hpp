#pragma once
// Receding-horizon solves along a path with the nominal model as the plant: each step applies
// the plan's first control (the plant's next state is the plan's x[1]), shifts the ADMM state
// one knot (warm start of every primal and dual variable), samples the reference one dt on and
// solves with the MPC caps. For the solve-time benchmark and `to_benchmark --mpc`.

#include <memory>

#include "tools/reference/arm_task.hpp"

namespace reference_task {

class MpcLoop {
 public:
  using Admm = ocp::ArmAdmm<kN>;

  explicit MpcLoop(
      const reference::Path& path = reference::Path::fromConfig(reference::PathKind::kCircle),
      solver::AdmmVariant variant = solver::AdmmVariant::k3Consensus)
      : task_(path),
        path_(path),
        force_(reference::ForceProfile::fromConfig(reference::ForceProfileKind::kConstant)),
        variant_(variant),
        admm_(std::make_unique<Admm>(task_.m, ocp::CostWeights::fromConfig())) {
    nominal_.fill(task_.hold);
    ok_ = task_.ok && admm_->setReference(task_.ref, nominal_) == reference::ReferenceStatus::kOk &&
          admm_->initialize(task_.guess);
    if (!ok_) return;
    // The first plan is an offline solve; the loop then runs with the MPC caps.
    solver::AdmmInfo info;
    const solver::AdmmStatus s =
        admm_->solve(variant_, task_.guess.x[0], info, [] { return false; });
    ok_ = s == solver::AdmmStatus::kConverged || s == solver::AdmmStatus::kMaxIterations;
    admm_->solver().settings() = solver::AdmmSettings::mpc();
  }

  [[nodiscard]] bool ok() const noexcept { return ok_; }
  [[nodiscard]] double time() const noexcept { return t_; }
  Admm& admm() noexcept { return *admm_; }
  const ArmTask& task() const noexcept { return task_; }

  /// One MPC step; the solve's status (a failed reference sampling is kNonFinite).
  solver::AdmmStatus step(solver::AdmmInfo& info) noexcept {
    const model::VecX x0 = admm_->solver().state().traj.x[1];
    t_ += task_.m.dt;
    admm_->solver().shift(1);
    if (reference::sampleHorizon(path_, force_, t_, task_.m.dt, ref_) !=
            reference::ReferenceStatus::kOk ||
        admm_->setReference(ref_, nominal_) != reference::ReferenceStatus::kOk) {
      info.status = solver::AdmmStatus::kNonFinite;
      return info.status;
    }
    return admm_->solve(variant_, x0, info, [] { return false; });
  }

 private:
  ArmTask task_;
  reference::Path path_;
  reference::ForceProfile force_;
  solver::AdmmVariant variant_;
  std::unique_ptr<Admm> admm_;
  reference::ReferenceHorizon<kN> ref_{};
  std::array<model::VecU, kN + 1> nominal_{};
  double t_ = 0;
  bool ok_ = false;
};

}  // namespace reference_task
