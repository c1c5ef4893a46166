#include "tests/firmware/link/fri_oracle.hpp"

#include <google/protobuf/descriptor.h>
#include <google/protobuf/unknown_field_set.h>

#include <array>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>

#include "tools/reference/fri_typical.hpp"

namespace fri_oracle {

using namespace firmware::link;

namespace {

bool coin(Rng& rng) { return std::uniform_int_distribution<int>(0, 1)(rng) == 1; }

template <class T>
T uniform(Rng& rng, T lo, T hi) {
  return std::uniform_int_distribution<T>(lo, hi)(rng);
}

std::uint32_t randomUint32(Rng& rng) {
  constexpr std::array<std::uint32_t, 7> kBoundary{
      0, 1, 127, 128, 16384, std::numeric_limits<std::uint32_t>::max(), 0x245142};
  if (coin(rng)) return kBoundary[uniform<std::size_t>(rng, 0, kBoundary.size() - 1)];
  return uniform<std::uint32_t>(rng, 0, std::numeric_limits<std::uint32_t>::max());
}

std::int32_t randomInt32(Rng& rng) {
  constexpr std::array<std::int32_t, 6> kBoundary{
      0, -1, 1, std::numeric_limits<std::int32_t>::min(), std::numeric_limits<std::int32_t>::max(),
      7};
  if (coin(rng)) return kBoundary[uniform<std::size_t>(rng, 0, kBoundary.size() - 1)];
  return uniform<std::int32_t>(rng, std::numeric_limits<std::int32_t>::min(),
                               std::numeric_limits<std::int32_t>::max());
}

double randomDouble(Rng& rng) {
  using L = std::numeric_limits<double>;
  const std::array<double, 9> kBoundary{
      0.0, -0.0, L::max(), -L::max(), L::denorm_min(), -L::denorm_min(), L::min(), 1.0, -3.14159};
  switch (uniform(rng, 0, 2)) {
    case 0:
      return kBoundary[uniform<std::size_t>(rng, 0, kBoundary.size() - 1)];
    case 1:
      return std::normal_distribution<double>(0.0, 100.0)(rng);
    default: {  // any finite bit pattern
      for (;;) {
        const double d = std::bit_cast<double>(rng());
        if (std::isfinite(d)) return d;
      }
    }
  }
}

template <class Enum>
Enum randomEnum(Rng& rng) {
  return static_cast<Enum>(uniform(rng, 0, kEnumMax<Enum>));
}

template <std::size_t N>
std::array<double, N> randomArray(Rng& rng) {
  std::array<double, N> a{};
  for (double& v : a) v = randomDouble(rng);
  return a;
}

template <class T, class Gen>
std::optional<T> maybe(Rng& rng, Gen&& gen) {
  if (coin(rng)) return gen();
  return std::nullopt;
}

FriTimeStamp randomTimeStamp(Rng& rng) {
  FriTimeStamp t;
  t.sec = maybe<std::uint32_t>(rng, [&] { return randomUint32(rng); });
  t.nanosec = maybe<std::uint32_t>(rng, [&] { return randomUint32(rng); });
  return t;
}

FriTransformation randomTransformation(Rng& rng) {
  FriTransformation t;
  if (coin(rng)) {
    auto& name = t.name.emplace();
    name.length = uniform<std::size_t>(rng, 0, kFriMaxNameLength);
    for (std::size_t i = 0; i < name.length; ++i)
      name.chars[i] = static_cast<char>(uniform(rng, 32, 126));
  }
  t.matrix = maybe<std::array<double, kFriMatrixValues>>(
      rng, [&] { return randomArray<kFriMatrixValues>(rng); });
  t.timestamp = maybe<FriTimeStamp>(rng, [&] { return randomTimeStamp(rng); });
  return t;
}

FriIoValue randomIoValue(Rng& rng) {
  fri_test::TestIoValue v;
  if (coin(rng)) v.set_name(std::string(uniform<std::size_t>(rng, 0, 24), 'x'));
  if (coin(rng)) v.set_value(randomUint32(rng));
  if (coin(rng)) v.set_analog(randomDouble(rng));
  const std::string bytes = v.SerializeAsString();
  FriIoValue io;
  io.size = bytes.size();
  std::memcpy(io.bytes.data(), bytes.data(), bytes.size());
  return io;
}

std::optional<JointValues> maybeJoints(Rng& rng) {
  return maybe<JointValues>(rng, [&] { return randomArray<kFriJoints>(rng); });
}

// --- ours -> protobuf ---------------------------------------------------------------------

void put(fri_test::JointValues* pb, const JointValues& v) {
  for (const double d : v) pb->add_value(d);
}
void put(fri_test::TimeStamp* pb, const FriTimeStamp& t) {
  if (t.sec) pb->set_sec(*t.sec);
  if (t.nanosec) pb->set_nanosec(*t.nanosec);
}
void put(fri_test::Transformation* pb, const FriTransformation& t) {
  if (t.name) pb->set_name(std::string(t.name->view()));
  if (t.matrix) {
    for (const double d : *t.matrix) pb->add_matrix(d);
  }
  if (t.timestamp) put(pb->mutable_timestamp(), *t.timestamp);
}
void put(fri_test::MessageEndOf* pb, const FriEndOf& e) {
  if (e.message_length) pb->set_messagelength(*e.message_length);
  if (e.message_checksum) {
    auto* c = pb->mutable_messagechecksum();
    if (e.message_checksum->crc32) c->set_crc32(*e.message_checksum->crc32);
  }
}
void put(fri_test::MessageHeader* pb, std::uint32_t id, const FriHeader& h) {
  pb->set_messageidentifier(id);
  pb->set_sequencecounter(h.sequence_counter);
  pb->set_reflectedsequencecounter(h.reflected_sequence_counter);
}
std::string ioString(const FriIoValue& v) {
  return {reinterpret_cast<const char*>(v.bytes.data()), v.size};
}

// --- comparison -----------------------------------------------------------------------------

class Comparer {
 public:
  std::string first;

  void check(bool ok, const std::string& what) {
    if (!ok && first.empty()) first = what;
  }
  static bool same(double a, double b) {
    return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
  }
  template <class Pb>
  void joints(const std::string& path, bool has, const Pb& pb,
              const std::optional<JointValues>& ours) {
    check(has == ours.has_value(), path + " presence");
    if (!has || !ours) return;
    check(pb.value_size() == static_cast<int>(kFriJoints), path + " count");
    for (int i = 0; i < pb.value_size() && i < static_cast<int>(kFriJoints); ++i) {
      check(same(pb.value(i), (*ours)[static_cast<std::size_t>(i)]),
            path + "[" + std::to_string(i) + "]");
    }
  }
  void timeStamp(const std::string& path, bool has, const fri_test::TimeStamp& pb,
                 const std::optional<FriTimeStamp>& ours) {
    check(has == ours.has_value(), path + " presence");
    if (!has || !ours) return;
    check(pb.has_sec() == ours->sec.has_value(), path + ".sec presence");
    if (pb.has_sec() && ours->sec) check(pb.sec() == *ours->sec, path + ".sec");
    check(pb.has_nanosec() == ours->nanosec.has_value(), path + ".nanosec presence");
    if (pb.has_nanosec() && ours->nanosec) check(pb.nanosec() == *ours->nanosec, path + ".nanosec");
  }
  template <class PbList, std::size_t N>
  void transformations(const std::string& path, const PbList& pb,
                       const BoundedArray<FriTransformation, N>& ours) {
    check(pb.size() == static_cast<int>(ours.count), path + " count");
    for (int i = 0; i < pb.size() && i < static_cast<int>(ours.count); ++i) {
      const auto& p = pb.Get(i);
      const auto& o = ours.items[static_cast<std::size_t>(i)];
      const std::string at = path + "[" + std::to_string(i) + "]";
      check(p.has_name() == o.name.has_value(), at + ".name presence");
      if (p.has_name() && o.name) check(p.name() == o.name->view(), at + ".name");
      check((p.matrix_size() > 0) == o.matrix.has_value(), at + ".matrix presence");
      if (o.matrix) {
        check(p.matrix_size() == static_cast<int>(kFriMatrixValues), at + ".matrix count");
        for (int k = 0; k < p.matrix_size() && k < static_cast<int>(kFriMatrixValues); ++k) {
          check(same(p.matrix(k), (*o.matrix)[static_cast<std::size_t>(k)]), at + ".matrix");
        }
      }
      timeStamp(at + ".timestamp", p.has_timestamp(), p.timestamp(), o.timestamp);
    }
  }
  template <class PbList, std::size_t N>
  void io(const std::string& path, const PbList& pb, const BoundedArray<FriIoValue, N>& ours) {
    check(pb.size() == static_cast<int>(ours.count), path + " count");
    for (int i = 0; i < pb.size() && i < static_cast<int>(ours.count); ++i) {
      check(pb.Get(i) == ioString(ours.items[static_cast<std::size_t>(i)]),
            path + "[" + std::to_string(i) + "]");
    }
  }
  void endOf(bool has, const fri_test::MessageEndOf& pb, const std::optional<FriEndOf>& ours) {
    check(has == ours.has_value(), "endOfMessageData presence");
    if (!has || !ours) return;
    check(pb.has_messagelength() == ours->message_length.has_value(), "messageLength presence");
    if (pb.has_messagelength() && ours->message_length) {
      check(pb.messagelength() == *ours->message_length, "messageLength");
    }
    check(pb.has_messagechecksum() == ours->message_checksum.has_value(), "checksum presence");
    if (pb.has_messagechecksum() && ours->message_checksum) {
      const auto& c = pb.messagechecksum();
      check(c.has_crc32() == ours->message_checksum->crc32.has_value(), "crc32 presence");
      if (c.has_crc32() && ours->message_checksum->crc32) {
        check(c.crc32() == *ours->message_checksum->crc32, "crc32");
      }
    }
  }
  void header(const fri_test::MessageHeader& pb, std::uint32_t id, const FriHeader& ours) {
    check(pb.messageidentifier() == id, "header.messageIdentifier");
    check(pb.sequencecounter() == ours.sequence_counter, "header.sequenceCounter");
    check(pb.reflectedsequencecounter() == ours.reflected_sequence_counter,
          "header.reflectedSequenceCounter");
  }
  template <class E, class PbE>
  void enumField(const std::string& path, bool has, PbE pb, const std::optional<E>& ours) {
    check(has == ours.has_value(), path + " presence");
    if (has && ours) check(static_cast<int>(pb) == static_cast<int>(*ours), path);
  }
  template <class T, class PbT>
  void scalar(const std::string& path, bool has, PbT pb, const std::optional<T>& ours) {
    check(has == ours.has_value(), path + " presence");
    if (has && ours) check(pb == *ours, path);
  }
};

}  // namespace

FriMonitoring randomMonitoring(Rng& rng) {
  FriMonitoring m;
  m.header = {randomUint32(rng), randomUint32(rng)};
  if (coin(rng)) {
    auto& ri = m.robot_info.emplace();
    ri.number_of_joints = maybe<std::int32_t>(rng, [&] { return randomInt32(rng); });
    ri.safety_state = maybe<SafetyState>(rng, [&] { return randomEnum<SafetyState>(rng); });
    const auto drives = uniform<std::size_t>(rng, 0, kFriJoints);
    for (std::size_t i = 0; i < drives; ++i) (void)ri.drive_state.push(randomEnum<DriveState>(rng));
    ri.operation_mode = maybe<OperationMode>(rng, [&] { return randomEnum<OperationMode>(rng); });
    ri.control_mode = maybe<ControlMode>(rng, [&] { return randomEnum<ControlMode>(rng); });
  }
  if (coin(rng)) {
    auto& md = m.monitor_data.emplace();
    md.measured_joint_position = maybeJoints(rng);
    md.measured_torque = maybeJoints(rng);
    md.commanded_joint_position = maybeJoints(rng);
    md.commanded_torque = maybeJoints(rng);
    md.external_torque = maybeJoints(rng);
    const auto ios = uniform<std::size_t>(rng, 0, kFriMaxIoValues);
    for (std::size_t i = 0; i < ios; ++i) (void)md.read_io_request.push(randomIoValue(rng));
    md.timestamp = maybe<FriTimeStamp>(rng, [&] { return randomTimeStamp(rng); });
  }
  if (coin(rng)) {
    auto& ci = m.connection_info.emplace();
    ci.session_state = randomEnum<SessionState>(rng);
    ci.quality = randomEnum<ConnectionQuality>(rng);
    ci.send_period = maybe<std::uint32_t>(rng, [&] { return randomUint32(rng); });
    ci.receive_multiplier = maybe<std::uint32_t>(rng, [&] { return randomUint32(rng); });
  }
  if (coin(rng)) {
    auto& ipo = m.ipo_data.emplace();
    ipo.joint_position = maybeJoints(rng);
    ipo.client_command_mode =
        maybe<ClientCommandMode>(rng, [&] { return randomEnum<ClientCommandMode>(rng); });
    ipo.overlay_type = maybe<OverlayType>(rng, [&] { return randomEnum<OverlayType>(rng); });
    ipo.tracking_performance = maybe<double>(rng, [&] { return randomDouble(rng); });
  }
  const auto transforms = uniform<std::size_t>(rng, 0, kFriMaxTransformations);
  for (std::size_t i = 0; i < transforms; ++i) {
    (void)m.requested_transformations.push(randomTransformation(rng));
  }
  if (coin(rng)) {
    auto& e = m.end_of_message_data.emplace();
    e.message_length = maybe<std::int32_t>(rng, [&] { return randomInt32(rng); });
    if (coin(rng)) {
      e.message_checksum.emplace().crc32 =
          maybe<std::int32_t>(rng, [&] { return randomInt32(rng); });
    }
  }
  return m;
}

FriCommand randomCommand(Rng& rng) {
  FriCommand c;
  c.header = {randomUint32(rng), randomUint32(rng)};
  if (coin(rng)) {
    auto& d = c.command_data.emplace();
    d.joint_position = maybeJoints(rng);
    d.cartesian_wrench_feed_forward = maybe<std::array<double, kFriWrenchValues>>(
        rng, [&] { return randomArray<kFriWrenchValues>(rng); });
    d.joint_torque = maybeJoints(rng);
    const auto transforms = uniform<std::size_t>(rng, 0, kFriMaxTransformations);
    for (std::size_t i = 0; i < transforms; ++i) {
      (void)d.commanded_transformations.push(randomTransformation(rng));
    }
    const auto ios = uniform<std::size_t>(rng, 0, kFriMaxIoValues);
    for (std::size_t i = 0; i < ios; ++i) (void)d.write_io_request.push(randomIoValue(rng));
  }
  if (coin(rng)) {
    auto& e = c.end_of_message_data.emplace();
    e.message_length = maybe<std::int32_t>(rng, [&] { return randomInt32(rng); });
    if (coin(rng)) {
      e.message_checksum.emplace().crc32 =
          maybe<std::int32_t>(rng, [&] { return randomInt32(rng); });
    }
  }
  return c;
}

FriMonitoring typicalMonitoring() { return reference_fri::typicalMonitoring(); }

FriCommand typicalCommand() { return reference_fri::typicalCommand(); }

fri_test::FRIMonitoringMessage toProto(const FriMonitoring& m) {
  fri_test::FRIMonitoringMessage pb;
  put(pb.mutable_header(), kMonitoringIdentifier, m.header);
  if (const auto& ri = m.robot_info) {
    auto* p = pb.mutable_robotinfo();
    if (ri->number_of_joints) p->set_numberofjoints(*ri->number_of_joints);
    if (ri->safety_state) {
      p->set_safetystate(static_cast<fri_test::SafetyState>(*ri->safety_state));
    }
    for (const DriveState d : ri->drive_state.view()) {
      p->add_drivestate(static_cast<fri_test::DriveState>(d));
    }
    if (ri->operation_mode) {
      p->set_operationmode(static_cast<fri_test::OperationMode>(*ri->operation_mode));
    }
    if (ri->control_mode) {
      p->set_controlmode(static_cast<fri_test::ControlMode>(*ri->control_mode));
    }
  }
  if (const auto& md = m.monitor_data) {
    auto* p = pb.mutable_monitordata();
    if (md->measured_joint_position) {
      put(p->mutable_measuredjointposition(), *md->measured_joint_position);
    }
    if (md->measured_torque) put(p->mutable_measuredtorque(), *md->measured_torque);
    if (md->commanded_joint_position) {
      put(p->mutable_commandedjointposition(), *md->commanded_joint_position);
    }
    if (md->commanded_torque) put(p->mutable_commandedtorque(), *md->commanded_torque);
    if (md->external_torque) put(p->mutable_externaltorque(), *md->external_torque);
    for (const FriIoValue& v : md->read_io_request.view()) p->add_readiorequest(ioString(v));
    if (md->timestamp) put(p->mutable_timestamp(), *md->timestamp);
  }
  if (const auto& ci = m.connection_info) {
    auto* p = pb.mutable_connectioninfo();
    p->set_sessionstate(static_cast<fri_test::FRISessionState>(ci->session_state));
    p->set_quality(static_cast<fri_test::FRIConnectionQuality>(ci->quality));
    if (ci->send_period) p->set_sendperiod(*ci->send_period);
    if (ci->receive_multiplier) p->set_receivemultiplier(*ci->receive_multiplier);
  }
  if (const auto& ipo = m.ipo_data) {
    auto* p = pb.mutable_ipodata();
    if (ipo->joint_position) put(p->mutable_jointposition(), *ipo->joint_position);
    if (ipo->client_command_mode) {
      p->set_clientcommandmode(static_cast<fri_test::ClientCommandMode>(*ipo->client_command_mode));
    }
    if (ipo->overlay_type) {
      p->set_overlaytype(static_cast<fri_test::OverlayType>(*ipo->overlay_type));
    }
    if (ipo->tracking_performance) p->set_trackingperformance(*ipo->tracking_performance);
  }
  for (const FriTransformation& t : m.requested_transformations.view()) {
    put(pb.add_requestedtransformations(), t);
  }
  if (m.end_of_message_data) put(pb.mutable_endofmessagedata(), *m.end_of_message_data);
  return pb;
}

fri_test::FRICommandMessage toProto(const FriCommand& c) {
  fri_test::FRICommandMessage pb;
  put(pb.mutable_header(), kCommandIdentifier, c.header);
  if (const auto& d = c.command_data) {
    auto* p = pb.mutable_commanddata();
    if (d->joint_position) put(p->mutable_jointposition(), *d->joint_position);
    if (d->cartesian_wrench_feed_forward) {
      auto* w = p->mutable_cartesianwrenchfeedforward();
      for (const double v : *d->cartesian_wrench_feed_forward) w->add_element(v);
    }
    if (d->joint_torque) put(p->mutable_jointtorque(), *d->joint_torque);
    for (const FriTransformation& t : d->commanded_transformations.view()) {
      put(p->add_commandedtransformations(), t);
    }
    for (const FriIoValue& v : d->write_io_request.view()) p->add_writeiorequest(ioString(v));
  }
  if (c.end_of_message_data) put(pb.mutable_endofmessagedata(), *c.end_of_message_data);
  return pb;
}

std::string compare(const fri_test::FRIMonitoringMessage& pb, const FriMonitoring& ours) {
  Comparer c;
  c.check(pb.has_header(), "header presence");
  c.header(pb.header(), kMonitoringIdentifier, ours.header);
  c.check(pb.has_robotinfo() == ours.robot_info.has_value(), "robotInfo presence");
  if (pb.has_robotinfo() && ours.robot_info) {
    const auto& p = pb.robotinfo();
    const auto& o = *ours.robot_info;
    c.scalar("numberOfJoints", p.has_numberofjoints(), p.numberofjoints(), o.number_of_joints);
    c.enumField("safetyState", p.has_safetystate(), p.safetystate(), o.safety_state);
    c.check(p.drivestate_size() == static_cast<int>(o.drive_state.count), "driveState count");
    for (int i = 0; i < p.drivestate_size() && i < static_cast<int>(o.drive_state.count); ++i) {
      c.check(static_cast<int>(p.drivestate(i)) ==
                  static_cast<int>(o.drive_state.items[static_cast<std::size_t>(i)]),
              "driveState");
    }
    c.enumField("operationMode", p.has_operationmode(), p.operationmode(), o.operation_mode);
    c.enumField("controlMode", p.has_controlmode(), p.controlmode(), o.control_mode);
  }
  c.check(pb.has_monitordata() == ours.monitor_data.has_value(), "monitorData presence");
  if (pb.has_monitordata() && ours.monitor_data) {
    const auto& p = pb.monitordata();
    const auto& o = *ours.monitor_data;
    c.joints("measuredJointPosition", p.has_measuredjointposition(), p.measuredjointposition(),
             o.measured_joint_position);
    c.joints("measuredTorque", p.has_measuredtorque(), p.measuredtorque(), o.measured_torque);
    c.joints("commandedJointPosition", p.has_commandedjointposition(), p.commandedjointposition(),
             o.commanded_joint_position);
    c.joints("commandedTorque", p.has_commandedtorque(), p.commandedtorque(), o.commanded_torque);
    c.joints("externalTorque", p.has_externaltorque(), p.externaltorque(), o.external_torque);
    c.io("readIORequest", p.readiorequest(), o.read_io_request);
    c.timeStamp("monitorData.timestamp", p.has_timestamp(), p.timestamp(), o.timestamp);
  }
  c.check(pb.has_connectioninfo() == ours.connection_info.has_value(), "connectionInfo presence");
  if (pb.has_connectioninfo() && ours.connection_info) {
    const auto& p = pb.connectioninfo();
    const auto& o = *ours.connection_info;
    c.check(static_cast<int>(p.sessionstate()) == static_cast<int>(o.session_state),
            "sessionState");
    c.check(static_cast<int>(p.quality()) == static_cast<int>(o.quality), "quality");
    c.scalar("sendPeriod", p.has_sendperiod(), p.sendperiod(), o.send_period);
    c.scalar("receiveMultiplier", p.has_receivemultiplier(), p.receivemultiplier(),
             o.receive_multiplier);
  }
  c.check(pb.has_ipodata() == ours.ipo_data.has_value(), "ipoData presence");
  if (pb.has_ipodata() && ours.ipo_data) {
    const auto& p = pb.ipodata();
    const auto& o = *ours.ipo_data;
    c.joints("ipoData.jointPosition", p.has_jointposition(), p.jointposition(), o.joint_position);
    c.enumField("clientCommandMode", p.has_clientcommandmode(), p.clientcommandmode(),
                o.client_command_mode);
    c.enumField("overlayType", p.has_overlaytype(), p.overlaytype(), o.overlay_type);
    c.check(p.has_trackingperformance() == o.tracking_performance.has_value(),
            "trackingPerformance presence");
    if (p.has_trackingperformance() && o.tracking_performance) {
      c.check(Comparer::same(p.trackingperformance(), *o.tracking_performance),
              "trackingPerformance");
    }
  }
  c.transformations("requestedTransformations", pb.requestedtransformations(),
                    ours.requested_transformations);
  c.endOf(pb.has_endofmessagedata(), pb.endofmessagedata(), ours.end_of_message_data);
  return c.first;
}

std::string compare(const fri_test::FRICommandMessage& pb, const FriCommand& ours) {
  Comparer c;
  c.check(pb.has_header(), "header presence");
  c.header(pb.header(), kCommandIdentifier, ours.header);
  c.check(pb.has_commanddata() == ours.command_data.has_value(), "commandData presence");
  if (pb.has_commanddata() && ours.command_data) {
    const auto& p = pb.commanddata();
    const auto& o = *ours.command_data;
    c.joints("jointPosition", p.has_jointposition(), p.jointposition(), o.joint_position);
    c.check(p.has_cartesianwrenchfeedforward() == o.cartesian_wrench_feed_forward.has_value(),
            "cartesianWrenchFeedForward presence");
    if (p.has_cartesianwrenchfeedforward() && o.cartesian_wrench_feed_forward) {
      const auto& w = p.cartesianwrenchfeedforward();
      c.check(w.element_size() == static_cast<int>(kFriWrenchValues), "wrench count");
      for (int i = 0; i < w.element_size() && i < static_cast<int>(kFriWrenchValues); ++i) {
        c.check(Comparer::same(w.element(i),
                               (*o.cartesian_wrench_feed_forward)[static_cast<std::size_t>(i)]),
                "wrench");
      }
    }
    c.joints("jointTorque", p.has_jointtorque(), p.jointtorque(), o.joint_torque);
    c.transformations("commandedTransformations", p.commandedtransformations(),
                      o.commanded_transformations);
    c.io("writeIORequest", p.writeiorequest(), o.write_io_request);
  }
  c.endOf(pb.has_endofmessagedata(), pb.endofmessagedata(), ours.end_of_message_data);
  return c.first;
}

void addUnknownFields(google::protobuf::Message& msg, Rng& rng) {
  const auto* descriptor = msg.GetDescriptor();
  const auto* reflection = msg.GetReflection();
  auto* unknown = reflection->MutableUnknownFields(&msg);
  const int n = uniform(rng, 0, 3);
  for (int i = 0; i < n; ++i) {
    int number = 0;
    do {
      number = coin(rng) ? uniform(rng, 1, 40) : uniform(rng, 1, (1 << 29) - 1);
    } while (descriptor->FindFieldByNumber(number) != nullptr);
    switch (uniform(rng, 0, 3)) {
      case 0:
        unknown->AddVarint(number, rng());
        break;
      case 1:
        unknown->AddFixed32(number, static_cast<std::uint32_t>(rng()));
        break;
      case 2:
        unknown->AddFixed64(number, rng());
        break;
      default:
        unknown->AddLengthDelimited(number, std::string(uniform<std::size_t>(rng, 0, 20), '\x8f'));
        break;
    }
  }
  for (int f = 0; f < descriptor->field_count(); ++f) {
    const auto* field = descriptor->field(f);
    if (field->cpp_type() != google::protobuf::FieldDescriptor::CPPTYPE_MESSAGE) continue;
    if (field->is_repeated()) {
      for (int k = 0; k < reflection->FieldSize(msg, field); ++k) {
        addUnknownFields(*reflection->MutableRepeatedMessage(&msg, field, k), rng);
      }
    } else if (reflection->HasField(msg, field)) {
      addUnknownFields(*reflection->MutableMessage(&msg, field), rng);
    }
  }
}

std::string asString(std::span<const std::byte> bytes) {
  return {reinterpret_cast<const char*>(bytes.data()), bytes.size()};
}

std::span<const std::byte> asBytes(const std::string& s) {
  return std::as_bytes(std::span(s.data(), s.size()));
}

}  // namespace fri_oracle
