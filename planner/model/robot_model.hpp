#pragma once
// The arm: constant parameters (RobotModel) and the scratch workspace of every algorithm
// (RobotData), in the Model/Data split of Pinocchio. A serial 7-DoF chain of revolute joints
// about each link's local z axis; the tool is lumped into the last link.
//
// Frames: world = robot base, z up. Spatial vectors inside the algorithms are Featherstone's
// Plücker coordinates in the world frame at the world origin: motion [w; v], force [n; f].
// Public Jacobians are geometric, rows [linear; angular], as KDL's.

#include <array>

#include <Eigen/Cholesky>

#include "config/robot.hpp"
#include "planner/model/spatial.hpp"
#include "planner/model/types.hpp"

namespace planner::model {

/// Rigid-body inertia in a body frame: mass [kg], com [m], rotational inertia about the com
/// [kg m^2].
struct BodyInertia {
  double mass = 0;
  Vec3 com = Vec3::Zero();
  Mat3 inertia_com = Mat3::Zero();
};

struct RobotModel {
  std::array<Mat3, kNq> R_parent;     ///< link i orientation in link i-1 (i = 0: the base)
  std::array<Vec3, kNq> p_parent;     ///< [m] link i origin in link i-1
  std::array<BodyInertia, kNq> body;  ///< link inertias; the last includes the tool
  Vec3 gravity;                       ///< [m/s^2] world
  VecQ q_min, q_max;                  ///< [rad]
  VecQ qd_max;                        ///< [rad/s]
  VecQ tau_max;                       ///< [N m]
  VecQ viscous;                       ///< [N m s/rad] joint viscous friction (0 = off)
  VecQ armature = VecQ::Zero();       ///< [kg m^2] rotor inertia on M's diagonal (0 = off)
  Vec3 tip_center;                    ///< [m] tip sphere centre in the last link frame
  double tip_radius = 0;              ///< [m]
  /// [m] world offset from the tip centre to the contact point, -R n for a surface with
  /// normal n. The contact point p_c = tip centre + contact_offset.
  Vec3 contact_offset;

  /// The configured iiwa 14 with its tool, contact point below the tip for surface normal n.
  static RobotModel fromConfig(const Vec3& surface_normal);
  static RobotModel fromConfig();  ///< with config::contact::kNormal
};

/// Workspace of all robot algorithms; built once from a model, never resized.
struct RobotData {
  explicit RobotData(const RobotModel& model);

  // Forward kinematics (world): link frames, joint screws, tip and contact point.
  std::array<Mat3, kNq> R;  ///< link orientations
  std::array<Vec3, kNq> p;  ///< [m] link origins
  Jac6 S;                   ///< joint screws (unit twists) [w; v] at the world origin
  Vec3 tip_pos;             ///< [m] tip sphere centre
  Vec3 contact_pos;         ///< [m] contact point p_c

  // Velocity/acceleration passes (world, Plücker at the origin), per link.
  Jac6 V;     ///< link twists
  Jac6 A;     ///< link spatial accelerations (gravity included as a base acceleration -g)
  Jac6 Sdot;  ///< d/dt of the joint screws, V_i x S_i
  Jac6 f;     ///< net spatial force of each body, I a + v x* I v

  // World inertias per body and composites of the subtrees i..n (10-parameter form).
  std::array<spatial::Inertia, kNq> I_w;
  std::array<spatial::Inertia, kNq> I_c;

  // Results.
  VecQ tau;              ///< inverse dynamics
  VecQ g;                ///< gravity torque
  VecQ cqd;              ///< Coriolis/centrifugal torque C(q, qd) qd
  MatQ M;                ///< joint-space mass matrix
  VecQ qdd;              ///< forward dynamics
  Jac6 J;                ///< geometric Jacobian of the contact point, rows [linear; angular]
  Vec6 Jdot_qd;          ///< Jdot qd of the contact point, [linear; angular]
  Eigen::LLT<MatQ> llt;  ///< Cholesky of M (fixed size, in place)

  // Derivatives of forward dynamics (forwardDynamicsDerivatives).
  MatQ dtau_dq, dtau_dqd;  ///< of the inverse dynamics at (q, qd, qdd) with the contact force
  MatQ dqdd_dq, dqdd_dqd, dqdd_dtau;
  MatQ3 dqdd_dF;
  // Composite Coriolis-derivative matrices per link, by their non-zero blocks
  // (dynamics_derivatives.cpp): [[Bc11, 0], [-2 [Bc_momentum x], 0]].
  std::array<Mat3, kNq> Bc11;
  std::array<Vec3, kNq> Bc_momentum;
};

}  // namespace planner::model
