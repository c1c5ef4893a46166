#include "planner/model/hertz.hpp"

#include <cmath>
#include <numbers>

namespace planner::model::hertz {

// The guards are written as `x <= 0` so that a NaN input falls through and propagates.

double effectiveModulus(double E, double nu) noexcept { return E / (1.0 - nu * nu); }

double indentation(double F, double E_star, double R) noexcept {
  if (F <= 0.0) return 0.0;
  // std::cbrt, not pow(x, 1/3): the paper's integer exponent 1/3 == 0 made d constant.
  return std::cbrt(9.0 * F * F / (16.0 * E_star * E_star * R));
}

double normalForce(double d, double E_star, double R) noexcept {
  if (d <= 0.0) return 0.0;
  return 4.0 / 3.0 * E_star * std::sqrt(R) * d * std::sqrt(d);
}

double contactRadius(double d, double R) noexcept {
  if (d <= 0.0) return 0.0;
  return std::sqrt(R * d);
}

double stiffness(double F, double E_star, double R) noexcept {
  if (F <= 0.0) return 0.0;
  return std::cbrt(6.0 * E_star * E_star * R * F);
}

double meanPressure(double F, double a) noexcept {
  if (a <= 0.0) return 0.0;
  return F / (std::numbers::pi * a * a);
}

double frictionFactor(double a, double R, double nu) noexcept {
  return 1.0 + (2.0 * nu - 1.0) * 3.0 * a * a / (10.0 * R * R);
}

StressRatios surfaceStress(double rho, double nu) noexcept {
  const double x = rho * rho;
  if (x > 1.0) {
    // Outside the contact circle (Johnson eq. 3.41b): sigma_z = 0, sigma_r = -sigma_theta.
    const double s = 0.5 * (1.0 - 2.0 * nu) / x;
    return {0.0, s, -s};
  }
  const double w = std::sqrt(1.0 - x);
  // (1 - (1 - rho^2)^(3/2)) / rho^2 = (1 - w^3) / (1 - w^2) = (1 + w + w^2) / (1 + w): exact,
  // free of cancellation and of the 0/0 at the centre (limit 3/2).
  const double bracket = (1.0 + w + w * w) / (1.0 + w);
  const double b = 0.5 * (1.0 - 2.0 * nu) * bracket;
  return {-1.5 * w, b - 1.5 * w, -b - 3.0 * nu * w};
}

}  // namespace planner::model::hertz
