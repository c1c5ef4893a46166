#pragma once
// Plain literal types for the configuration header: no Eigen here, so that every value can be
// a constexpr and checked by static_assert.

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

constexpr double norm2(Vec3 v) { return v.x * v.x + v.y * v.y + v.z * v.z; }
constexpr double norm2(Quat q) { return q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z; }

/// Triangle inequality of a physical inertia: each principal moment <= sum of the other two.
constexpr bool physicalInertia(Vec3 i) {
  return i.x > 0 && i.y > 0 && i.z > 0 && i.x <= i.y + i.z && i.y <= i.x + i.z && i.z <= i.x + i.y;
}

template <std::size_t N>
constexpr bool validChain(const std::array<LinkSpec, N>& links) {
  for (const LinkSpec& l : links) {
    if (!(l.mass > 0) || !physicalInertia(l.inertia_diag)) return false;
    if (!(norm2(l.quat) > 0) || !(norm2(l.inertia_quat) > 0)) return false;
    if (!(l.q_min < l.q_max) || !(l.qd_max > 0) || !(l.tau_max > 0) || l.viscous < 0) return false;
  }
  return true;
}

}  // namespace config
