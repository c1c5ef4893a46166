#pragma once
// The arm task assembled for the ADMM of planner/solver/admm.hpp: the coupled dynamics with the
// force, torque and velocity terms (the 3-block variants; the pose task goes to the IK block)
// or with the full cost (the 2-block variant), the pose task as IK kinematics, and the arm's
// projection block, all fed from one reference horizon.

#include <array>

#include "planner/model/hertz.hpp"
#include "planner/ocp/arm_problem.hpp"
#include "planner/ocp/knot_projection.hpp"
#include "planner/ocp/pose_residual.hpp"
#include "planner/reference/horizon.hpp"
#include "planner/solver/admm.hpp"

namespace planner::ocp {

/// The target of a reference knot: the contact point where the tip presses the surface point
/// with the desired force (the Hertz indentation d(F_d) below it along -n), so that the pose
/// task and the force task agree; tracking the surface point itself would ask the IK block to
/// lift the tip off while the DDP block presses it in.
[[nodiscard]] inline KnotTarget pressedTarget(const model::CoupledModel& model,
                                              const reference::ReferenceKnot& knot,
                                              const VecU& u_nom) noexcept {
  const double depth =
      model::hertz::indentation(std::max(knot.F_d, 0.0), model.contact.E_star, model.contact.R);
  return {knot.path.p - depth * model.contact.n, knot.F_d, u_nom};
}

template <int N>
class ArmAdmm {
 public:
  using Solver = solver::Admm<model::kNq, model::kNq + model::kNf, model::kNu, 6, N>;
  using Traj = typename Solver::Traj;

  ArmAdmm(const model::CoupledModel& model, const CostWeights& weights,
          const solver::AdmmSettings& settings = {})
      : model_(model),
        task_free_(model, withoutPose(weights)),
        full_(model, weights),
        kinematics_(model, weights),
        projector_(model, Bounds::fromRobot(model.robot)),
        solver_(settings) {}

  /// Knot targets from a sampled horizon and the nominal torques u_nom[k]. kNonFinite (and
  /// nothing changed) for a non-finite reference.
  [[nodiscard]] reference::ReferenceStatus setReference(const reference::ReferenceHorizon<N>& ref,
                                                        const std::array<VecU, N + 1>& u_nom) {
    for (std::size_t i = 0; i <= static_cast<std::size_t>(N); ++i) {
      const auto& r = ref[i];
      if (!(r.path.p.allFinite() && r.path.normal.allFinite() && std::isfinite(r.path.kappa) &&
            r.path.kappa >= 0 && std::isfinite(r.F_d) && u_nom[i].allFinite())) {
        return reference::ReferenceStatus::kNonFinite;
      }
    }
    for (std::size_t i = 0; i <= static_cast<std::size_t>(N); ++i) {
      const KnotTarget t = pressedTarget(model_, ref[i], u_nom[i]);
      task_free_.targets[i] = t;
      full_.targets[i] = t;
      kinematics_.targets[i] = t.p_d;
      projector_.path_normal[i] = ref[i].path.normal;
      projector_.kappa[i] = ref[i].path.kappa;
    }
    return reference::ReferenceStatus::kOk;
  }

  /// Cold start from guess.x[0] and guess.u (see Admm::initialize).
  [[nodiscard]] bool initialize(const Traj& guess) noexcept {
    return solver_.initialize(full_, guess, projector_);
  }

  template <class Stop, class Parallel = solver::Sequential, class Observer = solver::NoObserver>
  solver::AdmmStatus solve(solver::AdmmVariant variant, const VecX& x0, solver::AdmmInfo& info,
                           Stop&& stop, Parallel&& parallel = {}, Observer&& observe = {}) {
    auto& dynamics = variant == solver::AdmmVariant::k2Sequential ? full_ : task_free_;
    return solver_.solve(dynamics, kinematics_, projector_, variant, x0, info,
                         std::forward<Stop>(stop), std::forward<Parallel>(parallel),
                         std::forward<Observer>(observe));
  }

  Solver& solver() noexcept { return solver_; }
  ArmProblem<N>& fullProblem() noexcept { return full_; }
  ArmProjector<N>& projector() noexcept { return projector_; }

 private:
  static CostWeights withoutPose(CostWeights w) noexcept {
    w.position = 0;
    w.orientation = 0;
    return w;
  }

  const model::CoupledModel& model_;
  ArmProblem<N> task_free_;  ///< force + torque + velocity terms: the 3-block DDP cost
  ArmProblem<N> full_;       ///< Formulation 1's whole cost: the 2-block DDP cost
  ArmKinematics<N> kinematics_;
  ArmProjector<N> projector_;
  Solver solver_;
};

}  // namespace planner::ocp
