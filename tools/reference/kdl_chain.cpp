#include "tools/reference/kdl_chain.hpp"

#include <cmath>
#include <string>

#include "config/config.hpp"

namespace reference {
namespace {

KDL::Vector vec(config::Vec3 v) { return KDL::Vector(v.x, v.y, v.z); }

KDL::Rotation rot(config::Quat q) {
  const double n = std::sqrt(config::norm2(q));
  return KDL::Rotation::Quaternion(q.x / n, q.y / n, q.z / n, q.w / n);
}

/// Rotational inertia sum_k d_k a_k a_k^T, a_k the principal axes (columns of `axes`).
KDL::RotationalInertia rotatedInertia(config::Vec3 d, const KDL::Rotation& axes) {
  const double dk[3] = {d.x, d.y, d.z};
  double m[3][3] = {};
  for (int k = 0; k < 3; ++k) {
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) m[i][j] += dk[k] * axes(i, k) * axes(j, k);
    }
  }
  return KDL::RotationalInertia(m[0][0], m[1][1], m[2][2], m[0][1], m[0][2], m[1][2]);
}

}  // namespace

KDL::Chain makeKdlChain() {
  KDL::Chain chain;
  int i = 1;
  for (const config::LinkSpec& l : config::robot::kLinks) {
    const std::string n = std::to_string(i);
    chain.addSegment(KDL::Segment("mount" + n, KDL::Joint("fixed_mount" + n, KDL::Joint::Fixed),
                                  KDL::Frame(rot(l.quat), vec(l.pos))));
    const KDL::RigidBodyInertia inertia(l.mass, vec(l.com),
                                        rotatedInertia(l.inertia_diag, rot(l.inertia_quat)));
    chain.addSegment(KDL::Segment("link" + n, KDL::Joint("joint" + n, KDL::Joint::RotZ),
                                  KDL::Frame::Identity(), inertia));
    ++i;
  }
  const config::ToolSpec& t = config::robot::kTool;
  chain.addSegment(KDL::Segment(
      "tool", KDL::Joint("fixed_tool", KDL::Joint::Fixed), KDL::Frame(vec(t.flange_pos)),
      KDL::RigidBodyInertia(
          t.mass, vec(t.com),
          KDL::RotationalInertia(t.inertia_diag.x, t.inertia_diag.y, t.inertia_diag.z, 0, 0, 0))));
  chain.addSegment(KDL::Segment("tip", KDL::Joint("fixed_tip", KDL::Joint::Fixed),
                                KDL::Frame(vec(t.tip_center))));
  return chain;
}

KDL::Vector kdlGravity() { return vec(config::robot::kGravity); }

}  // namespace reference
