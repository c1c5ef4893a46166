// The configuration predicates accept the shipped values and reject each kind of invalid one.
// (tests/config/compile_fail.cmake shows that the real header then fails to compile.)

#include "config/checks.hpp"

#include <gtest/gtest.h>

#include "config/config.hpp"

namespace {

using config::LinkSpec;

constexpr LinkSpec kGoodLink{{0, 0, 0.1},  {1, 0, 0, 0}, 2.0, {0, 0, 0.05}, {0.01, 0.01, 0.005},
                             {1, 0, 0, 0}, -1.0,         1.0, 2.0,          50.0,
                             0.0};

template <class Mutate>
constexpr bool chainValidAfter(Mutate mutate) {
  std::array<LinkSpec, 1> links{kGoodLink};
  mutate(links[0]);
  return config::validChain(links);
}

TEST(ConfigChecks, AcceptTheShippedConfiguration) {
  static_assert(config::validChain(config::robot::kLinks));
  static_assert(config::validTool(config::robot::kTool));
  EXPECT_TRUE(chainValidAfter([](LinkSpec&) {}));
}

TEST(ConfigChecks, RejectNonPhysicalLinks) {
  static_assert(!chainValidAfter([](LinkSpec& l) { l.mass = 0; }));
  static_assert(!chainValidAfter([](LinkSpec& l) { l.inertia_diag = {0.01, 0.01, 0.03}; }));
  static_assert(!chainValidAfter([](LinkSpec& l) { l.inertia_diag = {-0.01, 0.01, 0.01}; }));
  static_assert(!chainValidAfter([](LinkSpec& l) { l.quat = {0, 0, 0, 0}; }));
  static_assert(!chainValidAfter([](LinkSpec& l) { l.q_min = 1.5; }));
  static_assert(!chainValidAfter([](LinkSpec& l) { l.qd_max = 0; }));
  static_assert(!chainValidAfter([](LinkSpec& l) { l.tau_max = -1; }));
  static_assert(!chainValidAfter([](LinkSpec& l) { l.viscous = -0.1; }));
  EXPECT_FALSE(chainValidAfter([](LinkSpec& l) { l.q_max = l.q_min; }));
}

TEST(ConfigChecks, RejectAToolWithoutATipOrWithANegativeMass) {
  config::ToolSpec t = config::robot::kTool;
  t.tip_radius = 0;
  EXPECT_FALSE(config::validTool(t));
  t = config::robot::kTool;
  t.mass = -0.1;
  EXPECT_FALSE(config::validTool(t));
}

TEST(ConfigChecks, RejectImpossibleSurfaces) {
  constexpr config::Vec3 z{0, 0, 1};
  static_assert(config::validContact(50e3, 0.49, 0.45, 13, z, 1e-3, 0.05));
  static_assert(config::validContact(50e3, 0.0, 0.0, 0, z, 1e-3, 0.05));
  static_assert(!config::validContact(0, 0.49, 0.45, 13, z, 1e-3, 0.05));     // E
  static_assert(!config::validContact(50e3, 0.5, 0.45, 13, z, 1e-3, 0.05));   // nu = 0.5
  static_assert(!config::validContact(50e3, -0.1, 0.45, 13, z, 1e-3, 0.05));  // nu < 0
  static_assert(!config::validContact(50e3, 0.49, -0.1, 13, z, 1e-3, 0.05));  // mu
  static_assert(!config::validContact(50e3, 0.49, 0.45, -1, z, 1e-3, 0.05));  // k_d
  static_assert(!config::validContact(50e3, 0.49, 0.45, 13, {0, 0, 2}, 1e-3, 0.05));
  static_assert(!config::validContact(50e3, 0.49, 0.45, 13, z, 0, 0.05));  // eps_v
  EXPECT_FALSE(config::validContact(50e3, 0.49, 0.45, 13, z, 1e-3, 0));    // eps_F
}

TEST(ConfigChecks, RejectAnEmptyHorizon) {
  EXPECT_TRUE(config::validHorizon(0.02, 50));
  EXPECT_FALSE(config::validHorizon(0.0, 50));
  EXPECT_FALSE(config::validHorizon(0.02, 0));
}

}  // namespace
