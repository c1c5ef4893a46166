#include "rt/udp_socket.hpp"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <netinet/ip.h>
#include <pthread.h>
#include <sys/socket.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "rt/alloc_counter.hpp"

namespace {

using rt::Ipv4Endpoint;
using rt::OptionState;
using rt::UdpSocket;
using rt::UdpSocketConfig;
using rt::UdpStatus;
using namespace std::chrono_literals;

constexpr Ipv4Endpoint kLoopback = *rt::parseIpv4("127.0.0.1", 0);
// Also loopback on Linux (all of 127/8 is local): a second source address without a network.
constexpr Ipv4Endpoint kOtherLoopback = *rt::parseIpv4("127.0.0.2", 0);

constexpr std::size_t kBufferSize = 1500;  // one Ethernet MTU
constexpr std::size_t kPayloadSize = 36;
constexpr std::size_t kSmallBuffer = 8;
constexpr std::size_t kRequiredMinimum = 16;
constexpr std::size_t kShortDatagram = 4;
// Larger than the IPv4 UDP maximum payload (65507 bytes): the kernel refuses it.
constexpr std::size_t kTooLargeForUdp = 70'000;
// Long enough that datagrams already sent arrive on any machine; only reached on failure.
constexpr std::chrono::seconds kGenerousWait{5};
constexpr std::chrono::milliseconds kTimeout{30};
constexpr std::chrono::milliseconds kSenderDelay{20};
constexpr std::chrono::milliseconds kSignalInterval{20};
constexpr std::chrono::milliseconds kShortTimeout{1};
constexpr int kForeignCount = 5;
constexpr int kStampProbes = 1000;  // of kShortTimeout each: a second for the kernel's switch
constexpr int kPriority = 6;        // highest without CAP_NET_ADMIN
constexpr int kTosLowDelay = IPTOS_LOWDELAY;
constexpr int kReceiveBuffer = 1 << 18;  // [bytes]
constexpr int kBusyPollUs = 50;
constexpr std::uint32_t kDropBudget = 2;
constexpr std::byte kSeedAllowed{0x11};
constexpr std::byte kSeedForeign{0x77};

using Buffer = std::array<std::byte, kBufferSize>;
using Payload = std::array<std::byte, kPayloadSize>;

// The parser is constexpr: malformed addresses in a config header fail to compile.
static_assert(rt::parseIpv4("192.168.0.1", 1)->address == 0xC0A80001U);
static_assert(!rt::parseIpv4("256.0.0.1", 0));
static_assert(!rt::parseIpv4("1.2.3", 0));

Payload pattern(std::byte seed) {
  Payload p{};
  for (std::size_t i = 0; i < p.size(); ++i) p[i] = seed ^ static_cast<std::byte>(i);
  return p;
}

UdpSocketConfig on(Ipv4Endpoint local) {
  UdpSocketConfig config;
  config.local = local;
  return config;
}

// Opens or fails the calling test.
void openOrFail(UdpSocket& socket, const UdpSocketConfig& config) {
  ASSERT_EQ(socket.open(config), UdpStatus::kOk) << socket.errorText();
  ASSERT_NE(socket.localEndpoint().port, 0);
}

timespec monotonicAfter(std::chrono::nanoseconds offset) {
  timespec t{};
  clock_gettime(CLOCK_MONOTONIC, &t);
  const auto ns = static_cast<long long>(t.tv_nsec) + offset.count();
  constexpr long long kPerSecond = 1'000'000'000;
  t.tv_sec += static_cast<time_t>(ns / kPerSecond);
  t.tv_nsec = static_cast<long>(ns % kPerSecond);
  return t;
}

bool reached(const timespec& now, const timespec& deadline) {
  return now.tv_sec > deadline.tv_sec ||
         (now.tv_sec == deadline.tv_sec && now.tv_nsec >= deadline.tv_nsec);
}

TEST(UdpEndpoint, ParsesDottedQuadsAndRejectsMalformedText) {
  const auto parsed = rt::parseIpv4("10.0.255.7", 30200);
  ASSERT_TRUE(parsed);
  EXPECT_EQ(parsed->address, 0x0A00FF07U);
  EXPECT_EQ(parsed->port, 30200);
  for (const char* bad :
       {"", "1.2.3.4.5", "1..2.3", "1.2.3.4 ", "a.b.c.d", "1.2.3.1000", "-1.2.3.4"}) {
    EXPECT_FALSE(rt::parseIpv4(bad, 0)) << bad;
  }
}

TEST(UdpSocket, BindsAnEphemeralPortAndReportsIt) {
  UdpSocket socket;
  openOrFail(socket, on(kLoopback));
  EXPECT_TRUE(socket.isOpen());
  EXPECT_EQ(socket.localEndpoint().address, kLoopback.address);
}

TEST(UdpSocket, RoundTripDeliversContentAndSource) {
  UdpSocket receiver;
  UdpSocket sender;
  openOrFail(receiver, on(kLoopback));
  openOrFail(sender, on(kLoopback));
  sender.setPeer(receiver.localEndpoint());
  receiver.setAllowedSource(sender.localEndpoint());

  const Payload sent = pattern(kSeedAllowed);
  ASSERT_EQ(sender.send(sent), UdpStatus::kOk) << sender.errorText();
  Buffer buffer{};
  const rt::UdpReceived got = receiver.receiveFor(buffer, kGenerousWait);
  ASSERT_EQ(got.status, UdpStatus::kOk) << receiver.errorText();
  ASSERT_EQ(got.size, sent.size());
  EXPECT_TRUE(std::equal(sent.begin(), sent.end(), buffer.begin()));
  EXPECT_EQ(got.source, sender.localEndpoint());
  EXPECT_EQ(receiver.counters().received, 1U);
  EXPECT_EQ(sender.counters().sent, 1U);

  // And back, to the source the datagram came from.
  ASSERT_EQ(receiver.sendTo(std::span(buffer).first(got.size), got.source), UdpStatus::kOk);
  Buffer echo{};
  const rt::UdpReceived back = sender.receiveFor(echo, kGenerousWait);
  ASSERT_EQ(back.status, UdpStatus::kOk);
  EXPECT_TRUE(std::equal(sent.begin(), sent.end(), echo.begin()));
}

TEST(UdpSocket, DropsAndCountsForeignDatagramsAndDeliversTheAllowedOneInTheSameWait) {
  UdpSocket receiver;
  UdpSocket allowed;
  UdpSocket other_port;     // right address, wrong port
  UdpSocket other_address;  // wrong address
  openOrFail(receiver, on(kLoopback));
  openOrFail(allowed, on(kLoopback));
  openOrFail(other_port, on(kLoopback));
  openOrFail(other_address, on(kOtherLoopback));
  receiver.setAllowedSource(allowed.localEndpoint());

  const Payload foreign = pattern(kSeedForeign);
  const Payload real = pattern(kSeedAllowed);
  ASSERT_EQ(other_port.sendTo(foreign, receiver.localEndpoint()), UdpStatus::kOk);
  ASSERT_EQ(other_address.sendTo(foreign, receiver.localEndpoint()), UdpStatus::kOk);
  ASSERT_EQ(allowed.sendTo(real, receiver.localEndpoint()), UdpStatus::kOk);

  Buffer buffer{};
  const rt::UdpReceived got = receiver.receiveFor(buffer, kGenerousWait);
  ASSERT_EQ(got.status, UdpStatus::kOk);
  EXPECT_EQ(got.source, allowed.localEndpoint());
  EXPECT_TRUE(std::equal(real.begin(), real.end(), buffer.begin()));
  EXPECT_EQ(receiver.counters().wrong_source, 2U);
  EXPECT_EQ(receiver.counters().received, 1U);
}

TEST(UdpSocket, AllowedDatagramArrivingAfterAForeignFloodIsDeliveredInTheSameWait) {
  UdpSocket receiver;
  UdpSocket allowed;
  UdpSocket foreign;
  openOrFail(receiver, on(kLoopback));
  openOrFail(allowed, on(kLoopback));
  openOrFail(foreign, on(kOtherLoopback));
  receiver.setAllowedSource(allowed.localEndpoint());
  const Ipv4Endpoint destination = receiver.localEndpoint();

  const Payload real = pattern(kSeedAllowed);
  std::thread sender([&] {
    const Payload noise = pattern(kSeedForeign);
    for (int i = 0; i < kForeignCount; ++i) {
      (void)foreign.sendTo(noise, destination);
      std::this_thread::sleep_for(kSenderDelay / kForeignCount);
    }
    (void)allowed.sendTo(real, destination);
  });
  Buffer buffer{};
  const rt::UdpReceived got = receiver.receiveFor(buffer, kGenerousWait);
  sender.join();
  ASSERT_EQ(got.status, UdpStatus::kOk);
  EXPECT_EQ(got.source, allowed.localEndpoint());
  EXPECT_TRUE(std::equal(real.begin(), real.end(), buffer.begin()));
  EXPECT_EQ(receiver.counters().wrong_source, static_cast<std::uint64_t>(kForeignCount));
  EXPECT_EQ(foreign.counters().sent, static_cast<std::uint64_t>(kForeignCount));
}

TEST(UdpSocket, AllowedAddressWithoutPortAcceptsAnyPortOfThatAddress) {
  UdpSocket receiver;
  UdpSocket first;
  UdpSocket second;
  UdpSocket elsewhere;
  openOrFail(receiver, on(kLoopback));
  openOrFail(first, on(kLoopback));
  openOrFail(second, on(kLoopback));
  openOrFail(elsewhere, on(kOtherLoopback));
  receiver.setAllowedSource(kLoopback);  // port 0: any

  const Payload p = pattern(kSeedAllowed);
  ASSERT_EQ(elsewhere.sendTo(p, receiver.localEndpoint()), UdpStatus::kOk);
  ASSERT_EQ(first.sendTo(p, receiver.localEndpoint()), UdpStatus::kOk);
  ASSERT_EQ(second.sendTo(p, receiver.localEndpoint()), UdpStatus::kOk);
  Buffer buffer{};
  EXPECT_EQ(receiver.receiveFor(buffer, kGenerousWait).source, first.localEndpoint());
  EXPECT_EQ(receiver.receiveFor(buffer, kGenerousWait).source, second.localEndpoint());
  EXPECT_EQ(receiver.counters().wrong_source, 1U);
  EXPECT_EQ(receiver.counters().received, 2U);
}

TEST(UdpSocket, NonBlockingReceiveGivesUpAfterTheDropBudgetAndResumesOnTheNextCall) {
  UdpSocket receiver;
  UdpSocket allowed;
  UdpSocket foreign;
  UdpSocketConfig config = on(kLoopback);
  config.max_drops_per_call = kDropBudget;
  openOrFail(receiver, config);
  openOrFail(allowed, on(kLoopback));
  openOrFail(foreign, on(kOtherLoopback));
  receiver.setAllowedSource(allowed.localEndpoint());

  const Payload p = pattern(kSeedAllowed);
  for (std::uint32_t i = 0; i < kDropBudget + 1; ++i) {
    ASSERT_EQ(foreign.sendTo(p, receiver.localEndpoint()), UdpStatus::kOk);
  }
  ASSERT_EQ(allowed.sendTo(p, receiver.localEndpoint()), UdpStatus::kOk);
  // Loopback delivers during sendto: everything is queued now.
  Buffer buffer{};
  const rt::UdpReceived first = receiver.tryReceive(buffer);
  EXPECT_EQ(first.status, UdpStatus::kWrongSource);
  EXPECT_EQ(receiver.counters().wrong_source, kDropBudget);
  const rt::UdpReceived second = receiver.receiveFor(buffer, kGenerousWait);
  EXPECT_EQ(second.status, UdpStatus::kOk);
  EXPECT_EQ(second.source, allowed.localEndpoint());
  EXPECT_EQ(receiver.counters().wrong_source, kDropBudget + 1);
}

TEST(UdpSocket, ReportsAndCountsAnOversizeDatagramAndKeepsReceiving) {
  UdpSocket receiver;
  UdpSocket sender;
  openOrFail(receiver, on(kLoopback));
  openOrFail(sender, on(kLoopback));
  const Payload big = pattern(kSeedAllowed);
  ASSERT_EQ(sender.sendTo(big, receiver.localEndpoint()), UdpStatus::kOk);
  ASSERT_EQ(sender.sendTo(std::span(big).first(kSmallBuffer), receiver.localEndpoint()),
            UdpStatus::kOk);

  std::array<std::byte, kSmallBuffer> small{};
  const rt::UdpReceived got = receiver.receiveFor(small, kGenerousWait);
  EXPECT_EQ(got.status, UdpStatus::kOversize);
  EXPECT_EQ(got.size, big.size());  // the full length, not what fitted
  EXPECT_TRUE(std::equal(small.begin(), small.end(), big.begin()));
  EXPECT_EQ(receiver.counters().oversize, 1U);
  EXPECT_EQ(receiver.counters().received, 0U);

  const rt::UdpReceived fits = receiver.receiveFor(small, kGenerousWait);
  EXPECT_EQ(fits.status, UdpStatus::kOk);
  EXPECT_EQ(fits.size, kSmallBuffer);
}

TEST(UdpSocket, ReportsAndCountsADatagramShorterThanTheRequiredMinimum) {
  UdpSocket receiver;
  UdpSocket sender;
  openOrFail(receiver, on(kLoopback));
  openOrFail(sender, on(kLoopback));
  const Payload p = pattern(kSeedAllowed);
  ASSERT_EQ(sender.sendTo(std::span(p).first(kShortDatagram), receiver.localEndpoint()),
            UdpStatus::kOk);
  ASSERT_EQ(sender.sendTo(std::span(p).first(kRequiredMinimum), receiver.localEndpoint()),
            UdpStatus::kOk);

  Buffer buffer{};
  const rt::UdpReceived shortened = receiver.receiveFor(buffer, kGenerousWait, kRequiredMinimum);
  EXPECT_EQ(shortened.status, UdpStatus::kTruncated);
  EXPECT_EQ(shortened.size, kShortDatagram);
  EXPECT_EQ(receiver.counters().truncated, 1U);
  const rt::UdpReceived exact = receiver.receiveFor(buffer, kGenerousWait, kRequiredMinimum);
  EXPECT_EQ(exact.status, UdpStatus::kOk);
  EXPECT_EQ(exact.size, kRequiredMinimum);
}

TEST(UdpSocket, ReceiveForReturnsTimeoutNotBeforeTheTimeout) {
  UdpSocket receiver;
  openOrFail(receiver, on(kLoopback));
  Buffer buffer{};
  const auto start = std::chrono::steady_clock::now();
  const rt::UdpReceived got = receiver.receiveFor(buffer, kTimeout);
  const auto elapsed = std::chrono::steady_clock::now() - start;
  EXPECT_EQ(got.status, UdpStatus::kTimeout);
  EXPECT_GE(elapsed, kTimeout);
  EXPECT_EQ(receiver.counters().timeouts, 1U);
}

TEST(UdpSocket, ReceiveUntilReturnsTimeoutNotBeforeTheAbsoluteDeadline) {
  UdpSocket receiver;
  openOrFail(receiver, on(kLoopback));
  Buffer buffer{};
  const timespec deadline = monotonicAfter(kTimeout);
  const rt::UdpReceived got = receiver.receiveUntil(buffer, deadline);
  timespec now{};
  clock_gettime(CLOCK_MONOTONIC, &now);
  EXPECT_EQ(got.status, UdpStatus::kTimeout);
  EXPECT_TRUE(reached(now, deadline));
}

TEST(UdpSocket, TryReceiveReturnsAtOnceWhenNothingIsQueued) {
  UdpSocket receiver;
  openOrFail(receiver, on(kLoopback));
  Buffer buffer{};
  const auto start = std::chrono::steady_clock::now();
  const rt::UdpReceived got = receiver.tryReceive(buffer);
  EXPECT_LT(std::chrono::steady_clock::now() - start, kGenerousWait);  // i.e. it did not wait
  EXPECT_EQ(got.status, UdpStatus::kWouldBlock);
  EXPECT_EQ(got.size, 0U);
  EXPECT_EQ(receiver.counters().timeouts, 0U);
}

TEST(UdpSocket, ASignalDuringTheWaitReturnsInterrupted) {
  struct sigaction action {};
  action.sa_handler = [](int) {};
  sigemptyset(&action.sa_mask);
  struct sigaction previous {};
  ASSERT_EQ(sigaction(SIGUSR1, &action, &previous), 0);

  UdpSocket receiver;
  openOrFail(receiver, on(kLoopback));
  const pthread_t waiter = pthread_self();
  std::atomic<bool> done{false};
  // Signals until the wait ends, so one surely lands inside ppoll().
  std::thread signaller([&] {
    while (!done.load()) {
      std::this_thread::sleep_for(kSignalInterval);
      pthread_kill(waiter, SIGUSR1);
    }
  });
  Buffer buffer{};
  const rt::UdpReceived got = receiver.receiveFor(buffer, kGenerousWait);
  done.store(true);
  signaller.join();
  sigaction(SIGUSR1, &previous, nullptr);
  EXPECT_EQ(got.status, UdpStatus::kInterrupted);
  EXPECT_EQ(receiver.counters().interrupted, 1U);
}

TEST(UdpSocket, KernelStampsTellHowLongADatagramWaitedQueued) {
  UdpSocket stamped;
  UdpSocket plain;
  UdpSocket sender;
  UdpSocketConfig config = on(kLoopback);
  config.options.receive_timestamps = true;
  openOrFail(stamped, config);
  openOrFail(plain, on(kLoopback));
  openOrFail(sender, on(kLoopback));
  EXPECT_EQ(stamped.optionReport().receive_timestamps.state, OptionState::kApplied);
  const Payload sent = pattern(kSeedAllowed);
  Buffer buffer{};
  // Linux switches arrival stamping on from a work queue shortly after the first socket asks
  // (until then recvmsg stamps on reading, a wait of ~0): probe until the stamps are live.
  bool live = false;
  for (int probe = 0; probe < kStampProbes && !live; ++probe) {
    ASSERT_EQ(sender.sendTo(sent, stamped.localEndpoint()), UdpStatus::kOk);
    std::this_thread::sleep_for(kShortTimeout);
    const rt::UdpReceived r = stamped.receiveFor(buffer, kGenerousWait);
    ASSERT_EQ(r.status, UdpStatus::kOk);
    live = r.queued_ns >= std::chrono::nanoseconds(kShortTimeout).count();
  }
  ASSERT_TRUE(live) << "the kernel never stamped an arrival";
  ASSERT_EQ(sender.sendTo(sent, stamped.localEndpoint()), UdpStatus::kOk);
  ASSERT_EQ(sender.sendTo(sent, plain.localEndpoint()), UdpStatus::kOk);
  // Left queued for at least kSenderDelay: the stamp was taken on arrival, before the sleep.
  std::this_thread::sleep_for(kSenderDelay);
  const rt::UdpReceived got = stamped.receiveFor(buffer, kGenerousWait);
  ASSERT_EQ(got.status, UdpStatus::kOk);
  EXPECT_GE(got.queued_ns, std::chrono::nanoseconds(kSenderDelay).count());
  // Received at once after arriving: a wait far below the one above.
  ASSERT_EQ(sender.sendTo(sent, stamped.localEndpoint()), UdpStatus::kOk);
  const rt::UdpReceived next = stamped.receiveFor(buffer, kGenerousWait);
  ASSERT_EQ(next.status, UdpStatus::kOk);
  EXPECT_GE(next.queued_ns, 0);
  EXPECT_LT(next.queued_ns, got.queued_ns);
  // Without the option there is no stamp.
  const rt::UdpReceived unstamped = plain.receiveFor(buffer, kGenerousWait);
  ASSERT_EQ(unstamped.status, UdpStatus::kOk);
  EXPECT_EQ(unstamped.queued_ns, -1);
}

TEST(UdpSocket, SpinWaitDeliversWhatArrivesAndTimesOutNotBeforeTheDeadline) {
  UdpSocket spinning;
  UdpSocket sender;
  UdpSocketConfig config = on(kLoopback);
  config.options.spin_wait = true;
  openOrFail(spinning, config);
  openOrFail(sender, on(kLoopback));
  Buffer buffer{};
  const timespec deadline = monotonicAfter(kTimeout);
  EXPECT_EQ(spinning.receiveUntil(buffer, deadline).status, UdpStatus::kTimeout);
  timespec now{};
  clock_gettime(CLOCK_MONOTONIC, &now);
  EXPECT_TRUE(reached(now, deadline));
  const Payload sent = pattern(kSeedAllowed);
  std::thread later([&] {
    std::this_thread::sleep_for(kSenderDelay);
    EXPECT_EQ(sender.sendTo(sent, spinning.localEndpoint()), UdpStatus::kOk);
  });
  const rt::UdpReceived got = spinning.receiveFor(buffer, kGenerousWait);
  later.join();
  ASSERT_EQ(got.status, UdpStatus::kOk);
  EXPECT_TRUE(std::equal(sent.begin(), sent.end(), buffer.begin()));
}

TEST(UdpSocket, BindingAPortInUseFailsWithErrnoText) {
  UdpSocket first;
  openOrFail(first, on(kLoopback));
  UdpSocket second;
  EXPECT_EQ(second.open(on(first.localEndpoint())), UdpStatus::kError);
  EXPECT_FALSE(second.isOpen());
  EXPECT_EQ(second.lastErrno(), EADDRINUSE);
  const std::string text = second.errorText();
  EXPECT_NE(text.find("bind 127.0.0.1:" + std::to_string(first.localEndpoint().port)),
            std::string::npos)
      << text;
  EXPECT_NE(text.find(std::strerror(EADDRINUSE)), std::string::npos) << text;
}

TEST(UdpSocket, ReuseAddressLetsTwoSocketsShareAPort) {
  UdpSocketConfig config = on(kLoopback);
  config.options.reuse_address = true;
  UdpSocket first;
  openOrFail(first, config);
  EXPECT_EQ(first.optionReport().reuse_address.state, OptionState::kApplied);
  config.local = first.localEndpoint();
  UdpSocket second;
  EXPECT_EQ(second.open(config), UdpStatus::kOk) << second.errorText();
  EXPECT_EQ(second.localEndpoint(), first.localEndpoint());
}

int intOption(int fd, int level, int name) {
  int value = 0;
  socklen_t length = sizeof(value);
  EXPECT_EQ(getsockopt(fd, level, name, &value, &length), 0);
  return value;
}

TEST(UdpSocket, AppliesRequestedOptionsAndReportsEach) {
  UdpSocketConfig config = on(kLoopback);
  config.options.priority = kPriority;
  config.options.tos = kTosLowDelay;
  config.options.receive_buffer_bytes = kReceiveBuffer;
  config.options.busy_poll_us = kBusyPollUs;
  UdpSocket socket;
  openOrFail(socket, config);
  const rt::UdpOptionReport& report = socket.optionReport();
  EXPECT_EQ(report.reuse_address.state, OptionState::kNotRequested);
  ASSERT_EQ(report.priority.state, OptionState::kApplied) << report.priority.reason.str();
  EXPECT_EQ(intOption(socket.fd(), SOL_SOCKET, SO_PRIORITY), kPriority);
  ASSERT_EQ(report.tos.state, OptionState::kApplied) << report.tos.reason.str();
  EXPECT_EQ(intOption(socket.fd(), IPPROTO_IP, IP_TOS), kTosLowDelay);
  ASSERT_EQ(report.receive_buffer.state, OptionState::kApplied);
  EXPECT_EQ(report.receive_buffer_bytes, intOption(socket.fd(), SOL_SOCKET, SO_RCVBUF));
  // Raising busy-poll needs CAP_NET_ADMIN and a kernel with it: either outcome, but reported.
  const rt::OptionOutcome& busy = report.busy_poll;
  if (busy.state == OptionState::kApplied) {
    EXPECT_EQ(intOption(socket.fd(), SOL_SOCKET, SO_BUSY_POLL), kBusyPollUs);
  } else {
    EXPECT_NE(busy.state, OptionState::kNotRequested);
    EXPECT_FALSE(busy.reason.empty());
  }
}

TEST(UdpSocket, ReportsARefusedOptionWithErrnoTextWithoutFailingOpen) {
  UdpSocketConfig config = on(kLoopback);
  config.options.busy_poll_us = -1;  // the kernel refuses negative values with EINVAL
  UdpSocket socket;
  openOrFail(socket, config);
  const rt::OptionOutcome& busy = socket.optionReport().busy_poll;
  ASSERT_EQ(busy.state, OptionState::kFailed);
  EXPECT_EQ(busy.reason.error(), EINVAL);
  const std::string text = busy.reason.str();
  EXPECT_NE(text.find("SO_BUSY_POLL"), std::string::npos) << text;
  EXPECT_NE(text.find(std::strerror(EINVAL)), std::string::npos) << text;
}

TEST(UdpSocket, FailedSendsAreReportedAndCounted) {
  UdpSocket sender;
  UdpSocket receiver;
  openOrFail(sender, on(kLoopback));
  openOrFail(receiver, on(kLoopback));
  const Payload p = pattern(kSeedAllowed);
  EXPECT_EQ(sender.send(p), UdpStatus::kError);  // no peer
  EXPECT_EQ(sender.lastErrno(), EDESTADDRREQ);

  const std::vector<std::byte> huge(kTooLargeForUdp);
  EXPECT_EQ(sender.sendTo(huge, receiver.localEndpoint()), UdpStatus::kError);
  EXPECT_EQ(sender.lastErrno(), EMSGSIZE);
  EXPECT_NE(std::string(sender.errorText()).find(std::strerror(EMSGSIZE)), std::string::npos);
  EXPECT_EQ(sender.counters().send_errors, 2U);
  EXPECT_EQ(sender.counters().sent, 0U);
}

TEST(UdpSocket, ClosedSocketReportsErrorsInsteadOfTouchingAnFd) {
  UdpSocket socket;
  Buffer buffer{};
  EXPECT_FALSE(socket.isOpen());
  EXPECT_EQ(socket.tryReceive(buffer).status, UdpStatus::kError);
  EXPECT_EQ(socket.lastErrno(), EBADF);
  EXPECT_EQ(socket.sendTo(buffer, kLoopback), UdpStatus::kError);
  EXPECT_EQ(socket.counters().receive_errors, 1U);
  EXPECT_EQ(socket.counters().send_errors, 1U);
}

TEST(UdpSocket, MoveTransfersTheDescriptorAndDestructionClosesIt) {
  int fd = -1;
  Ipv4Endpoint local{};
  {
    UdpSocket original;
    openOrFail(original, on(kLoopback));
    fd = original.fd();
    local = original.localEndpoint();
    UdpSocket moved(std::move(original));
    EXPECT_FALSE(original.isOpen());  // NOLINT(bugprone-use-after-move): checking moved-from
    EXPECT_EQ(moved.fd(), fd);
    EXPECT_EQ(moved.localEndpoint(), local);
    UdpSocket assigned;
    assigned = std::move(moved);
    EXPECT_EQ(assigned.fd(), fd);
    EXPECT_GE(fcntl(fd, F_GETFD), 0);
  }
  EXPECT_EQ(fcntl(fd, F_GETFD), -1);
  EXPECT_EQ(errno, EBADF);
  // The port is free again.
  UdpSocket again;
  EXPECT_EQ(again.open(on(local)), UdpStatus::kOk) << again.errorText();
}

TEST(UdpSocket, SendAndReceiveDoNotAllocate) {
  UdpSocket receiver;
  UdpSocket sender;
  UdpSocket foreign;
  openOrFail(receiver, on(kLoopback));
  openOrFail(sender, on(kLoopback));
  openOrFail(foreign, on(kOtherLoopback));
  sender.setPeer(receiver.localEndpoint());
  receiver.setAllowedSource(sender.localEndpoint());
  const Payload p = pattern(kSeedAllowed);
  Buffer buffer{};
  std::array<std::byte, kSmallBuffer> small{};

  constexpr std::array kExpected{UdpStatus::kOk,      UdpStatus::kOk,       UdpStatus::kOk,
                                 UdpStatus::kOk,      UdpStatus::kOversize, UdpStatus::kWouldBlock,
                                 UdpStatus::kTimeout, UdpStatus::kError};
  std::array<UdpStatus, kExpected.size()> statuses{};
  std::uint64_t allocations = 0;
  {
    rt::AllocationScope scope;
    statuses[0] = sender.send(p);
    statuses[1] = foreign.sendTo(p, receiver.localEndpoint());
    statuses[2] = sender.send(p);
    statuses[3] = receiver.receiveFor(buffer, kGenerousWait).status;  // drops foreign first
    statuses[4] = receiver.receiveFor(small, kGenerousWait).status;   // oversize
    statuses[5] = receiver.tryReceive(buffer).status;                 // nothing queued
    statuses[6] = receiver.receiveFor(buffer, kShortTimeout).status;  // timeout
    statuses[7] = sender.sendTo(p, Ipv4Endpoint{});                   // error path: errno text
    allocations = scope.count();
  }
  EXPECT_EQ(allocations, 0U);
  EXPECT_EQ(statuses, kExpected);
  EXPECT_EQ(receiver.counters().wrong_source, 1U);
}

}  // namespace

TEST(Ipv4Endpoint, ParsesAddressAndPortAndFormatsThemBack) {
  static_assert(rt::parseEndpoint("192.170.10.2:30200", 1)->port == 30200);
  const auto with_port = rt::parseEndpoint("127.0.0.2:49152", 7);
  ASSERT_TRUE(with_port.has_value());
  EXPECT_EQ(with_port->port, 49152);
  EXPECT_EQ(with_port->address, rt::parseIpv4("127.0.0.2", 0)->address);
  EXPECT_EQ(rt::formatEndpoint(*with_port), "127.0.0.2:49152");
  const auto without_port = rt::parseEndpoint("10.0.0.1", 30200);
  ASSERT_TRUE(without_port.has_value());
  EXPECT_EQ(rt::formatEndpoint(*without_port), "10.0.0.1:30200");
  EXPECT_EQ(rt::formatEndpoint(*rt::parseEndpoint("0.0.0.0:0", 5)), "0.0.0.0:0");
  for (const char* bad : {"1.2.3.4:", "1.2.3.4:65536", "1.2.3.4:8a", "1.2.3:80", ":80",
                          "1.2.3.4:123456", "256.1.1.1:1"}) {
    EXPECT_FALSE(rt::parseEndpoint(bad, 1).has_value()) << bad;
  }
}
