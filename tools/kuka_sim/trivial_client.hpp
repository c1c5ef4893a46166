#pragma once
// The smallest FRI client that keeps a session alive: the firmware's own FriClient answering
// every due monitoring message with a fixed set point (by default the robot's interpolator
// position echoed and a zero torque overlay: in torque mode the arm holds still). For the
// simulator's end-to-end tests and its lockstep benchmark; the product's client is the firmware.

#include <cstdint>

#include "firmware/link/fri_session.hpp"
#include "rt/udp_socket.hpp"

namespace kuka_sim {

class TrivialClient {
 public:
  /// Binds `local` (port 0: ephemeral) and talks to `robot`.
  [[nodiscard]] rt::UdpStatus open(rt::Ipv4Endpoint local, rt::Ipv4Endpoint robot) noexcept {
    firmware::link::FriClientConfig config;
    config.local = local;
    config.robot = robot;
    return client_.open(config);
  }
  /// The robot's endpoint may be learnt after open() (a simulator on an ephemeral port).
  [[nodiscard]] rt::UdpStatus reopen(rt::Ipv4Endpoint robot) noexcept {
    const rt::Ipv4Endpoint local = client_.localEndpoint();
    client_.close();
    return open(local, robot);
  }
  [[nodiscard]] rt::Ipv4Endpoint localEndpoint() const noexcept { return client_.localEndpoint(); }

  /// Waits until deadline_ns [ns, CLOCK_MONOTONIC] for a monitoring message and, unless
  /// `silent`, answers it when an answer is due. Returns what was received.
  firmware::link::FriRxStatus serve(std::int64_t deadline_ns, bool silent = false) noexcept {
    const firmware::link::FriReceived r = client_.receive(deadline_ns);
    if (r.status == firmware::link::FriRxStatus::kMonitoring && !silent &&
        client_.protocol().answerDue()) {
      if (client_.answer(set_point_) != firmware::link::FriTxStatus::kSent) ++send_failures_;
    }
    return r.status;
  }

  void setSetPoint(const firmware::link::FriSetPoint& set_point) noexcept {
    set_point_ = set_point;
  }
  [[nodiscard]] const firmware::link::FriClient& client() const noexcept { return client_; }
  [[nodiscard]] std::uint64_t sendFailures() const noexcept { return send_failures_; }

 private:
  firmware::link::FriClient client_;
  firmware::link::FriSetPoint set_point_{};
  std::uint64_t send_failures_ = 0;
};

}  // namespace kuka_sim
