#include "firmware/control/low_pass.hpp"

#include <cmath>
#include <numbers>

namespace firmware::control {

double lowPassAlpha(double cutoff_hz, double dt) noexcept {
  return -std::expm1(-2.0 * std::numbers::pi * cutoff_hz * dt);
}

}  // namespace firmware::control
