#pragma once
// The closed-loop tests' cell: kuka_sim and the firmware wired to each other on loopback, as the
// demo wires its two processes, set for a shared CI machine (no real-time threads or policy,
// the planner inline). Each test sets its scenario on top and runs its own loop.

#include <cstdint>

#include "firmware/app/firmware.hpp"
#include "tools/kuka_sim/simulator.hpp"

namespace test_support {

inline constexpr rt::Ipv4Endpoint kLoopback = *rt::parseIpv4("127.0.0.1", 0);

/// The simulator with the shipped model, its robot and sensor on loopback; lockstep_timeout_ns
/// [ns] the wall time either side of the lockstep waits for the other.
inline kuka_sim::SimulatorOptions loopbackSimulator(std::int64_t lockstep_timeout_ns) {
  kuka_sim::SimulatorOptions so;
  so.model_path = SOFTMPC_KUKA_SIM_MODEL;
  so.link.robot = kLoopback;
  so.link.sensor = kLoopback;
  so.lockstep_timeout_ns = lockstep_timeout_ns;
  return so;
}

/// The firmware talking FRI and RDT to `sim` on loopback, its planner inline, without the
/// real-time threads and policy; receive_timeout_ns [ns] how long it waits for the robot.
inline firmware::app::FirmwareOptions loopbackFirmware(const kuka_sim::Simulator& sim,
                                                       std::int64_t receive_timeout_ns) {
  firmware::app::FirmwareOptions fw;
  fw.fri.local = kLoopback;
  fw.fri.robot = sim.robotEndpoint();
  fw.rdt.local = kLoopback;
  fw.rdt.sensor = sim.sensorEndpoint();
  fw.fri.receive_timeout_ns = receive_timeout_ns;
  fw.planner = firmware::app::PlannerMode::kInline;
  fw.rt_policy = rt::RtPolicy::kIgnore;
  fw.realtime_threads = false;  // a shared CI machine
  return fw;
}

}  // namespace test_support
