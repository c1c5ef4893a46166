#pragma once
// Spatial-vector algebra in Plücker coordinates at the world origin (Featherstone): motion
// m = [w; v], force f = [n; f]. Inertias in 10-parameter form about the world origin.

#include <Eigen/Geometry>

#include "planner/model/types.hpp"

namespace planner::model::spatial {

inline Mat3 skew(const Vec3& a) {
  Mat3 s;
  s << 0, -a.z(), a.y(), a.z(), 0, -a.x(), -a.y(), a.x(), 0;
  return s;
}

/// Motion cross motion, a x b.
inline Vec6 crossMotion(const Vec6& a, const Vec6& b) {
  Vec6 r;
  r.head<3>() = a.head<3>().cross(b.head<3>());
  r.tail<3>() = a.head<3>().cross(b.tail<3>()) + a.tail<3>().cross(b.head<3>());
  return r;
}

/// Motion cross force, a x* f.
inline Vec6 crossForce(const Vec6& a, const Vec6& f) {
  Vec6 r;
  r.head<3>() = a.head<3>().cross(f.head<3>()) + a.tail<3>().cross(f.tail<3>());
  r.tail<3>() = a.head<3>().cross(f.tail<3>());
  return r;
}

/// Spatial inertia about the world origin: mass m, first moment h = m c, rotational inertia
/// Io about the origin.
struct Inertia {
  double m = 0;
  Vec3 h = Vec3::Zero();
  Mat3 Io = Mat3::Zero();

  Vec6 apply(const Vec6& v) const {
    Vec6 r;
    r.head<3>() = Io * v.head<3>() + h.cross(v.tail<3>());
    r.tail<3>() = m * v.tail<3>() - h.cross(v.head<3>());
    return r;
  }
};

/// Wrench at the world origin of a force f applied at point p: [p x f; f].
inline Vec6 wrenchAt(const Vec3& p, const Vec3& f) {
  Vec6 w;
  w.head<3>() = p.cross(f);
  w.tail<3>() = f;
  return w;
}

/// Velocity of point p under twist m: v + w x p.
inline Vec3 pointVelocity(const Vec6& m, const Vec3& p) {
  return m.tail<3>() + m.head<3>().cross(p);
}

}  // namespace planner::model::spatial
