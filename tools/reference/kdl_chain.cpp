#include "tools/reference/kdl_chain.hpp"

#include <array>
#include <cmath>
#include <cstddef>
#include <string>

#include "config/robot.hpp"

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
  const auto& links = config::robot::kLinks;
  const config::ToolSpec& t = config::robot::kTool;
  constexpr std::size_t kLinkCount = links.size();

  // placement[k]: link k's frame in link k-1's (k = 0: in the base); placement[kLinkCount]: the tip
  // sphere centre in link kLinkCount (flange axes = link kLinkCount axes).
  std::array<KDL::Frame, kLinkCount + 1> placement;
  for (std::size_t k = 0; k < kLinkCount; ++k) {
    placement[k] = KDL::Frame(rot(links[k].quat), vec(links[k].pos));
  }
  placement[kLinkCount] = KDL::Frame(vec(t.flange_pos) + vec(t.tip_center));

  KDL::Chain chain;
  chain.addSegment(KDL::Segment("base", KDL::Joint("base_fixed", KDL::Joint::Fixed), placement[0]));
  for (std::size_t k = 0; k < kLinkCount; ++k) {
    const config::LinkSpec& l = links[k];
    // In link k's frame (the segment's root after the joint rotation).
    KDL::RigidBodyInertia inertia(l.mass, vec(l.com),
                                  rotatedInertia(l.inertia_diag, rot(l.inertia_quat)));
    if (k + 1 == kLinkCount) {
      // The tool is rigidly attached to the last link, at the flange (link axes).
      inertia = inertia +
                KDL::Frame(vec(t.flange_pos)) *
                    KDL::RigidBodyInertia(t.mass, vec(t.com),
                                          KDL::RotationalInertia(t.inertia_diag.x, t.inertia_diag.y,
                                                                 t.inertia_diag.z, 0, 0, 0));
    }
    // Ia = T_a_b * Ib: into the tip frame, T_tip_link = placement[k + 1]^-1.
    const std::string i = std::to_string(k + 1);
    // The rotor inertia as KDL's joint inertia (added to H's diagonal and to the RNE torque).
    const KDL::Joint joint("joint" + i, KDL::Joint::RotZ, 1.0, 0.0,
                           config::robot::kRotorInertia[static_cast<std::size_t>(k)]);
    chain.addSegment(
        KDL::Segment("link" + i, joint, placement[k + 1], placement[k + 1].Inverse() * inertia));
  }
  return chain;
}

KDL::Vector kdlGravity() { return vec(config::robot::kGravity); }

}  // namespace reference
