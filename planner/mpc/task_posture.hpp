#pragma once
// Postures of the task: where the arm must be to put the tool's contact point at a target with
// the tool axis against the surface normal (damped least squares from a seed, config::ik), and
// the pressed start of a task (the tip indented by the Hertz depth of the desired force at the
// path's first point) with the torques that hold it there. Set-up code for the firmware and the
// planner's first solve: runs in microseconds, but iterates up to config::ik::kIterations.

#include <optional>

#include "planner/model/coupled_dynamics.hpp"
#include "planner/model/types.hpp"

namespace planner::mpc {

/// The posture putting the contact point at `target` [m] with the tool axis along -normal, or
/// nullopt when the iteration does not reach config::ik::kTolerance (out of reach, singular).
[[nodiscard]] std::optional<model::VecQ> solvePosture(const model::RobotModel& robot,
                                                      const model::Vec3& target,
                                                      const model::Vec3& normal,
                                                      const model::VecQ& seed) noexcept;

/// The pressed start of a task at `surface_point` with normal force `force` [N].
struct PressedStart {
  model::VecQ q = model::VecQ::Zero();     ///< [rad]
  model::VecU hold = model::VecU::Zero();  ///< [N m] G(q) - Jp^T (F n): holds it pressed
  model::VecX x = model::VecX::Zero();     ///< [q, 0, F n]
};

[[nodiscard]] std::optional<PressedStart> pressedStart(const model::CoupledModel& model,
                                                       const model::Vec3& surface_point,
                                                       double force,
                                                       const model::VecQ& seed) noexcept;

/// The pressed start where the arm is: the measured state `x` = [q, qd, F] (settled on the
/// surface), with the torques G(q) - Jp^T (force n) that hold the desired normal force `force`
/// [N] there. nullopt for a non-finite state or a negative force. No heap.
[[nodiscard]] std::optional<PressedStart> pressedStartAt(const model::CoupledModel& model,
                                                         const model::VecX& x,
                                                         double force) noexcept;

}  // namespace planner::mpc
