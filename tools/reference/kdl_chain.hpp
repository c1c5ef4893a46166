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
// Compact layout, as a KDL user would write it (8 segments, 7 joints): segment 0 is fixed with
// tip = link 1's placement in the base; segment i (1..7) is Joint(RotZ) followed by the NEXT
// placement (link i+1 in link i; for i = 7 the tip sphere centre in link 7 = flange_pos +
// tip_center, link 7 axes). Its inertia (link i, plus the tool for i = 7) is expressed in that
// tip frame. Hence link i's frame is the tip of segment i-1 times RotZ(q_i), not a segment tip,
// and the chain's end (last segment's tip) is the tip sphere centre.

#include <Eigen/Core>
#include <kdl/chain.hpp>
#include <kdl/frames.hpp>
#include <kdl/jacobian.hpp>
#include <kdl/jntarray.hpp>
#include <kdl/jntspaceinertiamatrix.hpp>

#include "config/robot.hpp"

namespace reference {

/// The configured arm with its tool: 7 revolute joints, end frame at the tip sphere centre
/// (axes of the flange = link 7).
KDL::Chain makeKdlChain();

/// [m/s^2] config::robot::kGravity as a KDL vector.
KDL::Vector kdlGravity();

// Conversions. KDL's JntArray, Jacobian and JntSpaceInertiaMatrix hold dynamic Eigen members
// that the KDL library allocated with its own Eigen settings (16-byte alignment, plain malloc).
// Project code is built with -march=native (AVX: 32-byte alignment assumed, Eigen's own aligned
// malloc), so it must never touch those `.data` members directly (aligned loads fault, frees
// corrupt the heap): the helpers below copy element by element through KDL's out-of-line
// operator(). For the same reason, never destroy a KDL object with an inline destructor and
// Eigen members (ChainFdSolver_RNE) in project code.

inline constexpr int kDof = config::robot::kNq;
using JointVector = Eigen::Matrix<double, kDof, 1>;
using JointMatrix = Eigen::Matrix<double, kDof, kDof>;
using Jacobian6 = Eigen::Matrix<double, 6, kDof>;  ///< rows [linear; angular]

template <class Derived>
KDL::JntArray toJntArray(const Eigen::MatrixBase<Derived>& v) {
  KDL::JntArray a(static_cast<unsigned int>(v.size()));
  for (unsigned int i = 0; i < a.rows(); ++i) a(i) = v(i);
  return a;
}

inline JointVector toEigen(const KDL::JntArray& a) {
  JointVector v;
  for (unsigned int i = 0; i < kDof; ++i) v(i) = a(i);
  return v;
}

inline JointMatrix toEigen(const KDL::JntSpaceInertiaMatrix& m) {
  JointMatrix e;
  for (unsigned int i = 0; i < kDof; ++i) {
    for (unsigned int j = 0; j < kDof; ++j) e(i, j) = m(i, j);
  }
  return e;
}

/// Jacobian rows [linear; angular].
inline Jacobian6 toEigen(const KDL::Jacobian& jac) {
  Jacobian6 e;
  for (unsigned int i = 0; i < 6; ++i) {
    for (unsigned int j = 0; j < kDof; ++j) e(i, j) = jac(i, j);
  }
  return e;
}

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

inline KDL::Vector toKdl(const Eigen::Vector3d& v) { return KDL::Vector(v.x(), v.y(), v.z()); }

}  // namespace reference
