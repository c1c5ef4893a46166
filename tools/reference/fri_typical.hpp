#pragma once
// Typical FRI 1.x messages of a commanding torque-mode session (all monitor data, ipo data and
// times; a command with 7 positions and 7 torques): the fixtures shared by the link tests, the
// fuzz corpus generator and the link benchmarks.

#include "firmware/link/fri_messages.hpp"

namespace reference_fri {

using namespace firmware::link;

inline FriMonitoring typicalMonitoring() {
  FriMonitoring m;
  m.header = {123456, 123455};
  auto& ri = m.robot_info.emplace();
  ri.number_of_joints = static_cast<std::int32_t>(kFriJoints);
  ri.safety_state = SafetyState::kNormalOperation;
  for (std::size_t i = 0; i < kFriJoints; ++i) (void)ri.drive_state.push(DriveState::kActive);
  ri.operation_mode = OperationMode::kAutomaticMode;
  ri.control_mode = ControlMode::kJointImpedance;
  auto& md = m.monitor_data.emplace();
  const JointValues q{0.1, 0.5, -0.2, -1.4, 0.05, 1.2, 0.3};
  const JointValues tau{1.5, -40.2, 2.1, 18.7, -0.4, 1.9, 0.05};
  md.measured_joint_position = q;
  md.measured_torque = tau;
  md.commanded_joint_position = q;
  md.commanded_torque = tau;
  md.external_torque = JointValues{0.1, -0.2, 0.05, 0.3, -0.01, 0.02, 0.0};
  md.timestamp = FriTimeStamp{1700000000U, 123456789U};
  auto& ci = m.connection_info.emplace();
  ci.session_state = SessionState::kCommandingActive;
  ci.quality = ConnectionQuality::kExcellent;
  ci.send_period = 1;
  ci.receive_multiplier = 1;
  auto& ipo = m.ipo_data.emplace();
  ipo.joint_position = q;
  ipo.client_command_mode = ClientCommandMode::kTorque;
  ipo.overlay_type = OverlayType::kJoint;
  ipo.tracking_performance = 1.0;
  auto& e = m.end_of_message_data.emplace();
  e.message_length = 470;
  e.message_checksum.emplace().crc32 = -12345678;
  return m;
}

inline FriCommand typicalCommand() {
  FriCommand c;
  c.header = {42, 123456};
  auto& d = c.command_data.emplace();
  d.joint_position = JointValues{0.1, 0.5, -0.2, -1.4, 0.05, 1.2, 0.3};
  d.joint_torque = JointValues{0.5, -1.0, 0.25, 2.0, -0.1, 0.05, 0.0};
  auto& e = c.end_of_message_data.emplace();
  e.message_length = 143;
  e.message_checksum.emplace().crc32 = 0;
  return c;
}

}  // namespace reference_fri
