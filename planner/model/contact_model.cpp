#include "planner/model/contact_model.hpp"

#include <cmath>

#include "config/contact.hpp"
#include "planner/model/hertz.hpp"

namespace planner::model {

namespace {

/// Coulomb magnitude of the smoothed law, M(F_n) = mu s (1 + c d(s) / R) with
/// c = 3 (2 nu - 1) / 10, and its first two derivatives with respect to F_n.
struct Magnitude {
  double M, dM, d2M;  ///< [N], [-], [1/N]
};

Magnitude frictionMagnitude(const ContactModel& m, double F_n) noexcept {
  const Smoothed s = smoothPositive(F_n, m.eps_F);
  const double c = 0.3 * (2.0 * m.nu - 1.0);
  // d = C s^(2/3), so s dd/ds = 2/3 d: dM/ds = mu (1 + 5/3 c d/R), d2M/ds2 = 10/9 mu c d/(R s).
  const double d_over_R = hertz::indentation(s.value, m.E_star, m.R) / m.R;
  const double dM_ds = m.mu * (1.0 + 5.0 / 3.0 * c * d_over_R);
  // d/s ~ s^(-1/3) is unbounded as s -> 0 but multiplies s'^2 ~ s^2: the product vanishes.
  const double d2M_ds2 = s.value > 0.0 ? 10.0 / 9.0 * m.mu * c * d_over_R / s.value : 0.0;
  return {m.mu * s.value * (1.0 + c * d_over_R), dM_ds * s.d1,
          d2M_ds2 * s.d1 * s.d1 + dM_ds * s.d2};
}

/// Tangent projector I - n n^T.
Mat3 tangentProjector(const Vec3& n) noexcept { return Mat3::Identity() - n * n.transpose(); }

}  // namespace

ContactModel ContactModel::fromConfig() noexcept {
  namespace cc = config::contact;
  return ContactModel{
      .E_star = hertz::effectiveModulus(cc::kYoungModulus, cc::kPoisson),
      .R = config::robot::kTool.tip_radius,
      .nu = cc::kPoisson,
      .mu = cc::kFriction,
      .k_d = cc::kDamping,
      .eps_v = cc::kVelocityEps,
      .eps_F = cc::kForceEps,
      .n = toEigen(cc::kNormal).normalized(),
      .p_s = toEigen(cc::kPoint),
  };
}

Smoothed smoothPositive(double F, double eps) noexcept {
  // Softplus s = eps ln(1 + e^(F/eps)), written so that neither branch overflows.
  const double x = F / eps;
  const double e = std::exp(-std::abs(x));
  const double value = (x > 0.0 ? F : 0.0) + eps * std::log1p(e);
  const double sigma = x > 0.0 ? 1.0 / (1.0 + e) : e / (1.0 + e);
  return {value, sigma, sigma * (1.0 - sigma) / eps};
}

Vec3 frictionForceExact(const ContactModel& m, double F_n, const Vec3& v_t) noexcept {
  // Projected so that the full relative velocity may be passed; identity for a tangent v_t.
  const Vec3 vt = v_t - m.n.dot(v_t) * m.n;
  const double speed = vt.norm();
  // No Coulomb part without pressure (written so that NaN propagates).
  const double F_pos = F_n < 0.0 ? 0.0 : F_n;
  const double a = hertz::contactRadius(hertz::indentation(F_pos, m.E_star, m.R), m.R);
  const double coulomb = m.mu * F_pos * hertz::frictionFactor(a, m.R, m.nu);
  const Vec3 dir = speed > 0.0 ? Vec3(vt / speed) : Vec3::Zero();
  return -(coulomb * dir + m.k_d * vt);
}

Vec3 frictionForce(const ContactModel& m, double F_n, const Vec3& v_t) noexcept {
  return frictionLaw(m, F_n, v_t).Phi;
}

FrictionLaw frictionLaw(const ContactModel& m, double F_n, const Vec3& v) noexcept {
  const Mat3 P = tangentProjector(m.n);
  const Vec3 v_t = P * v;
  const double w = std::sqrt(v_t.squaredNorm() + m.eps_v * m.eps_v);
  const Vec3 u = v_t / w;
  const Magnitude M = frictionMagnitude(m, F_n);
  return {-(M.M * u + m.k_d * v_t), -M.dM * u, -(M.M / w * (P - u * u.transpose()) + m.k_d * P)};
}

Stiffness smoothedStiffness(const ContactModel& m, double F_n) noexcept {
  const Smoothed s = smoothPositive(F_n, m.eps_F);
  const double K = std::cbrt(6.0 * m.E_star * m.E_star * m.R * s.value);
  // K = C s^(1/3): dK/ds = K / (3 s); s' ~ s as s -> 0, so the product stays finite.
  return {K, s.value > 0.0 ? K / (3.0 * s.value) * s.d1 : 0.0};
}

void forceRate(const ContactModel& m, const Vec3& v, const Vec3& a, const Vec3& F,
               ForceRate& out) noexcept {
  const Vec3& n = m.n;
  const Mat3 P = tangentProjector(n);
  const double F_n = n.dot(F);
  const double v_n = n.dot(v);
  const Vec3 v_t = P * v;
  const Vec3 a_t = P * a;

  const Magnitude M = frictionMagnitude(m, F_n);
  const Stiffness K = smoothedStiffness(m, F_n);

  // Smoothed sliding direction u = v_t / w, w = sqrt(|v_t|^2 + eps_v^2); D = du/dv (on the
  // full v, hence P - u u^T), and H = d(D a_t)/dv, the turning of u contracted with a_t.
  const double w = std::sqrt(v_t.squaredNorm() + m.eps_v * m.eps_v);
  const Vec3 u = v_t / w;
  const Mat3 uuT = u * u.transpose();
  const Mat3 D = (P - uuT) / w;
  const Vec3 Da = D * a_t;
  const double u_a = u.dot(a_t);
  const Mat3 H = -(a_t * u.transpose() + u * a_t.transpose() + u_a * (P - 3.0 * uuT)) / (w * w);

  // Normal channel dF_n/dt = K_s(F_n) dd/dt with dd/dt = -n.v; the friction channel is
  // dPhi/dt = dPhi/dF_n dF_n/dt + dPhi/dv_t a_t, Phi = -(M(F_n) u + k_d v_t).
  const double Fn_dot = -K.K * v_n;
  const Vec3 g = n - M.dM * u;  // dFdot/dFn_dot
  out.Fdot = g * Fn_dot - M.M * Da - m.k_d * a_t;
  out.dFdot_da = -(M.M * D + m.k_d * P);
  out.dFdot_dv = -K.K * g * n.transpose() - (M.dM * Fn_dot) * D - M.M * H;
  const double dFndot_dFn = -K.dK_dFn * v_n;
  out.dFdot_dF = (g * dFndot_dFn - (M.d2M * Fn_dot) * u - M.dM * Da) * n.transpose();
}

CentripetalConstraint centripetalConstraint(const ContactModel& m, double m_eff, const Vec3& v,
                                            double kappa, const Vec3& F) noexcept {
  const Vec3 v_t = v - m.n.dot(v) * m.n;
  const double v2 = v_t.squaredNorm();
  return CentripetalConstraint{
      .g = m_eff * v2 * kappa - m.mu * m.n.dot(F),
      .dg_dmeff = v2 * kappa,
      .dg_dv = 2.0 * m_eff * kappa * v_t,
      .dg_dF = -m.mu * m.n,
      .dg_dkappa = m_eff * v2,
  };
}

}  // namespace planner::model
