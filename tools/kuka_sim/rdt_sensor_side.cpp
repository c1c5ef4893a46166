#include "tools/kuka_sim/rdt_sensor_side.hpp"

#include <cmath>
#include <limits>
#include <numbers>

#include "tools/kuka_sim/fri_robot_side.hpp"

namespace kuka_sim {

namespace fl = firmware::link;

namespace {

std::int32_t toCounts(double value, double counts_per_unit) noexcept {
  const double counts = std::round(value * counts_per_unit);
  constexpr auto kMax = static_cast<double>(std::numeric_limits<std::int32_t>::max());
  constexpr auto kMin = static_cast<double>(std::numeric_limits<std::int32_t>::min());
  if (!(counts < kMax)) return std::numeric_limits<std::int32_t>::max();  // also NaN: saturate
  if (counts <= kMin) return std::numeric_limits<std::int32_t>::min();
  return static_cast<std::int32_t>(counts);
}

}  // namespace

std::uint64_t SplitMix64::next() noexcept {
  // Constants of Steele, Lea and Flood's SplitMix64 (the reference generator).
  state_ += 0x9E3779B97F4A7C15ULL;
  std::uint64_t z = state_;
  z = (z ^ (z >> 30U)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27U)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31U);
}

double SplitMix64::uniform() noexcept {
  constexpr int kMantissaBits = 53;
  constexpr double kScale = 1.0 / static_cast<double>(1ULL << kMantissaBits);
  return static_cast<double>(next() >> (64 - kMantissaBits)) * kScale;
}

double SplitMix64::gaussian() noexcept {
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  const double u1 = 1.0 - uniform();  // (0, 1]: log is finite
  const double u2 = uniform();
  const double radius = std::sqrt(-2.0 * std::log(u1));
  const double angle = 2.0 * std::numbers::pi * u2;
  spare_ = radius * std::sin(angle);
  has_spare_ = true;
  return radius * std::cos(angle);
}

const char* toString(RdtRequestStatus status) noexcept {
  switch (status) {
    case RdtRequestStatus::kStarted:
      return "started";
    case RdtRequestStatus::kStopped:
      return "stopped";
    case RdtRequestStatus::kBiasSet:
      return "bias set";
    case RdtRequestStatus::kAcknowledged:
      return "acknowledged";
    case RdtRequestStatus::kUnsupported:
      return "unsupported";
    case RdtRequestStatus::kMalformed:
      return "malformed";
  }
  return "unknown";
}

RdtSensorSide::RdtSensorSide(const RdtSensorOptions& options) noexcept
    : options_(options),
      period_ns_(
          static_cast<std::int64_t>(std::llround(static_cast<double>(kNsPerS) / options.rate_hz))),
      rng_(options.seed) {
  if (period_ns_ <= 0) period_ns_ = 1;
}

RdtRequestStatus RdtSensorSide::onRequest(std::span<const std::byte> datagram) noexcept {
  ++summary_.requests;
  fl::RdtRequest request;
  if (fl::decodeRequest(datagram, request) != fl::RdtDecodeError::kOk) {
    ++summary_.malformed_requests;
    return RdtRequestStatus::kMalformed;
  }
  switch (request.command) {
    case fl::RdtCommand::kStartRealTime:
      summary_.streaming = true;
      infinite_ = request.sample_count == 0;
      remaining_ = request.sample_count;
      rdt_sequence_ = 0;
      clock_started_ = false;  // the first record goes out at once
      return RdtRequestStatus::kStarted;
    case fl::RdtCommand::kStopStreaming:
      summary_.streaming = false;
      return RdtRequestStatus::kStopped;
    case fl::RdtCommand::kSetSoftwareBias:
      bias_pending_ = true;
      ++summary_.biases;
      return RdtRequestStatus::kBiasSet;
    case fl::RdtCommand::kResetThresholdLatch:
      return RdtRequestStatus::kAcknowledged;
    case fl::RdtCommand::kStartBuffered:
    case fl::RdtCommand::kStartMultiUnit:
      break;
  }
  ++summary_.unsupported_requests;
  return RdtRequestStatus::kUnsupported;
}

std::size_t RdtSensorSide::produce(const fl::Wrench& wrench, std::int64_t now_ns,
                                   std::span<std::byte> out) noexcept {
  if (!due(now_ns) || out.size() < fl::kRdtRecordBytes) return 0;
  if (!clock_started_) {
    clock_started_ = true;
    next_sample_ns_ = now_ns + period_ns_;
  } else {
    next_sample_ns_ += period_ns_;
    if (next_sample_ns_ <= now_ns) {  // skipped samples are not sent in a burst
      next_sample_ns_ += ((now_ns - next_sample_ns_) / period_ns_ + 1) * period_ns_;
    }
  }
  if (bias_pending_) {
    bias_ = wrench;
    bias_pending_ = false;
  }

  record_.rdt_sequence = ++rdt_sequence_;
  record_.status = status_;
  if (frozen_ && have_record_) {
    const std::size_t size = fl::encodeRecord(record_, out);
    ++summary_.records_sent;
    if (!infinite_ && --remaining_ == 0) summary_.streaming = false;
    return size;
  }
  have_record_ = true;
  record_.ft_sequence = ++ft_sequence_;
  const std::size_t axes = wrench.force.size();  // force axes, then as many torque axes
  for (std::size_t i = 0; i < axes; ++i) {
    const double force = wrench.force[i] - bias_.force[i] + options_.force_sigma * rng_.gaussian();
    const double torque =
        wrench.torque[i] - bias_.torque[i] + options_.torque_sigma * rng_.gaussian();
    record_.counts[i] = toCounts(force, options_.scale.counts_per_force);
    record_.counts[i + axes] = toCounts(torque, options_.scale.counts_per_torque);
  }
  const std::size_t size = fl::encodeRecord(record_, out);
  ++summary_.records_sent;
  if (!infinite_ && --remaining_ == 0) summary_.streaming = false;
  return size;
}

}  // namespace kuka_sim
