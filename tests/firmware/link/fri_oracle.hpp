#pragma once
// Test support for the FRI codec: libprotobuf (from fri_test.proto) as the independent oracle.
// Random messages with boundary values, the mapping of our structs to the protobuf classes, a
// field-by-field comparison, and random unknown fields added through protobuf's reflection.

#include <cstddef>
#include <cstdint>
#include <random>
#include <span>
#include <string>
#include <vector>

#include "firmware/link/fri_messages.hpp"
#include "fri_test.pb.h"

namespace fri_oracle {

using Rng = std::mt19937_64;

/// Random messages: every optional field present or not, repeated counts 0..max, values drawn
/// from boundary sets (0, max uint32, negative int32, +-max double, denormals, -0.0) and at
/// random. Encoded they fit in kFriMaxDatagramBytes only most of the time: callers resample.
firmware::link::FriMonitoring randomMonitoring(Rng& rng);
firmware::link::FriCommand randomCommand(Rng& rng);

/// A realistic monitoring message (7 joints, all monitor data, ipo data, timestamps; ~475 B).
firmware::link::FriMonitoring typicalMonitoring();
/// A torque command: 7 positions + 7 torques.
firmware::link::FriCommand typicalCommand();

fri_test::FRIMonitoringMessage toProto(const firmware::link::FriMonitoring& m);
fri_test::FRICommandMessage toProto(const firmware::link::FriCommand& c);

/// Empty if equal field by field (doubles bit for bit), else the path of the first difference.
std::string compare(const fri_test::FRIMonitoringMessage& pb,
                    const firmware::link::FriMonitoring& ours);
std::string compare(const fri_test::FRICommandMessage& pb, const firmware::link::FriCommand& ours);

/// Adds 0..3 unknown fields (varint, fixed32, fixed64, length-delimited; numbers unused by the
/// message, up to 2^29 - 1) to msg and, recursively, to each of its set sub-messages.
void addUnknownFields(google::protobuf::Message& msg, Rng& rng);

/// Our bytes as a std::string / from a std::string, for libprotobuf's API.
std::string asString(std::span<const std::byte> bytes);
std::span<const std::byte> asBytes(const std::string& s);

}  // namespace fri_oracle
