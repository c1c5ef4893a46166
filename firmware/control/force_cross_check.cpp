#include "firmware/control/force_cross_check.hpp"

#include <Eigen/Cholesky>
#include <cmath>
#include <cstddef>
#include <limits>

#include "firmware/control/estimator.hpp"
#include "firmware/control/plan.hpp"

namespace firmware::control {

ForceCrossCheck::ForceCrossCheck(const VecQ& tau_max) noexcept
    : ForceCrossCheck(config::control::kForceCutoff, config::control::kMaxGap,
                      config::link::kExternalTorqueSign, tau_max) {}

ForceCrossCheck::ForceCrossCheck(double cutoff_hz, double max_gap_s, double sign,
                                 const VecQ& tau_max) noexcept
    : sign_(sign), tau_max_(tau_max), force_(cutoff_hz, secondsToNs(max_gap_s), Vec3::Zero()) {}

bool ForceCrossCheck::update(std::int64_t t_ns, const Jac3& Jp, const VecQ& tau_ext) noexcept {
  // Written so that NaN fails it.
  if (!Jp.allFinite() || !(tau_ext.cwiseAbs().array() <= tau_max_.array()).all()) {
    ++refused_;
    return false;
  }
  const Eigen::LDLT<planner::model::Mat3> ldlt(Jp * Jp.transpose());
  // Singular to working precision (LDLT would return a zero there, not fail).
  const Vec3 pivots = ldlt.vectorD();
  const bool regular =
      pivots.minCoeff() > std::numeric_limits<double>::epsilon() * pivots.maxCoeff();
  const Vec3 f = sign_ * ldlt.solve(Jp * tau_ext);
  if (ldlt.info() != Eigen::Success || !regular || !f.allFinite()) {
    ++refused_;
    return false;
  }
  (void)force_.update(t_ns, f);
  return true;
}

}  // namespace firmware::control
