#pragma once
// contact: the soft surface (config::contact), the Hertz contact of the rigid tip sphere on a
// soft half-space with friction, in SI units: [Pa], [N s/m], [m], [m/s], [N]. The planner's
// contact model and the firmware's surface follower use it; tools/sysid identifies it.

#include "config/checks.hpp"
#include "config/types.hpp"

namespace config::contact {

inline constexpr double kYoungModulus = 50e3;  ///< [Pa] E of the surface (silicone 30-100 kPa)
inline constexpr double kPoisson = 0.49;       ///< [-] nu of the surface, 0 <= nu < 0.5
inline constexpr double kFriction = 0.4512;    ///< [-] mu, sliding (paper's EcoFlex value)
inline constexpr double kDamping = 13.13;      ///< [N s/m] k_d, tangential viscous term

/// Surface as a plane: unit normal n (pointing out of the surface) through a point p_s.
inline constexpr Vec3 kNormal{0.0, 0.0, 1.0};
inline constexpr Vec3 kPoint{0.55, 0.0, 0.11};  ///< [m] top of the pad in the simulator model

/// Smoothing of the singular points of the law, so that exact derivatives exist:
/// |v_t| -> sqrt(|v_t|^2 + eps_v^2) in the sliding direction, and
/// F_n -> eps_F ln(1 + exp(F_n / eps_F)) (a softplus, smooth max(F_n, 0)) in K(F_n), d(F_n)
/// and the friction magnitude.
/// With these values the smoothed law is within 1 % of the exact one for F_n >= 0.5 N and
/// |v_t| >= 0.01 m/s (tested).
inline constexpr double kVelocityEps = 1e-3;  ///< [m/s]
inline constexpr double kForceEps = 0.05;     ///< [N]

static_assert(validContact(kYoungModulus, kPoisson, kFriction, kDamping, kNormal, kVelocityEps,
                           kForceEps),
              "contact: E > 0, 0 <= nu < 0.5, mu >= 0, k_d >= 0, |n| = 1, eps > 0");

}  // namespace config::contact
