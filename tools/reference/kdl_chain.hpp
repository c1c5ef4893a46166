#pragma once
// Independent reference model of the arm: an Orocos KDL chain built directly from the config
// constants (no planner code involved), used as an oracle by the tests and the benchmarks.
// KDL allocates; this code is never on a real-time path.
//
// KDL conventions (1.5.1, checked by one-link hand computations):
// - Segment::pose(q) = joint.pose(q) * f_tip: the joint moves first, then the fixed tip frame.
// - A Segment's RigidBodyInertia is expressed in the segment's tip frame, reference point at
//   the tip origin (com relative to it, rotational inertia about the com in tip axes).
// - ChainIdSolver_RNE / ChainFdSolver_RNE f_ext[i] is the wrench the environment applies ON
//   segment i, in segment i's tip frame at its origin: tau = ID(q, qd, qdd) - J_i^T f_ext[i].
// - Rotation::Quaternion takes (x, y, z, w).
//
// The chain interleaves fixed "mount" segments (parent -> link frame at `pos`, `quat`) with
// revolute segments (RotZ, identity tip, link inertia), so that every revolute segment's tip
// frame is exactly the link frame. After link 7: a fixed tool segment (tip = flange, tool
// inertia) and a fixed segment whose tip is the tip sphere centre (the chain's end).

#include <Eigen/Core>
#include <kdl/chain.hpp>
#include <kdl/frames.hpp>
#include <kdl/jacobian.hpp>
#include <kdl/jntarray.hpp>

namespace reference {

/// The configured arm with its tool: 7 revolute joints, end frame at the tip sphere centre
/// (axes of the flange = link 7).
KDL::Chain makeKdlChain();

/// [m/s^2] config::robot::kGravity as a KDL vector.
KDL::Vector kdlGravity();

template <class Derived>
KDL::JntArray toJntArray(const Eigen::MatrixBase<Derived>& v) {
  KDL::JntArray a(static_cast<unsigned int>(v.size()));
  a.data = v;
  return a;
}

inline Eigen::VectorXd toEigen(const KDL::JntArray& a) { return a.data; }

inline Eigen::Vector3d toEigen(const KDL::Vector& v) { return {v.x(), v.y(), v.z()}; }

inline Eigen::Matrix3d toEigen(const KDL::Rotation& r) {
  Eigen::Matrix3d m;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) m(i, j) = r(i, j);
  }
  return m;
}

/// Twist [vel; rot] as a 6-vector [linear; angular].
inline Eigen::Matrix<double, 6, 1> toEigen(const KDL::Twist& t) {
  Eigen::Matrix<double, 6, 1> v;
  v << t.vel.x(), t.vel.y(), t.vel.z(), t.rot.x(), t.rot.y(), t.rot.z();
  return v;
}

/// Jacobian rows [linear; angular].
inline Eigen::Matrix<double, 6, Eigen::Dynamic> toEigen(const KDL::Jacobian& j) { return j.data; }

inline KDL::Vector toKdl(const Eigen::Vector3d& v) { return KDL::Vector(v.x(), v.y(), v.z()); }

}  // namespace reference
