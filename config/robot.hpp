#pragma once
// robot: the KUKA LBR iiwa 14 R820 and its tool (config::robot), in SI units: lengths [m],
// masses [kg], inertias [kg m^2], joint limits [rad], [rad/s], [N m]. Kinematics and inertias
// from the public Drake iiwa14 model, limits from KUKA's technical data; the sources of each
// value are in config/iiwa14/PARAMETERS.md. Invalid values fail to compile (static_assert).

#include <array>

#include "config/checks.hpp"
#include "config/types.hpp"

namespace config::robot {

inline constexpr int kNq = 7;

/// [m/s^2] gravity in the base frame (z up).
inline constexpr Vec3 kGravity{0.0, 0.0, -9.81};

// clang-format off
inline constexpr std::array<LinkSpec, kNq> kLinks{{
  // pos                    quat              mass  com                       inertia diag             inertia quat    q_min       q_max       qd_max      tau_max viscous
  {{0, 0, 0.1575},       {1, 0, 0, 0}, 5.76, {0, -0.03, 0.12},        {0.0333, 0.033, 0.0123},  {1, 0, 0, 0}, deg(-170), deg(170), deg(85),  320.0, 0.0},
  {{0, 0, 0.2025},       {0, 0, 1, 1}, 6.35, {0.0003, 0.059, 0.042},  {0.0305, 0.0304, 0.011},  {0, 0, 1, 1}, deg(-120), deg(120), deg(85),  320.0, 0.0},
  {{0, 0.2045, 0},       {0, 0, 1, 1}, 3.5,  {0, 0.03, 0.13},         {0.025, 0.0238, 0.0076},  {1, 0, 0, 0}, deg(-170), deg(170), deg(100), 176.0, 0.0},
  {{0, 0, 0.2155},       {1, 1, 0, 0}, 3.5,  {0, 0.067, 0.034},       {0.017, 0.0164, 0.006},   {1, 1, 0, 0}, deg(-120), deg(120), deg(75),  176.0, 0.0},
  {{0, 0.1845, 0},       {0, 0, 1, 1}, 3.5,  {0.0001, 0.021, 0.076},  {0.01, 0.0087, 0.00449},  {1, 0, 0, 0}, deg(-170), deg(170), deg(130), 110.0, 0.0},
  {{0, 0, 0.2155},       {1, 1, 0, 0}, 1.8,  {0, 0.0006, 0.0004},     {0.0049, 0.0047, 0.0036}, {1, 1, 0, 0}, deg(-120), deg(120), deg(135), 40.0,  0.0},
  {{0, 0.081, 0},        {0, 0, 1, 1}, 1.2,  {0, 0, 0.02},            {0.001, 0.001, 0.001},    {1, 0, 0, 0}, deg(-175), deg(175), deg(135), 40.0,  0.0},
}};
// clang-format on

/// Sphere-tipped probe on the flange (the paper's tool; the simulator's MJCF uses the same).
inline constexpr ToolSpec kTool{
    .flange_pos = {0, 0, 0.045},
    .mass = 0.2,
    .com = {0, 0, 0.05},
    .inertia_diag = {2e-4, 2e-4, 5e-5},
    .tip_center = {0, 0, 0.1},
    .tip_radius = 0.015,
};

/// [kg m^2] rotor inertia of each joint's motor through its gear (MuJoCo's armature), which
/// the arm's links do not carry: no public source gives the iiwa's (config/iiwa14/PARAMETERS.md);
/// kuka_sim's MJCF assumes 0.05 per joint, and left out of the planner's model it makes the
/// wrist 10-50 times heavier than planned (the closed loop then oscillates within seconds).
/// Identify it on the robot; the firmware must stay stable for a value somewhat off.
inline constexpr std::array<double, kNq> kRotorInertia{0.05, 0.05, 0.05, 0.05, 0.05, 0.05, 0.05};

static_assert(kNq == 7, "the iiwa has seven joints; the model is sized from kNq");
static_assert(validChain(kLinks), "robot: masses, inertias and limits must be physical/ordered");
static_assert(validTool(kTool), "robot: tool mass/inertia physical and tip radius positive");
static_assert(norm2(kGravity) > 0, "robot: gravity vector");

}  // namespace config::robot
