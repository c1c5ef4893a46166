#pragma once
// The pose-tracking task of Formulation 1 as a weighted residual, for the IK block:
//   r(q) = [sqrt(W_p) (p_c(q) - p_d); sqrt(W_o) (z_tool(q) + n)],   |r|^2 = the pose cost
// with J = dr/dq (p_c moves with the tip centre; dz/dq_j = w_j x z). The same residual and
// Jacobian as the pose terms of planner/ocp/cost.hpp.

#include <array>
#include <cmath>

#include "planner/model/coupled_dynamics.hpp"
#include "planner/model/kinematics.hpp"
#include "planner/ocp/cost.hpp"

namespace planner::ocp {

using Vec6 = Eigen::Matrix<double, 6, 1>;
using Mat6Q = Eigen::Matrix<double, 6, model::kNq>;

/// r and J at q for the target contact point p_d. Uses data as scratch (kinematics of q).
/// False for a non-finite q or p_d.
[[nodiscard]] bool poseResidual(const model::CoupledModel& model, model::RobotData& data,
                                double w_position, double w_orientation, const VecQ& q,
                                const Vec3& p_d, Vec6& r, Mat6Q& J) noexcept;

/// The arm as the Kinematics of solver::DifferentialIk: knot k tracks targets[k].
/// [m] the second joint's origin (on the first joint's axis, so fixed in the base frame) and
/// the longest chain from it to the tip's surface (every link offset stretched out).
inline const Vec3 kShoulder = [] {
  const auto& l = config::robot::kLinks;
  return Vec3(l[0].pos.x + l[1].pos.x, l[0].pos.y + l[1].pos.y, l[0].pos.z + l[1].pos.z);
}();
inline const double kReach = [] {
  auto norm = [](const config::Vec3& v) { return std::sqrt(config::norm2(v)); };
  double r = 0;
  for (std::size_t i = 2; i < config::robot::kLinks.size(); ++i)
    r += norm(config::robot::kLinks[i].pos);
  const auto& t = config::robot::kTool;
  return r + norm(t.flange_pos) + norm(t.tip_center) + t.tip_radius;
}();

template <int N>
class ArmKinematics {
 public:
  static constexpr int kNq = model::kNq, kNr = 6;

  ArmKinematics(const model::CoupledModel& model, const CostWeights& weights)
      : model_(model), data_(model.robot), weights_(weights) {}

  /// [m] contact point targets of knots 0..N.
  std::array<Vec3, N + 1> targets{};

  bool residual(int k, const VecQ& q, Vec6& r, Mat6Q& J) noexcept {
    return poseResidual(model_, data_, weights_.position, weights_.orientation, q,
                        targets[static_cast<std::size_t>(k)], r, J);
  }
  /// Within the sphere the arm can reach around its shoulder (the second joint's origin). A
  /// non-finite target passes here and is reported non-finite by residual().
  bool reachable(int k) const noexcept {
    return !((targets[static_cast<std::size_t>(k)] - kShoulder).norm() > kReach);
  }
  /// [m] |p_c(q) - p_d|.
  double taskError(int k, const VecQ& q) noexcept {
    if (!q.allFinite()) return std::nan("");
    model::forwardKinematics(model_.robot, data_, q);
    return (data_.contact_pos - targets[static_cast<std::size_t>(k)]).norm();
  }

 private:
  const model::CoupledModel& model_;
  model::RobotData data_;
  CostWeights weights_;
};

}  // namespace planner::ocp
