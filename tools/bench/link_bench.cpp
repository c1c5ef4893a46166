// The link codecs of the control cycle (issue 5: each <= 2 us): encoding a torque command
// (7 positions + 7 torques), decoding a typical ~475 B monitoring message, decoding an RDT
// record into SI units. Per call: median, p99 and worst (per_call.hpp).

#include <benchmark/benchmark.h>

#include <array>
#include <cstddef>

#include "firmware/link/fri_codec.hpp"
#include "firmware/link/rdt_codec.hpp"
#include "tools/bench/per_call.hpp"

namespace bench {
void reportWorstCase(benchmark::internal::Benchmark* b);  // main.cpp: adds the "max" statistic
}

namespace {

using namespace firmware::link;

const JointValues kQ{0.1, 0.5, -0.2, -1.4, 0.05, 1.2, 0.3};
const JointValues kTau{1.5, -40.2, 2.1, 18.7, -0.4, 1.9, 0.05};

/// What the robot sends while commanding in torque mode: all monitor data, ipo data, times.
FriMonitoring typicalMonitoring() {
  FriMonitoring m;
  m.header = {123456, 123455};
  auto& ri = m.robot_info.emplace();
  ri.number_of_joints = static_cast<std::int32_t>(kFriJoints);
  ri.safety_state = SafetyState::kNormalOperation;
  for (std::size_t i = 0; i < kFriJoints; ++i) (void)ri.drive_state.push(DriveState::kActive);
  ri.operation_mode = OperationMode::kAutomaticMode;
  ri.control_mode = ControlMode::kJointImpedance;
  auto& md = m.monitor_data.emplace();
  md.measured_joint_position = kQ;
  md.measured_torque = kTau;
  md.commanded_joint_position = kQ;
  md.commanded_torque = kTau;
  md.external_torque = JointValues{0.1, -0.2, 0.05, 0.3, -0.01, 0.02, 0.0};
  md.timestamp = FriTimeStamp{1700000000U, 123456789U};
  auto& ci = m.connection_info.emplace();
  ci.session_state = SessionState::kCommandingActive;
  ci.quality = ConnectionQuality::kExcellent;
  ci.send_period = 1;
  ci.receive_multiplier = 1;
  auto& ipo = m.ipo_data.emplace();
  ipo.joint_position = kQ;
  ipo.client_command_mode = ClientCommandMode::kTorque;
  ipo.overlay_type = OverlayType::kJoint;
  ipo.tracking_performance = 1.0;
  m.end_of_message_data.emplace().message_checksum.emplace().crc32 = 0;
  return m;
}

void friEncodeCommand(benchmark::State& state) {
  FriCommand command;
  command.header = {42, 123456};
  auto& d = command.command_data.emplace();
  d.joint_position = kQ;
  d.joint_torque = kTau;
  std::array<std::byte, kFriMaxDatagramBytes> buf{};
  std::size_t size = 0;
  bench::perCall(state, [&] {
    ++command.header.sequence_counter;
    const FriEncodeResult r = encodeCommand(command, buf);
    size = r.size;
    benchmark::DoNotOptimize(r);
    benchmark::DoNotOptimize(buf.data());
  });
  state.counters["bytes"] = static_cast<double>(size);
}

void friDecodeMonitoring(benchmark::State& state) {
  std::array<std::byte, kFriMaxDatagramBytes> buf{};
  const FriEncodeResult encoded = encodeMonitoring(typicalMonitoring(), buf);
  if (!encoded.ok()) {
    state.SkipWithError(toString(encoded.error));
    return;
  }
  const std::span<const std::byte> wire(buf.data(), encoded.size);
  FriMonitoring out;
  bench::perCall(state, [&] {
    benchmark::DoNotOptimize(wire.data());
    const FriDecodeError e = decodeMonitoring(wire, out);
    benchmark::DoNotOptimize(e);
    benchmark::DoNotOptimize(out);
  });
  state.counters["bytes"] = static_cast<double>(encoded.size);
}

void rdtDecode(benchmark::State& state) {
  std::array<std::byte, kRdtRecordBytes> buf{};
  (void)encodeRecord(RdtRecord{7, 123456, 0, {1000000, -2000000, 300, -4, 5, 60000}}, buf);
  const RdtScale scale{};
  RdtRecord record;
  bench::perCall(state, [&] {
    benchmark::DoNotOptimize(buf.data());
    const RdtDecodeError e = decodeRecord(buf, record);
    Wrench w = toWrench(record, scale);
    benchmark::DoNotOptimize(e);
    benchmark::DoNotOptimize(w);
  });
}

}  // namespace

BENCHMARK(friEncodeCommand)->Name("link/fri_encode_command")->Apply(bench::reportWorstCase);
BENCHMARK(friDecodeMonitoring)->Name("link/fri_decode_monitoring")->Apply(bench::reportWorstCase);
BENCHMARK(rdtDecode)->Name("link/rdt_decode")->Apply(bench::reportWorstCase);
