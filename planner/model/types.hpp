#pragma once
// Fixed-size Eigen types shared by the planner's models. Dimensions come from config.

#include <Eigen/Core>
#include <cstdint>

#include "config/robot.hpp"

namespace planner::model {

inline constexpr int kNq = config::robot::kNq;  ///< joints
inline constexpr int kNf = 3;                   ///< contact force components (world)
inline constexpr int kNx = 2 * kNq + kNf;       ///< coupled state [q, qd, F]
inline constexpr int kNu = kNq;                 ///< control: joint torques

/// Offsets of q, qd and F in the state x (Eigen::Index, as Eigen's block functions take).
inline constexpr Eigen::Index kStateQ = 0;
inline constexpr Eigen::Index kStateQd = kNq;
inline constexpr Eigen::Index kStateF = Eigen::Index{2} * kNq;

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Vec6 = Eigen::Matrix<double, 6, 1>;
using Mat6 = Eigen::Matrix<double, 6, 6>;
using VecQ = Eigen::Matrix<double, kNq, 1>;
using MatQ = Eigen::Matrix<double, kNq, kNq>;
using Jac3 = Eigen::Matrix<double, 3, kNq>;
using Jac6 = Eigen::Matrix<double, 6, kNq>;
using MatQ3 = Eigen::Matrix<double, kNq, 3>;
using VecX = Eigen::Matrix<double, kNx, 1>;
using VecU = Eigen::Matrix<double, kNu, 1>;
using MatXX = Eigen::Matrix<double, kNx, kNx>;
using MatXU = Eigen::Matrix<double, kNx, kNu>;

inline Vec3 toEigen(config::Vec3 v) { return {v.x, v.y, v.z}; }

/// Result of a model evaluation at the API edge (not an error code: outputs stay defined).
enum class ModelStatus : std::uint8_t {
  kOk,
  kNonFinite,            ///< an input was NaN/inf; outputs were not computed (left unchanged)
  kNotPositiveDefinite,  ///< the mass matrix failed its Cholesky factorisation
  kNotConverged          ///< the implicit contact solve of a step hit its iteration cap
};

}  // namespace planner::model
