#pragma once
// Plain literal types for the configuration header: no Eigen here, so that every value can be
// a constexpr and checked by static_assert (checks.hpp).

#include <array>
#include <cstddef>

namespace config {

struct Vec3 {
  double x, y, z;
};

/// Unit quaternion (w, x, y, z); values in the tables may be unnormalised, the model normalises.
struct Quat {
  double w, x, y, z;
};

/// One moving link of a serial chain with a revolute joint about the link's local z axis.
struct LinkSpec {
  Vec3 pos;             ///< [m] link frame origin in the parent frame
  Quat quat;            ///< link frame orientation in the parent frame
  double mass;          ///< [kg]
  Vec3 com;             ///< [m] centre of mass in the link frame
  Vec3 inertia_diag;    ///< [kg m^2] principal inertia about the com
  Quat inertia_quat;    ///< principal axes relative to the link frame
  double q_min, q_max;  ///< [rad] joint position limits
  double qd_max;        ///< [rad/s] joint speed limit (symmetric)
  double tau_max;       ///< [N m] joint torque limit (symmetric)
  double viscous;       ///< [N m s/rad] joint viscous friction used by the model (0 = off)
};

/// A rigid sphere-tipped tool bolted to the flange of the last link.
struct ToolSpec {
  Vec3 flange_pos;    ///< [m] flange origin in the last link frame (flange axes = link axes)
  double mass;        ///< [kg]
  Vec3 com;           ///< [m] tool centre of mass in the flange frame
  Vec3 inertia_diag;  ///< [kg m^2] about the com, flange axes
  Vec3 tip_center;    ///< [m] centre of the tip sphere in the flange frame
  double tip_radius;  ///< [m]
};

constexpr double kPi = 3.14159265358979323846;
constexpr double deg(double d) { return d * kPi / 180.0; }

}  // namespace config
