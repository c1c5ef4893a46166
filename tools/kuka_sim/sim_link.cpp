#include "tools/kuka_sim/sim_link.hpp"

#include <time.h>

#include <algorithm>
#include <cerrno>

#include <span>

namespace kuka_sim {

namespace fl = firmware::link;

namespace {

timespec toTimespec(std::int64_t ns) noexcept {
  return {static_cast<time_t>(ns / kNsPerS), static_cast<long>(ns % kNsPerS)};
}

/// What a fault filter did to its datagrams that keeps them from the far end as sent: lost,
/// held back or damaged (a duplicate still delivers the original).
std::uint64_t tampered(const FaultCounters& c) noexcept {
  return c.dropped + c.burst_dropped + c.delayed + c.reordered + c.corrupted + c.truncated;
}

bool reached(const std::optional<double>& at_s, std::int64_t sim_ns) noexcept {
  return at_s && sim_ns >= secondsToNsTruncated(*at_s);
}

void sleepUntil(std::int64_t wall_ns) noexcept {
  const timespec t = toTimespec(wall_ns);
  while (::clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &t, nullptr) == EINTR) {
  }
}

}  // namespace

SimLinkConfig defaultSimLinkConfig() noexcept {
  namespace sl = config::sim_link;
  static constexpr auto kRobot =
      rt::parseIpv4(sl::kRobotBindAddress, static_cast<std::uint16_t>(sl::kRobotPort));
  static constexpr auto kClient =
      rt::parseIpv4(sl::kClientAddress, static_cast<std::uint16_t>(sl::kClientPort));
  static constexpr auto kSensor =
      rt::parseIpv4(sl::kSensorBindAddress, static_cast<std::uint16_t>(sl::kSensorPort));
  static_assert(kRobot && kClient && kSensor, "sim_link: addresses parse");
  SimLinkConfig config;
  config.robot = *kRobot;
  config.client = *kClient;
  config.sensor = *kSensor;
  return config;
}

std::int64_t SimLink::wallNow() noexcept {
  timespec t{};
  ::clock_gettime(CLOCK_MONOTONIC, &t);
  return static_cast<std::int64_t>(t.tv_sec) * kNsPerS + t.tv_nsec;
}

rt::UdpStatus SimLink::open(const SimLinkConfig& config) noexcept {
  close();
  robot_ = FriRobotSide{config.fri};
  sensor_ = RdtSensorSide{config.rdt};
  fri_out_.emplace(config.faults, FaultStream::kFriOut, robot_.periodNs());
  fri_in_.emplace(config.faults, FaultStream::kFriIn, robot_.periodNs());
  rdt_out_.emplace(config.faults, FaultStream::kRdtOut, sensor_.periodNs());
  faults_ = config.faults;
  client_gone_.store(false, std::memory_order_relaxed);
  client_ = config.client;
  have_requester_ = false;
  max_drain_ = config.max_drain > 0 ? config.max_drain : 1;
  send_errors_ = 0;

  rt::UdpSocketConfig fri;
  fri.local = config.robot;
  fri.peer = config.client;
  fri.allowed_source = rt::Ipv4Endpoint{config.client.address, 0};
  fri.options = config.options;
  fri.options.receive_timestamps = true;  // which period a real-time answer arrived in
  if (fri_.open(fri) != rt::UdpStatus::kOk) {
    error_ = fri_.errorText();
    return rt::UdpStatus::kError;
  }
  rt::UdpSocketConfig rdt;
  rdt.local = config.sensor;
  rdt.options = config.options;
  if (rdt_.open(rdt) != rt::UdpStatus::kOk) {
    error_ = rdt_.errorText();
    fri_.close();
    return rt::UdpStatus::kError;
  }
  error_ = "";
  return rt::UdpStatus::kOk;
}

void SimLink::close() noexcept {
  fri_.close();
  rdt_.close();
}

void SimLink::sendFri(std::int64_t sim_ns) noexcept {
  while (const HeldDatagram* d = fri_out_->pop(sim_ns)) {
    if (fri_.send(d->view()) != rt::UdpStatus::kOk) ++send_errors_;
    last_fri_send_wall_ns_ = wallNow();
  }
}

void SimLink::sendRdt(std::int64_t sim_ns) noexcept {
  while (const HeldDatagram* d = rdt_out_->pop(sim_ns)) {
    if (!have_requester_ || rdt_.sendTo(d->view(), requester_) != rt::UdpStatus::kOk) {
      ++send_errors_;
    }
  }
}

void SimLink::takeRequests() noexcept {
  for (std::uint32_t k = 0; k < max_drain_; ++k) {
    const rt::UdpReceived r = rdt_.tryReceive(rdt_rx_);
    if (r.status != rt::UdpStatus::kOk && r.status != rt::UdpStatus::kOversize) return;
    // The box answers whoever asked last.
    requester_ = r.source;
    have_requester_ = true;
    const std::size_t size = r.status == rt::UdpStatus::kOk ? r.size : rdt_rx_.size();
    (void)sensor_.onRequest(std::span<const std::byte>(rdt_rx_.data(), size));
  }
}

void SimLink::deliverCommands(std::int64_t sim_ns) noexcept {
  while (const HeldDatagram* d = fri_in_->pop(sim_ns)) (void)robot_.onDatagram(d->view(), sim_ns);
}

void SimLink::applyTimeFaults(const PlantState& plant, std::int64_t sim_ns) noexcept {
  if (reached(faults_.quality_drop_at_s, sim_ns)) robot_.capQuality(faults_.quality_drop_to);
  if (reached(faults_.commanding_end_at_s, sim_ns)) {
    robot_.stopCommanding(plant);
    faults_.commanding_end_at_s.reset();  // once: the robot does not restart by itself
  }
  if (reached(faults_.ft_status_at_s, sim_ns)) sensor_.setStatus(faults_.ft_status_word);
  if (reached(faults_.ft_freeze_at_s, sim_ns)) sensor_.freeze();
}

SimStep SimLink::step(const PlantState& plant, const fl::Wrench& wrench, std::int64_t sim_ns,
                      std::int64_t wall_deadline_ns, bool stop_on_answer) noexcept {
  SimStep out;
  applyTimeFaults(plant, sim_ns);
  takeRequests();
  // The F/T record of this instant goes out before the monitoring message: a client that reads
  // the sensor when the robot's message arrives then always finds it (loopback delivers at
  // send), so lockstep runs repeat exactly. On the cell the box streams on its own clock.
  if (const std::size_t size = sensor_.produce(wrench, sim_ns, rdt_tx_); size > 0) {
    rdt_out_->push(std::span<const std::byte>(rdt_tx_.data(), size), sim_ns);
    out.record_sent = true;
  }
  sendRdt(sim_ns);
  bool message_tampered = false;  // this period's message lost, held back or damaged
  if (robot_.due(sim_ns)) {
    const fl::FriEncodeResult encoded = robot_.produce(plant, sim_ns, tx_);
    if (encoded.ok()) {
      const std::uint64_t before = tampered(fri_out_->counters());
      fri_out_->push(std::span<const std::byte>(tx_.data(), encoded.size), sim_ns);
      message_tampered = tampered(fri_out_->counters()) != before;
      out.monitoring_sent = true;
    }
  }
  sendFri(sim_ns);
  deliverCommands(sim_ns);  // delayed commands due now

  // A silent robot's client has nothing to answer: lockstep then owes no wait (it only takes
  // what has come), and simulated time runs on at once instead of on wall timeouts.
  const bool nothing_owed = stop_on_answer && fri_out_->silent(sim_ns);
  if (stop_on_answer && message_tampered && !nothing_owed) {
    // Nothing the client could answer for sure; what it does answer (a damaged message that
    // still decodes, an older one released now) is taken next period, whenever it comes.
    out.excused = true;
    out.answered = true;
    return out;
  }
  // Real time: sleep out the period, then take what came. The robot's controller is another
  // machine: a simulator blocked on its socket would instead be woken by every answer inside
  // the firmware's own send (loopback delivers in the sender's system call), and that wake-up,
  // an inter-processor interrupt on a virtual machine, is most of the firmware's measured
  // cycle (p50 37 -> 15 us, p99 79 -> 27 us on the 2-core VM). An answer counts in this
  // period unless its kernel arrival stamp is more than a period after the last message sent,
  // the robot's own measure: this thread waking late neither makes it late nor excuses it.
  if (!stop_on_answer) sleepUntil(wall_deadline_ns);
  const bool waits = stop_on_answer && !nothing_owed;
  const std::int64_t slice = secondsToNsTruncated(config::sim_link::kLockstepPollSlice);
  for (;;) {
    out.answered = !robot_.answerExpected() || nothing_owed || out.excused;
    if (waits && out.answered) break;
    if (waits && client_gone_.load(std::memory_order_relaxed)) break;
    // Lockstep waits in slices, so that a client gone is noticed within one.
    const std::int64_t until = waits ? std::min(wall_deadline_ns, wallNow() + slice) : 0;
    const rt::UdpReceived r = fri_.receiveUntil(rx_, toTimespec(until));
    if (r.status == rt::UdpStatus::kTimeout) {
      if (waits && wallNow() < wall_deadline_ns) continue;
      break;
    }
    if (r.status == rt::UdpStatus::kInterrupted || r.status == rt::UdpStatus::kWrongSource) {
      continue;
    }
    if (r.status == rt::UdpStatus::kError) {
      out.socket_error = true;
      error_ = fri_.errorText();
      break;
    }
    ++out.datagrams;
    // An oversize datagram is cut to the buffer: the decoder then rejects it as malformed.
    const std::size_t size = r.status == rt::UdpStatus::kOversize ? rx_.size() : r.size;
    const bool next_period = !stop_on_answer && r.queued_ns >= 0 &&
                             wallNow() - r.queued_ns - last_fri_send_wall_ns_ > robot_.periodNs();
    const std::uint64_t before = tampered(fri_in_->counters());
    fri_in_->push(std::span<const std::byte>(rx_.data(), size),
                  next_period ? sim_ns + robot_.periodNs() : sim_ns);
    // The client answered and the wire lost, held or damaged it: nothing more is owed.
    if (stop_on_answer && tampered(fri_in_->counters()) != before) out.excused = true;
    deliverCommands(sim_ns);
    if (out.datagrams >= max_drain_ && (!stop_on_answer || nothing_owed)) break;
  }
  out.answered = !robot_.answerExpected() || nothing_owed || out.excused;
  return out;
}

SimLinkSummary SimLink::summary() const noexcept {
  SimLinkSummary s;
  s.fri = robot_.summary();
  s.rdt = sensor_.summary();
  if (fri_out_) s.faults += fri_out_->counters();
  if (fri_in_) s.faults += fri_in_->counters();
  if (rdt_out_) s.faults += rdt_out_->counters();
  s.wrong_source = fri_.counters().wrong_source;
  s.send_errors = send_errors_;
  return s;
}

}  // namespace kuka_sim
