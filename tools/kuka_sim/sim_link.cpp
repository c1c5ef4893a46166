#include "tools/kuka_sim/sim_link.hpp"

#include <time.h>

#include <cerrno>

#include <span>

namespace kuka_sim {

namespace fl = firmware::link;

namespace {

timespec toTimespec(std::int64_t ns) noexcept {
  return {static_cast<time_t>(ns / kNsPerS), static_cast<long>(ns % kNsPerS)};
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

SimStep SimLink::step(const PlantState& plant, const fl::Wrench& wrench, std::int64_t sim_ns,
                      std::int64_t wall_deadline_ns, bool stop_on_answer) noexcept {
  SimStep out;
  takeRequests();
  // The F/T record of this instant goes out before the monitoring message: a client that reads
  // the sensor when the robot's message arrives then always finds it (loopback delivers at
  // send), so lockstep runs repeat exactly. On the cell the box streams on its own clock.
  if (const std::size_t size = sensor_.produce(wrench, sim_ns, rdt_tx_); size > 0) {
    rdt_out_->push(std::span<const std::byte>(rdt_tx_.data(), size), sim_ns);
    out.record_sent = true;
  }
  sendRdt(sim_ns);
  if (robot_.due(sim_ns)) {
    const fl::FriEncodeResult encoded = robot_.produce(plant, sim_ns, tx_);
    if (encoded.ok()) {
      fri_out_->push(std::span<const std::byte>(tx_.data(), encoded.size), sim_ns);
      out.monitoring_sent = true;
    }
  }
  sendFri(sim_ns);
  deliverCommands(sim_ns);  // delayed commands due now

  // A silent robot's client has nothing to answer: lockstep then owes no wait (it only takes
  // what has come), and simulated time runs on at once instead of on wall timeouts.
  const bool nothing_owed = stop_on_answer && fri_out_->silent(sim_ns);
  // Real time: sleep out the period, then take what came. The robot's controller is another
  // machine: a simulator blocked on its socket would instead be woken by every answer inside
  // the firmware's own send (loopback delivers in the sender's system call), and that wake-up,
  // an inter-processor interrupt on a virtual machine, is most of the firmware's measured
  // cycle (p50 37 -> 15 us, p99 79 -> 27 us on the 2-core VM). An answer counts in this
  // period unless its kernel arrival stamp is more than a period after the last message sent,
  // the robot's own measure: this thread waking late neither makes it late nor excuses it.
  if (!stop_on_answer) sleepUntil(wall_deadline_ns);
  const timespec deadline = toTimespec(nothing_owed || !stop_on_answer ? 0 : wall_deadline_ns);
  for (;;) {
    out.answered = !robot_.answerExpected() || nothing_owed;
    if (stop_on_answer && out.answered && !nothing_owed) break;
    const rt::UdpReceived r = fri_.receiveUntil(rx_, deadline);
    if (r.status == rt::UdpStatus::kTimeout) break;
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
    fri_in_->push(std::span<const std::byte>(rx_.data(), size),
                  next_period ? sim_ns + robot_.periodNs() : sim_ns);
    deliverCommands(sim_ns);
    if (out.datagrams >= max_drain_ && (!stop_on_answer || nothing_owed)) break;
  }
  out.answered = !robot_.answerExpected() || nothing_owed;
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
