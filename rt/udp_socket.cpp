#include "rt/udp_socket.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <netinet/ip.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <utility>

namespace rt {
namespace {

constexpr std::int64_t kNsPerSecond = 1'000'000'000;

/// [ns] since the SO_TIMESTAMPNS stamp of a received message (CLOCK_REALTIME); -1 without one.
std::int64_t queuedFor(msghdr& message) noexcept {
  for (cmsghdr* c = CMSG_FIRSTHDR(&message); c != nullptr; c = CMSG_NXTHDR(&message, c)) {
    if (c->cmsg_level != SOL_SOCKET || c->cmsg_type != SCM_TIMESTAMPNS) continue;
    timespec stamp{};
    std::memcpy(&stamp, CMSG_DATA(c), sizeof(stamp));
    timespec now{};
    if (::clock_gettime(CLOCK_REALTIME, &now) != 0) return -1;
    const std::int64_t queued =
        (now.tv_sec - stamp.tv_sec) * kNsPerSecond + (now.tv_nsec - stamp.tv_nsec);
    return queued >= 0 ? queued : 0;  // a clock step backwards is not a negative wait
  }
  return -1;
}

constexpr long kNanosecondsPerSecond = 1'000'000'000;
// Room for "setsockopt(SO_RCVBUF = -2147483648)" or "sendto 255.255.255.255:65535".
constexpr std::size_t kContextCapacity = 64;
using Context = std::array<char, kContextCapacity>;

// glibc with _GNU_SOURCE gives the GNU strerror_r (returns the text, maybe a static string);
// other libcs give the XSI one (returns 0 and fills the buffer). Overloads accept either.
[[maybe_unused]] const char* strerrorText(int rc, const char* buffer) noexcept {
  return rc == 0 ? buffer : "unknown error";
}
[[maybe_unused]] const char* strerrorText(const char* text, const char* /*buffer*/) noexcept {
  return text;
}

constexpr int kShift3 = 24;
constexpr int kShift2 = 16;
constexpr int kShift1 = 8;
constexpr std::uint32_t kOctetMask = 0xFFU;

Context describeEndpoint(const char* what, const Ipv4Endpoint& endpoint) noexcept {
  Context context{};
  const std::uint32_t a = endpoint.address;
  std::snprintf(context.data(), context.size(), "%s %u.%u.%u.%u:%u", what,
                (a >> kShift3) & kOctetMask, (a >> kShift2) & kOctetMask,
                (a >> kShift1) & kOctetMask, a & kOctetMask, unsigned{endpoint.port});
  return context;
}

sockaddr_in toSockaddr(const Ipv4Endpoint& endpoint) noexcept {
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(endpoint.address);
  address.sin_port = htons(endpoint.port);
  return address;
}

Ipv4Endpoint toEndpoint(const sockaddr_in& address) noexcept {
  return {ntohl(address.sin_addr.s_addr), ntohs(address.sin_port)};
}

timespec monotonicNow() noexcept {
  timespec now{};
  ::clock_gettime(CLOCK_MONOTONIC, &now);
  return now;
}

bool reached(const timespec& now, const timespec& deadline) noexcept {
  return now.tv_sec > deadline.tv_sec ||
         (now.tv_sec == deadline.tv_sec && now.tv_nsec >= deadline.tv_nsec);
}

// later - earlier, for later > earlier.
timespec difference(const timespec& later, const timespec& earlier) noexcept {
  timespec d{later.tv_sec - earlier.tv_sec, later.tv_nsec - earlier.tv_nsec};
  if (d.tv_nsec < 0) {
    d.tv_nsec += kNanosecondsPerSecond;
    --d.tv_sec;
  }
  return d;
}

timespec after(const timespec& start, std::chrono::nanoseconds offset) noexcept {
  const auto total = offset.count();
  timespec t{start.tv_sec + static_cast<time_t>(total / kNanosecondsPerSecond),
             start.tv_nsec + static_cast<long>(total % kNanosecondsPerSecond)};
  if (t.tv_nsec >= kNanosecondsPerSecond) {
    t.tv_nsec -= kNanosecondsPerSecond;
    ++t.tv_sec;
  } else if (t.tv_nsec < 0) {
    t.tv_nsec += kNanosecondsPerSecond;
    --t.tv_sec;
  }
  return t;
}

void setIntOption(int fd, int level, int name, const char* label, std::optional<int> value,
                  OptionOutcome& outcome) noexcept {
  if (!value) return;
  const int v = *value;
  if (::setsockopt(fd, level, name, &v, sizeof(v)) == 0) {
    outcome.state = OptionState::kApplied;
    return;
  }
  const int error = errno;
  Context context{};
  std::snprintf(context.data(), context.size(), "setsockopt(%s = %d)", label, v);
  outcome.state = OptionState::kFailed;
  outcome.reason.set(error, context.data());
}

}  // namespace

const char* toString(UdpStatus status) noexcept {
  switch (status) {
    case UdpStatus::kOk:
      return "ok";
    case UdpStatus::kWouldBlock:
      return "would block";
    case UdpStatus::kTimeout:
      return "timeout";
    case UdpStatus::kWrongSource:
      return "wrong source";
    case UdpStatus::kOversize:
      return "oversize";
    case UdpStatus::kTruncated:
      return "truncated";
    case UdpStatus::kInterrupted:
      return "interrupted";
    case UdpStatus::kPartialSend:
      return "partial send";
    case UdpStatus::kError:
      return "error";
  }
  return "unknown";
}

void ErrorText::set(int error, const char* context) noexcept {
  error_ = error;
  std::array<char, kCapacity> scratch{};
  const char* reason =
      strerrorText(::strerror_r(error, scratch.data(), scratch.size()), scratch.data());
  std::snprintf(text_.data(), text_.size(), "%s: %s", context, reason);
}

UdpSocket::~UdpSocket() { close(); }

UdpSocket::UdpSocket(UdpSocket&& other) noexcept
    : fd_(std::exchange(other.fd_, -1)),
      local_(other.local_),
      peer_(other.peer_),
      allowed_source_(other.allowed_source_),
      max_drops_per_call_(other.max_drops_per_call_),
      spin_wait_(other.spin_wait_),
      counters_(other.counters_),
      report_(other.report_),
      error_(other.error_) {}

UdpSocket& UdpSocket::operator=(UdpSocket&& other) noexcept {
  if (this != &other) {
    close();
    fd_ = std::exchange(other.fd_, -1);
    local_ = other.local_;
    peer_ = other.peer_;
    allowed_source_ = other.allowed_source_;
    max_drops_per_call_ = other.max_drops_per_call_;
    spin_wait_ = other.spin_wait_;
    counters_ = other.counters_;
    report_ = other.report_;
    error_ = other.error_;
  }
  return *this;
}

void UdpSocket::close() noexcept {
  if (fd_ >= 0) {
    ::close(fd_);  // a UDP close cannot lose data worth reporting
    fd_ = -1;
  }
}

UdpStatus UdpSocket::open(const UdpSocketConfig& config) noexcept {
  close();
  local_ = {};
  peer_ = config.peer;
  allowed_source_ = config.allowed_source;
  max_drops_per_call_ = config.max_drops_per_call;
  spin_wait_ = config.options.spin_wait;
  counters_ = {};
  report_ = {};
  error_.clear();

  // Non-blocking descriptor: a send never blocks the caller; receives wait only in ppoll().
  const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd < 0) {
    error_.set(errno, "socket(AF_INET, SOCK_DGRAM)");
    return UdpStatus::kError;
  }
  fd_ = fd;
  applyOptions(config.options);

  const sockaddr_in address = toSockaddr(config.local);
  // POSIX sockets API: sockaddr_in is passed as the generic sockaddr.
  // NOLINTNEXTLINE(cppcoreguidelines-pro-type-reinterpret-cast)
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&address), sizeof(address)) != 0) {
    error_.set(errno, describeEndpoint("bind", config.local).data());
    close();
    return UdpStatus::kError;
  }
  sockaddr_in bound{};
  socklen_t length = sizeof(bound);
  // NOLINTNEXTLINE(cppcoreguidelines-pro-type-reinterpret-cast)
  if (::getsockname(fd_, reinterpret_cast<sockaddr*>(&bound), &length) != 0) {
    error_.set(errno, "getsockname");
    close();
    return UdpStatus::kError;
  }
  local_ = toEndpoint(bound);
  return UdpStatus::kOk;
}

void UdpSocket::applyOptions(const UdpOptions& options) noexcept {
  if (options.reuse_address) {
    setIntOption(fd_, SOL_SOCKET, SO_REUSEADDR, "SO_REUSEADDR", 1, report_.reuse_address);
  }
  setIntOption(fd_, SOL_SOCKET, SO_PRIORITY, "SO_PRIORITY", options.priority, report_.priority);
#ifdef SO_BUSY_POLL
  setIntOption(fd_, SOL_SOCKET, SO_BUSY_POLL, "SO_BUSY_POLL", options.busy_poll_us,
               report_.busy_poll);
#else
  if (options.busy_poll_us) report_.busy_poll.state = OptionState::kUnsupported;
#endif
  setIntOption(fd_, IPPROTO_IP, IP_TOS, "IP_TOS", options.tos, report_.tos);
  setIntOption(fd_, SOL_SOCKET, SO_RCVBUF, "SO_RCVBUF", options.receive_buffer_bytes,
               report_.receive_buffer);
  if (options.receive_timestamps) {
    setIntOption(fd_, SOL_SOCKET, SO_TIMESTAMPNS, "SO_TIMESTAMPNS", 1, report_.receive_timestamps);
  }
  // The kernel doubles the request and clamps it to net.core.rmem_max: report what it kept.
  int effective = 0;
  socklen_t length = sizeof(effective);
  if (::getsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &effective, &length) == 0) {
    report_.receive_buffer_bytes = effective;
  }
}

bool UdpSocket::accepts(const Ipv4Endpoint& source) const noexcept {
  if (!allowed_source_) return true;
  const Ipv4Endpoint& allowed = *allowed_source_;
  return (allowed.address == 0 || allowed.address == source.address) &&
         (allowed.port == 0 || allowed.port == source.port);
}

UdpReceived UdpSocket::receiveFailed(int error, const char* context) noexcept {
  ++counters_.receive_errors;
  error_.set(error, context);
  return {UdpStatus::kError, 0, {}};
}

UdpReceived UdpSocket::tryReceive(std::span<std::byte> buffer, std::size_t min_size) noexcept {
  return receive(buffer, min_size, nullptr);
}

UdpReceived UdpSocket::receiveUntil(std::span<std::byte> buffer, const timespec& deadline,
                                    std::size_t min_size) noexcept {
  return receive(buffer, min_size, &deadline);
}

UdpReceived UdpSocket::receiveFor(std::span<std::byte> buffer, std::chrono::nanoseconds timeout,
                                  std::size_t min_size) noexcept {
  const timespec deadline = after(monotonicNow(), timeout);
  return receive(buffer, min_size, &deadline);
}

// Deadline by ppoll(): nanosecond resolution on an hrtimer (no slack for SCHED_FIFO threads),
// no allocation, and the remaining time is recomputed from the absolute deadline on every wait,
// so drops and wake-ups never stretch it. SO_RCVTIMEO rounds to jiffies and costs a setsockopt
// per change; recvmmsg's timeout is only checked after a datagram arrives (man recvmmsg, BUGS).
UdpReceived UdpSocket::receive(std::span<std::byte> buffer, std::size_t min_size,
                               const timespec* deadline) noexcept {
  if (fd_ < 0) return receiveFailed(EBADF, "receive on a closed socket");
  std::uint32_t drops = 0;
  for (;;) {
    sockaddr_in from{};
    iovec chunk{buffer.data(), buffer.size()};
    msghdr message{};
    message.msg_name = &from;
    message.msg_namelen = sizeof(from);
    message.msg_iov = &chunk;
    message.msg_iovlen = 1;
    // Room for the SO_TIMESTAMPNS stamp (the only control message this socket asks for).
    alignas(cmsghdr) std::array<unsigned char, CMSG_SPACE(sizeof(timespec))> control{};
    message.msg_control = control.data();
    message.msg_controllen = control.size();
    // MSG_TRUNC: the return value is the full datagram length even when it did not fit.
    const ssize_t length = ::recvmsg(fd_, &message, MSG_DONTWAIT | MSG_TRUNC);
    if (length >= 0) {
      UdpReceived got{UdpStatus::kOk, static_cast<std::size_t>(length), toEndpoint(from)};
      got.queued_ns = queuedFor(message);
      if (!accepts(got.source)) {
        ++counters_.wrong_source;
        ++drops;
        // Keep draining until the deadline; past it (or when non-blocking) a bounded number,
        // so that a flood costs the caller at most max_drops_per_call_ reads.
        if (drops >= max_drops_per_call_ &&
            (deadline == nullptr || reached(monotonicNow(), *deadline))) {
          got.status = UdpStatus::kWrongSource;
          return got;
        }
        continue;
      }
      if ((message.msg_flags & MSG_TRUNC) != 0) {
        ++counters_.oversize;
        got.status = UdpStatus::kOversize;
      } else if (got.size < min_size) {
        ++counters_.truncated;
        got.status = UdpStatus::kTruncated;
      } else {
        ++counters_.received;
      }
      return got;
    }
    const int error = errno;
    if (error == EINTR) {
      ++counters_.interrupted;
      return {UdpStatus::kInterrupted, 0, {}};
    }
    if (error != EAGAIN) return receiveFailed(error, "recvmsg");
    if (deadline == nullptr) return {UdpStatus::kWouldBlock, 0, {}};

    const timespec now = monotonicNow();
    if (reached(now, *deadline)) {
      ++counters_.timeouts;
      return {UdpStatus::kTimeout, 0, {}};
    }
    if (spin_wait_) continue;  // read again at once: the CPU stays awake
    const timespec left = difference(*deadline, now);
    pollfd readable{fd_, POLLIN, 0};
    if (::ppoll(&readable, 1, &left, nullptr) < 0) {
      const int poll_error = errno;
      if (poll_error == EINTR) {
        ++counters_.interrupted;
        return {UdpStatus::kInterrupted, 0, {}};
      }
      return receiveFailed(poll_error, "ppoll");
    }
    // Ready or timed out: the next recvmsg and clock check decide.
  }
}

UdpStatus UdpSocket::send(std::span<const std::byte> datagram) noexcept {
  if (!peer_) {
    ++counters_.send_errors;
    error_.set(EDESTADDRREQ, "send without a peer");
    return UdpStatus::kError;
  }
  return sendTo(datagram, *peer_);
}

UdpStatus UdpSocket::sendTo(std::span<const std::byte> datagram,
                            Ipv4Endpoint destination) noexcept {
  if (fd_ < 0) {
    ++counters_.send_errors;
    error_.set(EBADF, "send on a closed socket");
    return UdpStatus::kError;
  }
  const sockaddr_in address = toSockaddr(destination);
  // NOLINTNEXTLINE(cppcoreguidelines-pro-type-reinterpret-cast)
  const ssize_t sent = ::sendto(fd_, datagram.data(), datagram.size(), MSG_DONTWAIT,
                                reinterpret_cast<const sockaddr*>(&address), sizeof(address));
  if (sent < 0) {
    const int error = errno;
    ++counters_.send_errors;
    if (error == EAGAIN) return UdpStatus::kWouldBlock;
    if (error == EINTR) {
      ++counters_.interrupted;
      return UdpStatus::kInterrupted;
    }
    error_.set(error, describeEndpoint("sendto", destination).data());
    return UdpStatus::kError;
  }
  if (static_cast<std::size_t>(sent) != datagram.size()) {
    ++counters_.send_errors;
    return UdpStatus::kPartialSend;
  }
  ++counters_.sent;
  return UdpStatus::kOk;
}

std::string formatEndpoint(Ipv4Endpoint endpoint) {
  constexpr unsigned kOctetBits = 8;
  constexpr std::uint32_t kOctetMask = 0xff;
  std::string text;
  for (int shift = 3 * kOctetBits; shift >= 0; shift -= kOctetBits) {
    text += std::to_string((endpoint.address >> shift) & kOctetMask);
    if (shift > 0) text += '.';
  }
  return text + ':' + std::to_string(endpoint.port);
}

}  // namespace rt
