#pragma once
// The projection block of the ADMM at one knot (paper eq. for phi-bar): q onto the joint box,
// u onto the torque box, and lambda = (qd, F) onto the intersection of the velocity box, the
// normal-force band and the contact cone at q. The intersection has no closed-form projection
// (and Dykstra's alternating projection needs 10^4+ passes where the two sets meet at a small
// angle): it is solved exactly through the KKT conditions, a scalar search on the cone's
// multiplier around a 7-variable box-constrained QP (knot_projection.cpp).

#include <array>

#include "config/solver.hpp"
#include "planner/ocp/projection.hpp"

namespace planner::ocp {

using VecL = Eigen::Matrix<double, model::kNq + model::kNf, 1>;  ///< lambda = (qd, F)

/// Nearest point of {|qd| <= qd_max, F_n_min <= n.F <= F_n_max} x cone to lambda (in/out).
/// iterations: multiplier iterations used (0 if the box projection is already in the cone).
/// kNotConverged leaves lambda unchanged.
[[nodiscard]] ProjectionStatus projectLambda(const Bounds& b, const ContactCone& cone, VecL& lambda,
                                             int& iterations) noexcept;

/// The arm's projection block over a horizon: knot k's cone from its reference path normal and
/// curvature, evaluated at the projected configuration of that knot.
template <int N>
class ArmProjector {
 public:
  ArmProjector(const model::CoupledModel& model, const Bounds& bounds)
      : model_(model), data_(model), bounds_(bounds) {}

  /// Per knot 0..N: unit path normal in the surface plane and curvature [1/m].
  std::array<Vec3, N + 1> path_normal{};
  std::array<double, N + 1> kappa{};

  const Bounds& bounds() const noexcept { return bounds_; }
  int multiplierIterations() const noexcept { return multiplier_iterations_; }

  /// q onto the joint box, then lambda onto its set at the projected q.
  [[nodiscard]] ProjectionStatus project(int k, VecQ& q, VecL& lambda) noexcept {
    if (!q.allFinite() || !lambda.allFinite()) return ProjectionStatus::kNonFinite;
    q = projectPositions(bounds_, q);
    const auto i = static_cast<std::size_t>(k);
    if (ContactCone::at(model_, data_, q, path_normal[i], kappa[i], cone_) !=
        model::ModelStatus::kOk) {
      return ProjectionStatus::kNonFinite;
    }
    int iterations = 0;
    const ProjectionStatus s = projectLambda(bounds_, cone_, lambda, iterations);
    multiplier_iterations_ = std::max(multiplier_iterations_, iterations);
    return s;
  }
  [[nodiscard]] ProjectionStatus projectControl(int, VecU& u) noexcept {
    if (!u.allFinite()) return ProjectionStatus::kNonFinite;
    u = projectTorques(bounds_, u);
    return ProjectionStatus::kOk;
  }
  void resetCounters() noexcept { multiplier_iterations_ = 0; }

  /// x_0 inside the joint position and velocity boxes (to `tol`); its force and the cone are
  /// what was measured and are not constrained.
  [[nodiscard]] bool initialStateFeasible(const VecQ& q, const VecL& lambda) const noexcept {
    const double tol = config::projection::kInitialStateTolerance;
    const VecQ qd = lambda.head<model::kNq>();
    return q.allFinite() && lambda.allFinite() && (q - bounds_.q_max).maxCoeff() <= tol &&
           (bounds_.q_min - q).maxCoeff() <= tol &&
           (qd.cwiseAbs() - bounds_.qd_max).maxCoeff() <= tol;
  }

 private:
  const model::CoupledModel& model_;
  model::CoupledData data_;
  Bounds bounds_;
  ContactCone cone_{};
  int multiplier_iterations_ = 0;
};

}  // namespace planner::ocp
