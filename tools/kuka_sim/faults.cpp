#include "tools/kuka_sim/faults.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "config/robot.hpp"
#include "tools/kuka_sim/cli_parse.hpp"
#include "tools/kuka_sim/fri_robot_side.hpp"

namespace kuka_sim {

namespace {

constexpr unsigned kBitsPerByte = 8;

bool inWindow(const std::optional<double>& at_s, double for_s, std::int64_t now_ns) noexcept {
  if (!at_s) return false;
  const std::int64_t start = secondsToNsTruncated(*at_s);
  return now_ns >= start && (for_s <= 0.0 || now_ns < start + secondsToNsTruncated(for_s));
}

}  // namespace

FaultCounters& FaultCounters::operator+=(const FaultCounters& o) noexcept {
  dropped += o.dropped;
  burst_dropped += o.burst_dropped;
  bursts += o.bursts;
  delayed += o.delayed;
  duplicated += o.duplicated;
  reordered += o.reordered;
  corrupted += o.corrupted;
  truncated += o.truncated;
  stalled += o.stalled;
  silenced += o.silenced;
  overflow += o.overflow;
  return *this;
}

DatagramFaults::DatagramFaults(const FaultOptions& options, FaultStream stream,
                               std::int64_t period_ns) noexcept
    : options_(options),
      stream_(stream),
      period_ns_(period_ns),
      active_((stream == FaultStream::kFriOut && options.on_fri_out) ||
              (stream == FaultStream::kFriIn && options.on_fri_in) ||
              (stream == FaultStream::kRdtOut && options.on_rdt_out)),
      // Each stream draws its own sequence from the one seed.
      rng_(options.seed + static_cast<std::uint64_t>(stream)) {}

HeldDatagram* DatagramFaults::freeSlot() noexcept {
  for (HeldDatagram& slot : slots_) {
    if (!slot.used) return &slot;
  }
  return nullptr;
}

std::size_t DatagramFaults::held() const noexcept {
  return static_cast<std::size_t>(
      std::count_if(slots_.begin(), slots_.end(), [](const HeldDatagram& s) { return s.used; }));
}

bool DatagramFaults::silent(std::int64_t now_ns) const noexcept {
  return stream_ == FaultStream::kFriOut && options_.silence_at_s &&
         now_ns >= secondsToNsTruncated(*options_.silence_at_s);
}

void DatagramFaults::push(std::span<const std::byte> datagram, std::int64_t now_ns) noexcept {
  if (silent(now_ns)) {
    ++counters_.silenced;
    return;
  }
  if (stream_ == FaultStream::kRdtOut &&
      inWindow(options_.ft_stall_at_s, options_.ft_stall_for_s, now_ns)) {
    ++counters_.stalled;
    return;
  }

  const bool faulting =
      active_ && (!options_.datagram_faults_from_s ||
                  now_ns >= secondsToNsTruncated(*options_.datagram_faults_from_s));
  if (faulting) {
    if (burst_left_ > 0) {
      --burst_left_;
      ++counters_.burst_dropped;
      return;
    }
    if (options_.burst_length > 0) {
      bool start = false;
      if (options_.burst_at_s && !burst_at_done_ &&
          now_ns >= secondsToNsTruncated(*options_.burst_at_s)) {
        burst_at_done_ = true;
        start = true;
      } else {
        start = chance(options_.burst_rate);
      }
      if (start) {
        ++counters_.bursts;
        ++counters_.burst_dropped;
        burst_left_ = options_.burst_length - 1;
        return;
      }
    }
    if (chance(options_.drop_rate)) {
      ++counters_.dropped;
      return;
    }
  }

  HeldDatagram* slot = freeSlot();
  if (slot == nullptr) {
    ++counters_.overflow;
    return;
  }
  slot->used = true;
  slot->size = std::min(datagram.size(), slot->bytes.size());
  std::copy_n(datagram.begin(), slot->size, slot->bytes.begin());
  slot->release_ns = now_ns;
  slot->order = next_order_++;
  if (!faulting) return;

  if (slot->size > 0 && chance(options_.corrupt_rate)) {
    for (std::uint32_t k = 0; k < options_.corrupt_bits; ++k) {
      const std::uint64_t bit = rng_.next() % (slot->size * kBitsPerByte);
      slot->bytes[bit / kBitsPerByte] ^=
          std::byte{static_cast<unsigned char>(1U << static_cast<unsigned>(bit % kBitsPerByte))};
    }
    ++counters_.corrupted;
  }
  if (slot->size > 0 && chance(options_.truncate_rate)) {
    slot->size = static_cast<std::size_t>(rng_.next() % slot->size);
    ++counters_.truncated;
  }
  if (options_.delay_periods > 0 && chance(options_.delay_rate)) {
    slot->release_ns += static_cast<std::int64_t>(options_.delay_periods) * period_ns_;
    ++counters_.delayed;
  }
  if (chance(options_.duplicate_rate)) {
    if (HeldDatagram* copy = freeSlot(); copy != nullptr) {
      *copy = *slot;
      copy->order = next_order_++;
      ++counters_.duplicated;
    } else {
      ++counters_.overflow;
    }
  }
  if (reorder_held_ != nullptr) {
    // This datagram overtakes the one held back, which goes right after it.
    reorder_held_->release_ns = slot->release_ns;
    reorder_held_->order = next_order_++;
    reorder_held_ = nullptr;
  } else if (chance(options_.reorder_rate)) {
    // Held until the next datagram has gone (for ever if none comes).
    slot->release_ns = std::numeric_limits<std::int64_t>::max();
    reorder_held_ = slot;
    ++counters_.reordered;
  }
}

const HeldDatagram* DatagramFaults::pop(std::int64_t now_ns) noexcept {
  HeldDatagram* best = nullptr;
  for (HeldDatagram& slot : slots_) {
    if (!slot.used || slot.release_ns > now_ns) continue;
    if (best == nullptr || slot.release_ns < best->release_ns ||
        (slot.release_ns == best->release_ns && slot.order < best->order)) {
      best = &slot;
    }
  }
  if (best == nullptr) return nullptr;
  popped_ = *best;
  best->used = false;
  return &popped_;
}

// ---------------------------------------------------------------------------------------------
// Command line

namespace {

using cli::parseNumber;
using cli::parseOptionalTime;
using cli::parseRate;
using cli::parseTime;

std::string parseStreams(std::string_view text, FaultOptions& out) {
  out.on_fri_out = out.on_fri_in = out.on_rdt_out = false;
  while (!text.empty()) {
    const std::size_t comma = text.find(',');
    const std::string_view item = text.substr(0, comma);
    if (item == "fri-out") {
      out.on_fri_out = true;
    } else if (item == "fri-in") {
      out.on_fri_in = true;
    } else if (item == "rdt-out") {
      out.on_rdt_out = true;
    } else {
      return "--fault-streams: unknown stream '" + std::string(item) +
             "' (fri-out, fri-in, rdt-out)";
    }
    text = comma == std::string_view::npos ? std::string_view{} : text.substr(comma + 1);
  }
  return {};
}

std::string parseQuality(std::string_view name, std::string_view value,
                         firmware::link::ConnectionQuality& out) {
  using firmware::link::ConnectionQuality;
  if (value == "poor") {
    out = ConnectionQuality::kPoor;
  } else if (value == "fair") {
    out = ConnectionQuality::kFair;
  } else if (value == "good") {
    out = ConnectionQuality::kGood;
  } else {
    return std::string(name) + ": poor, fair or good, not '" + std::string(value) + "'";
  }
  return {};
}

std::string parseOne(std::string_view name, std::string_view value, FaultOptions& o) {
  if (name == "--drop-rate") return parseRate(name, value, o.drop_rate);
  if (name == "--burst") {
    std::string error = parseNumber(name, value, o.burst_length);
    if (error.empty() && o.burst_length == 0) error = "--burst: k must be >= 1";
    return error;
  }
  if (name == "--burst-rate") return parseRate(name, value, o.burst_rate);
  if (name == "--burst-at") return parseOptionalTime(name, value, o.burst_at_s);
  if (name == "--delay") return parseNumber(name, value, o.delay_periods);
  if (name == "--delay-rate") return parseRate(name, value, o.delay_rate);
  if (name == "--duplicate-rate") return parseRate(name, value, o.duplicate_rate);
  if (name == "--reorder-rate") return parseRate(name, value, o.reorder_rate);
  if (name == "--corrupt-rate") return parseRate(name, value, o.corrupt_rate);
  if (name == "--corrupt-bits") {
    std::string error = parseNumber(name, value, o.corrupt_bits);
    if (error.empty() && o.corrupt_bits == 0) error = "--corrupt-bits: must be >= 1";
    return error;
  }
  if (name == "--truncate-rate") return parseRate(name, value, o.truncate_rate);
  if (name == "--fault-streams") return parseStreams(value, o);
  if (name == "--faults-from") return parseOptionalTime(name, value, o.datagram_faults_from_s);
  if (name == "--ft-stall-at") return parseOptionalTime(name, value, o.ft_stall_at_s);
  if (name == "--ft-stall-for") return parseTime(name, value, o.ft_stall_for_s);
  if (name == "--stop-at") return parseOptionalTime(name, value, o.silence_at_s);
  if (name == "--stiffness-jump-at") return parseOptionalTime(name, value, o.stiffness_jump_at_s);
  if (name == "--stiffness-factor") {
    std::string error = parseNumber(name, value, o.stiffness_jump_factor);
    if (error.empty() && o.stiffness_jump_factor <= 0.0) {
      error = "--stiffness-factor: must be > 0";
    }
    return error;
  }
  if (name == "--quality-drop-at") return parseOptionalTime(name, value, o.quality_drop_at_s);
  if (name == "--quality-drop-to") return parseQuality(name, value, o.quality_drop_to);
  if (name == "--end-commanding-at") {
    return parseOptionalTime(name, value, o.commanding_end_at_s);
  }
  if (name == "--ft-status-at") return parseOptionalTime(name, value, o.ft_status_at_s);
  if (name == "--ft-status") {
    std::string error = parseNumber(name, value, o.ft_status_word);
    if (error.empty() && o.ft_status_word == 0) error = "--ft-status: 0 is healthy, not a fault";
    return error;
  }
  if (name == "--ft-freeze-at") return parseOptionalTime(name, value, o.ft_freeze_at_s);
  if (name == "--pad-remove-at") return parseOptionalTime(name, value, o.pad_removed_at_s);
  if (name == "--tool-push-at") return parseOptionalTime(name, value, o.tool_push_at_s);
  if (name == "--tool-push-force") return parseNumber(name, value, o.tool_push_force);
  if (name == "--tool-push-height") {
    std::string error = parseNumber(name, value, o.tool_push_height);
    if (error.empty() && o.tool_push_height < 0.0) error = "--tool-push-height: must be >= 0";
    return error;
  }
  if (name == "--tool-push-for") return parseTime(name, value, o.tool_push_for_s);
  if (name == "--fault-seed") return parseNumber(name, value, o.seed);
  return "unknown option '" + std::string(name) + "'";  // not in addFaultOptions' list
}

}  // namespace

std::string faultOptionsHelp() {
  return "fault options (rates in [0, 1], times in s of simulated time):\n"
         "  --drop-rate R  --burst K  --burst-rate R  --burst-at T  --delay N  --delay-rate R\n"
         "  --duplicate-rate R  --reorder-rate R  --corrupt-rate R  --corrupt-bits B\n"
         "  --truncate-rate R  --fault-streams fri-out,fri-in,rdt-out  --faults-from T\n"
         "                    (the per-datagram faults hit the streams named, by default\n"
         "                    fri-out only: the monitoring messages the client receives; the\n"
         "                    robot grades under 95 % on time FAIR, and the firmware commands\n"
         "                    only at GOOD, so a loss of a few % ends a run on fri_quality)\n"
         "  --ft-stall-at T\n"
         "  --ft-stall-for D  --stop-at T  --stiffness-jump-at T  --stiffness-factor F\n"
         "  --quality-drop-at T  --quality-drop-to poor|fair|good  --end-commanding-at T\n"
         "  --ft-status-at T  --ft-status WORD  --ft-freeze-at T  --pad-remove-at T\n"
         "  --tool-push-at T  --tool-push-force N  --tool-push-height M  --tool-push-for D\n"
         "  --fault-seed S\n";
}

void addFaultOptions(firmware::setup::CommandLine& cl, FaultOptions& out) {
  for (const char* name : {"--drop-rate",
                           "--burst",
                           "--burst-rate",
                           "--burst-at",
                           "--delay",
                           "--delay-rate",
                           "--duplicate-rate",
                           "--reorder-rate",
                           "--corrupt-rate",
                           "--corrupt-bits",
                           "--truncate-rate",
                           "--fault-streams",
                           "--faults-from",
                           "--ft-stall-at",
                           "--ft-stall-for",
                           "--stop-at",
                           "--stiffness-jump-at",
                           "--stiffness-factor",
                           "--quality-drop-at",
                           "--quality-drop-to",
                           "--end-commanding-at",
                           "--ft-status-at",
                           "--ft-status",
                           "--ft-freeze-at",
                           "--pad-remove-at",
                           "--tool-push-at",
                           "--tool-push-force",
                           "--tool-push-height",
                           "--tool-push-for",
                           "--fault-seed"}) {
    cl.option(name, [name, &out](std::string_view value) { return parseOne(name, value, out); });
  }
}

std::string checkFaultOptions(const FaultOptions& o) {
  if (o.burst_at_s && o.burst_length == 0) return "--burst-at needs --burst K";
  if (o.burst_rate > 0.0 && o.burst_length == 0) return "--burst-rate needs --burst K";
  if (!(o.tool_push_height <= config::robot::kTool.tip_center.z)) {
    return "--tool-push-height: at most the tip centre's distance from the flange";
  }
  return {};
}

std::string parseFaultOptions(std::span<const std::string_view> tokens, FaultOptions& out,
                              std::vector<std::string_view>* rest) {
  FaultOptions parsed = out;
  firmware::setup::CommandLine cl;
  addFaultOptions(cl, parsed);
  std::vector<std::string_view> others;
  if (std::string error = cl.parse(tokens, rest != nullptr ? &others : nullptr); !error.empty()) {
    return error;
  }
  if (std::string error = checkFaultOptions(parsed); !error.empty()) return error;
  if (rest != nullptr) {
    if (cl.help()) rest->emplace_back("--help");  // not ours: the caller's
    for (const std::string_view token : others) rest->push_back(token);
  }
  out = parsed;
  return {};
}

}  // namespace kuka_sim
