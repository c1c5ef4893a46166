#pragma once
// The paper's "vanilla DDP" baseline: every constraint of Formulation 1 lumped into the cost as
// a quadratic penalty on its violation, w/2 max(0, c)^2 per scalar constraint c <= 0 (joint,
// velocity, torque and normal-force bounds, and the contact constraint g(x) with its exact
// gradient), so that plain iLQR solves it. Gauss-Newton Hessian w grad c^T grad c where c > 0.
// Also the constraint violation measure the solver comparison reports for every method.

#include <algorithm>
#include <array>

#include "planner/model/contact_constraint.hpp"
#include "planner/ocp/arm_problem.hpp"
#include "planner/ocp/projection.hpp"

namespace planner::ocp {

struct PenaltyWeights {
  double joint = config::penalty::kJoint;        ///< [1/rad^2]
  double velocity = config::penalty::kVelocity;  ///< [s^2/rad^2]
  double torque = config::penalty::kTorque;      ///< [1/(N m)^2]
  double force = config::penalty::kForce;        ///< [1/N^2] normal-force band
  double contact = config::penalty::kContact;    ///< [1/N^2] contact constraint
};

/// Largest violation at one knot [rad, rad/s, N m, N mixed: each in its own unit]; u optional.
struct KnotViolation {
  double joint = 0, velocity = 0, torque = 0, force = 0, contact = 0;
  [[nodiscard]] double max() const noexcept {
    return std::max({joint, velocity, torque, force, contact});
  }
};

/// Violations of x (and u, if given) against the boxes and the contact constraint for the path
/// normal e and curvature kappa. False if the contact constraint cannot be evaluated.
[[nodiscard]] inline bool knotViolation(const model::CoupledModel& model, model::CoupledData& data,
                                        const Bounds& b, const VecX& x, const VecU* u,
                                        const Vec3& e, double kappa, KnotViolation& out) noexcept {
  const VecQ q = model::positions(x), qd = model::velocities(x);
  out.joint = std::max({0.0, (q - b.q_max).maxCoeff(), (b.q_min - q).maxCoeff()});
  out.velocity = std::max(0.0, (qd.cwiseAbs() - b.qd_max).maxCoeff());
  out.torque = u != nullptr ? std::max(0.0, (u->cwiseAbs() - b.tau_max).maxCoeff()) : 0.0;
  const double F_n = model.contact.n.dot(model::force(x));
  out.force = std::max({0.0, F_n - b.F_n_max, b.F_n_min - F_n});
  model::ContactConstraintValue c;
  if (model::contactConstraint(model, data, x, e, kappa, c) != model::ModelStatus::kOk) {
    return false;
  }
  out.contact = std::max(0.0, c.g);
  return true;
}

template <int N>
class PenaltyProblem {
 public:
  static constexpr int kNx = model::kNx, kNu = model::kNu, kN = N;
  using Derivs = solver::StageDerivatives<kNx, kNu>;

  PenaltyProblem(ArmProblem<N>& base, const model::CoupledModel& model, const Bounds& bounds,
                 const PenaltyWeights& weights = {})
      : base_(base), model_(model), data_(model), bounds_(bounds), w_(weights) {}

  /// Per knot 0..N: unit path normal and curvature of the contact constraint.
  std::array<Vec3, N + 1> path_normal{};
  std::array<double, N + 1> kappa{};

  /// The penalties are squares with positive weights: bounded below if the base is.
  bool nonNegativeCost() const noexcept requires requires(const ArmProblem<N>& b) {
    b.nonNegativeCost();
  }
  { return base_.nonNegativeCost(); }

  bool step(int k, const VecX& x, const VecU& u, VecX& x_next) noexcept {
    return base_.step(k, x, u, x_next);
  }
  bool linearize(int k, const VecX& x, const VecU& u, VecX& x_next, MatXX& A, MatXU& B) noexcept {
    return base_.linearize(k, x, u, x_next, A, B);
  }
  bool stageCost(int k, const VecX& x, const VecU& u, Derivs& d, bool derivatives) noexcept {
    if (!base_.stageCost(k, x, u, d, derivatives)) return false;
    // Without derivatives the base writes only the value: the rest goes to scratch.
    Derivs& g = derivatives ? d : scratch_;
    for (int i = 0; i < kNu; ++i) {  // torque box
      box(u[i], -bounds_.tau_max[i], bounds_.tau_max[i], w_.torque, d.value, g.lu[i], g.luu(i, i));
    }
    return k == 0 || statePenalties(k, x, d, g, derivatives);  // x_0 is given: nothing to penalise
  }
  bool terminalCost(const VecX& x, Derivs& d, bool derivatives) noexcept {
    return base_.terminalCost(x, d, derivatives) &&
           statePenalties(N, x, d, derivatives ? d : scratch_, derivatives);
  }

 private:
  /// w/2 (v - hi)^2 above hi, w/2 (lo - v)^2 below lo, onto value, gradient g and Hessian h.
  static void box(double v, double lo, double hi, double w, double& value, double& g,
                  double& h) noexcept {
    const double e = v > hi ? v - hi : (v < lo ? v - lo : 0.0);
    if (e == 0.0) return;
    value += 0.5 * w * e * e;
    g += w * e;
    h += w;
  }

  /// Values onto d, gradients and Hessians onto g (d itself, or scratch); without derivatives
  /// the contact constraint's value alone (its gradient costs two motion passes more).
  bool statePenalties(int k, const VecX& x, Derivs& d, Derivs& g, bool derivatives) noexcept {
    for (int i = 0; i < model::kNq; ++i) {
      const int iq = model::kStateQ + i, iv = model::kStateQd + i;
      box(x[iq], bounds_.q_min[i], bounds_.q_max[i], w_.joint, d.value, g.lx[iq], g.lxx(iq, iq));
      box(x[iv], -bounds_.qd_max[i], bounds_.qd_max[i], w_.velocity, d.value, g.lx[iv],
          g.lxx(iv, iv));
    }
    // The normal-force band on n.F: gradient along n.
    const Vec3& n = model_.contact.n;
    double value = 0, gn = 0, hn = 0;
    box(n.dot(model::force(x)), bounds_.F_n_min, bounds_.F_n_max, w_.force, value, gn, hn);
    if (hn > 0) {
      d.value += value;
      g.lx.segment<model::kNf>(model::kStateF) += gn * n;
      g.lxx.block<model::kNf, model::kNf>(model::kStateF, model::kStateF) += hn * n * n.transpose();
    }
    const auto i = static_cast<std::size_t>(k);
    const model::ModelStatus st =
        derivatives ? model::contactConstraint(model_, data_, x, path_normal[i], kappa[i], c_)
                    : model::contactConstraintValue(model_, data_, x, path_normal[i], kappa[i], c_);
    if (st != model::ModelStatus::kOk) return false;
    if (!derivatives) {
      if (c_.g > 0) d.value += 0.5 * w_.contact * c_.g * c_.g;
      return std::isfinite(d.value);
    }
    if (c_.g > 0) {
      d.value += 0.5 * w_.contact * c_.g * c_.g;
      g.lx += w_.contact * c_.g * c_.dg_dx.transpose();
      g.lxx.noalias() += w_.contact * c_.dg_dx.transpose() * c_.dg_dx;
    }
    return std::isfinite(d.value);
  }

  ArmProblem<N>& base_;
  const model::CoupledModel& model_;
  model::CoupledData data_;
  Bounds bounds_;
  PenaltyWeights w_;
  model::ContactConstraintValue c_;
  Derivs scratch_;  ///< sink of the derivatives nobody asked for
};

}  // namespace planner::ocp
