#pragma once
// The IK block of the ADMM: trajectory-wide first-order differential IK. At every knot k it
// minimises
//   phi_k(q) = |r_k(q)|^2 + rho/2 |q - z_k|^2
// with r_k the weighted pose residual (task) and z_k the posture the ADMM couples q to. Each
// iteration is a damped least-squares (Levenberg-Marquardt) step on the linearised task,
//   (J^T J + (rho/2 + lambda) I) dq = -(J^T r + rho/2 (q - z)),
// which, by the push-through identity, is the DLS step of the task plus the posture pull
// filtered by (J^T J + rho/2 I)^-1 rho/2: for rho/2 << the task's singular values squared the
// pull acts only in the task's null space (redundancy resolution); near singular directions it
// also damps the task. A backtracking line search on phi_k keeps every accepted step a descent.
//
// A Kinematics provides
//   static constexpr int kNq, kNr;
//   bool residual(int k, const VecQ& q, VecR& r, MatRQ& J);   false on non-finite input
//   double taskError(int k, const VecQ& q);   [m] the unweighted position error (reported)
//   bool reachable(int k);                     knot k's target within the arm's reach

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <array>
#include <cmath>
#include <cstdint>

#include "config/solver.hpp"

namespace planner::solver {

enum class IkStatus : std::uint8_t {
  kConverged,      ///< every knot's step below tolerance
  kMaxIterations,  ///< some knot hit the cap; its best iterate is kept
  kNonFinite,      ///< a residual or posture was not finite; the previous solution is kept
  kUnreachable     ///< a knot's target is out of the arm's reach; the previous solution kept
};

struct IkSettings {
  int max_iterations = config::ik::kBlockIterations;
  double step_tolerance = config::ik::kStepTolerance;  ///< [rad] on |dq|_inf
  double damping = config::ik::kDamping;               ///< lambda of the LM step
  int line_search_steps = config::ik::kLineSearchSteps;
};

struct IkInfo {
  int max_knot_iterations = 0;  ///< the most iterations any knot took
  double max_task_error = 0;    ///< [m] the largest task error over the knots
  IkStatus status = IkStatus::kConverged;
};

template <int Nq, int Nr, int N>
class DifferentialIk {
 public:
  using VecQ = Eigen::Matrix<double, Nq, 1>;
  using VecR = Eigen::Matrix<double, Nr, 1>;
  using MatRQ = Eigen::Matrix<double, Nr, Nq>;
  using MatQQ = Eigen::Matrix<double, Nq, Nq>;
  using Knots = std::array<VecQ, N + 1>;

  explicit DifferentialIk(const IkSettings& settings = {}) : settings_(settings) {}

  IkSettings& settings() noexcept { return settings_; }

  /// Minimises every phi_k from the warm start q (in/out). On kNonFinite or kUnreachable, q is
  /// left as it was given. A target within reach but not attainable with the tool normal to
  /// the surface is not an error: the block returns the least-squares compromise (its task
  /// error is in info).
  template <class Kinematics>
  IkStatus solve(Kinematics& kin, const Knots& z, double rho, Knots& q, IkInfo& info) noexcept {
    static_assert(Kinematics::kNq == Nq && Kinematics::kNr == Nr);
    info = IkInfo{};
    if (!(std::isfinite(rho) && rho >= 0)) return finish(info, IkStatus::kNonFinite);
    for (int k = 0; k <= N; ++k) {
      if (!kin.reachable(k)) return finish(info, IkStatus::kUnreachable);
    }
    for (int k = 0; k <= N; ++k) {
      const auto i = static_cast<std::size_t>(k);
      work_[i] = q[i];
      int iterations = 0;
      const IkStatus s = solveKnot(kin, k, z[i], rho, work_[i], iterations);
      info.max_knot_iterations = std::max(info.max_knot_iterations, iterations);
      if (s == IkStatus::kNonFinite) return finish(info, s);
      if (s == IkStatus::kMaxIterations) info.status = s;
      const double e = kin.taskError(k, work_[i]);
      if (!std::isfinite(e)) return finish(info, IkStatus::kNonFinite);
      info.max_task_error = std::max(info.max_task_error, e);
    }
    q = work_;
    return info.status;
  }

 private:
  static IkStatus finish(IkInfo& info, IkStatus s) noexcept {
    info.status = s;
    return s;
  }

  template <class Kinematics>
  IkStatus solveKnot(Kinematics& kin, int k, const VecQ& z, double rho, VecQ& q,
                     int& iterations) noexcept {
    if (!z.allFinite() || !kin.residual(k, q, r_, J_)) return IkStatus::kNonFinite;
    const double half_rho = 0.5 * rho;
    double phi = r_.squaredNorm() + half_rho * (q - z).squaredNorm();
    for (iterations = 0; iterations < settings_.max_iterations; ++iterations) {
      const VecQ g = J_.transpose() * r_ + half_rho * (q - z);
      H_.noalias() = J_.transpose() * J_;
      H_.diagonal().array() += half_rho + settings_.damping;
      llt_.compute(H_);
      if (llt_.info() != Eigen::Success) return IkStatus::kNonFinite;
      const VecQ dq = -llt_.solve(g);
      if (!dq.allFinite()) return IkStatus::kNonFinite;
      if (dq.template lpNorm<Eigen::Infinity>() <= settings_.step_tolerance) {
        return IkStatus::kConverged;
      }
      // Backtracking: the Gauss-Newton step can overshoot where the pose is far from linear.
      double alpha = 1.0;
      bool accepted = false;
      for (int ls = 0; ls < settings_.line_search_steps; ++ls, alpha *= 0.5) {
        trial_ = q + alpha * dq;
        if (!kin.residual(k, trial_, residual_trial_, jacobian_trial_)) continue;
        const double phi_trial =
            residual_trial_.squaredNorm() + half_rho * (trial_ - z).squaredNorm();
        if (phi_trial <= phi) {
          q = trial_;
          r_ = residual_trial_;
          J_ = jacobian_trial_;
          phi = phi_trial;
          accepted = true;
          break;
        }
      }
      // No decrease along a descent direction: q is stationary to rounding.
      if (!accepted) return IkStatus::kConverged;
    }
    return IkStatus::kMaxIterations;
  }

  IkSettings settings_;
  Knots work_{};
  VecR r_, residual_trial_;
  MatRQ J_, jacobian_trial_;
  MatQQ H_;
  VecQ trial_;
  Eigen::LLT<MatQQ> llt_;
};

}  // namespace planner::solver
