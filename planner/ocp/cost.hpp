#pragma once
// The tracking cost of the paper's Formulation 1 at one knot, with its exact gradient and a
// Gauss-Newton Hessian (exact for the quadratic terms; 2 J^T W J for the pose residuals, which
// is the exact Hessian where the pose is tracked):
//   l(x, u) = Q_F (F_n - F_d)^2 + W_p |p_c(q) - p_d|^2 + W_o |z_tool(q) + n|^2
//           + w_v |qd|^2 + (u - u_nom)^T R (u - u_nom)
// with F_n = n.F, p_c the contact point, z_tool the tool axis (normal to the surface when
// z_tool = -n) and u_nom a nominal torque per knot (the gravity torque: torque effort is
// counted about holding the arm, not about zero). The terminal cost drops the torque term and
// scales the others by the terminal factor.

#include "planner/model/coupled_dynamics.hpp"

namespace planner::ocp {

using model::MatXU;
using model::MatXX;
using model::Vec3;
using model::VecQ;
using model::VecU;
using model::VecX;
using MatUU = Eigen::Matrix<double, model::kNu, model::kNu>;

struct CostWeights {
  double force;        ///< [1/N^2]
  double position;     ///< [1/m^2]
  double orientation;  ///< [-]
  double velocity;     ///< [s^2/rad^2]
  VecU torque;         ///< [1/(N m)^2] diagonal of R
  double terminal_scale;

  static CostWeights fromConfig() noexcept;
};

/// What one knot tracks.
struct KnotTarget {
  Vec3 p_d;    ///< [m] desired contact point
  double F_d;  ///< [N] desired normal force
  VecU u_nom;  ///< [N m] nominal torque
};

/// Value, gradient and Gauss-Newton Hessian of a knot's cost.
struct CostDerivatives {
  double value = 0;
  VecX lx = VecX::Zero();
  VecU lu = VecU::Zero();
  MatXX lxx = MatXX::Zero();
  MatXU lxu = MatXU::Zero();  ///< zero for this cost; kept for the solver's interface
  MatUU luu = MatUU::Zero();
};

enum class CostStatus : std::uint8_t { kOk, kNonFinite };

/// What an evaluation may skip: the derivatives (then only out.value is written), and the
/// forward kinematics of q when data.robot already holds them (after a model::step or
/// model::stepLinearization at the same x).
struct CostOptions {
  bool derivatives = true;
  bool kinematics_ready = false;
};

/// Stage cost at (x, u). Uses data.robot as scratch (kinematics of q).
[[nodiscard]] CostStatus stageCost(const model::CoupledModel& model, model::CoupledData& data,
                                   const CostWeights& w, const VecX& x, const VecU& u,
                                   const KnotTarget& target, CostDerivatives& out,
                                   CostOptions options = {}) noexcept;

/// Terminal cost at x (no control term), weights scaled by w.terminal_scale.
[[nodiscard]] CostStatus terminalCost(const model::CoupledModel& model, model::CoupledData& data,
                                      const CostWeights& w, const VecX& x, const KnotTarget& target,
                                      CostDerivatives& out, CostOptions options = {}) noexcept;

}  // namespace planner::ocp
