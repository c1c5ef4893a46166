#pragma once
// IPv4 UDP socket for the real-time links: fixed caller-owned buffers, a source-address filter,
// non-blocking or absolute-deadline receives, outcomes as status values with errno text, and no
// heap after open(). Generic: it knows nothing of the protocols spoken over it.

#include <array>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <ctime>
#include <optional>
#include <span>
#include <string>
#include <string_view>

namespace rt {

/// Outcome of a socket call. kError is the only failure of the socket itself (see
/// UdpSocket::errorText()); the others describe the traffic or the wait.
enum class UdpStatus : std::uint8_t {
  kOk,           ///< datagram delivered whole / sent whole
  kWouldBlock,   ///< non-blocking: nothing queued (receive) or send buffer full (send)
  kTimeout,      ///< the deadline passed with no datagram from the allowed source
  kWrongSource,  ///< gave up after UdpSocketConfig::max_drops_per_call foreign datagrams
  kOversize,     ///< datagram larger than the buffer: contents cut, size is the full length
  kTruncated,    ///< datagram shorter than the caller's required minimum
  kInterrupted,  ///< a signal interrupted the wait: call again with the same deadline
  kPartialSend,  ///< the kernel took fewer bytes than asked
  kError,        ///< a system call failed (or the socket is closed): see errorText()
};

[[nodiscard]] const char* toString(UdpStatus status) noexcept;

/// An IPv4 address and port, both in host byte order.
struct Ipv4Endpoint {
  std::uint32_t address = 0;  ///< 0 = INADDR_ANY
  std::uint16_t port = 0;     ///< 0 = ephemeral (bind) or any port (source filter)

  friend constexpr bool operator==(const Ipv4Endpoint&, const Ipv4Endpoint&) = default;
};

/// Parses dotted-quad text ("192.168.0.1"); nullopt if malformed. constexpr so that addresses in
/// configuration headers are checked at compile time.
[[nodiscard]] constexpr std::optional<Ipv4Endpoint> parseIpv4(std::string_view text,
                                                              std::uint16_t port) noexcept {
  constexpr int kOctets = 4;
  constexpr std::uint32_t kMaxOctet = 255;
  constexpr std::size_t kMaxDigits = 3;
  constexpr int kOctetBits = 8;
  constexpr std::uint32_t kBase = 10;
  std::uint32_t address = 0;
  std::size_t i = 0;
  for (int octet = 0; octet < kOctets; ++octet) {
    if (octet > 0) {
      if (i >= text.size() || text[i] != '.') return std::nullopt;
      ++i;
    }
    std::uint32_t value = 0;
    std::size_t digits = 0;
    while (i < text.size() && text[i] >= '0' && text[i] <= '9' && digits < kMaxDigits) {
      value = value * kBase + static_cast<std::uint32_t>(text[i] - '0');
      ++i;
      ++digits;
    }
    if (digits == 0 || value > kMaxOctet) return std::nullopt;
    address = (address << kOctetBits) | value;
  }
  if (i != text.size()) return std::nullopt;
  return Ipv4Endpoint{address, port};
}

/// Parses "a.b.c.d" or "a.b.c.d:port" (port 0..65535; without one, `default_port`); nullopt if
/// malformed. For command lines and configuration.
[[nodiscard]] constexpr std::optional<Ipv4Endpoint> parseEndpoint(
    std::string_view text, std::uint16_t default_port) noexcept {
  constexpr std::uint32_t kMaxPort = 65535;
  constexpr std::size_t kMaxPortDigits = 5;
  constexpr std::uint32_t kBase = 10;
  const std::size_t colon = text.find(':');
  if (colon == std::string_view::npos) return parseIpv4(text, default_port);
  const std::string_view digits = text.substr(colon + 1);
  if (digits.empty() || digits.size() > kMaxPortDigits) return std::nullopt;
  std::uint32_t port = 0;
  for (const char c : digits) {
    if (c < '0' || c > '9') return std::nullopt;
    port = port * kBase + static_cast<std::uint32_t>(c - '0');
  }
  if (port > kMaxPort) return std::nullopt;
  return parseIpv4(text.substr(0, colon), static_cast<std::uint16_t>(port));
}

/// "a.b.c.d:port" (set-up and reporting code: allocates).
[[nodiscard]] std::string formatEndpoint(Ipv4Endpoint endpoint);

/// Text of an errno value with context ("bind 127.0.0.1:30200: Address already in use"), held in
/// a fixed buffer so that reporting an error never allocates.
class ErrorText {
 public:
  static constexpr std::size_t kCapacity = 128;

  [[nodiscard]] const char* str() const noexcept { return text_.data(); }
  [[nodiscard]] bool empty() const noexcept { return text_[0] == '\0'; }
  [[nodiscard]] int error() const noexcept { return error_; }
  void clear() noexcept {
    text_[0] = '\0';
    error_ = 0;
  }
  /// "<context>: <strerror_r(error)>"; cut to kCapacity - 1 characters.
  void set(int error, const char* context) noexcept;

 private:
  std::array<char, kCapacity> text_{};
  int error_ = 0;
};

/// Socket options: each is applied if requested and reported, never a reason to fail open().
struct UdpOptions {
  bool reuse_address = false;       ///< SO_REUSEADDR (for UDP on Linux: lets sockets share a port)
  std::optional<int> priority;      ///< SO_PRIORITY (0..6 without CAP_NET_ADMIN)
  std::optional<int> busy_poll_us;  ///< SO_BUSY_POLL [us]
  std::optional<int> tos;           ///< IP_TOS byte (DSCP << 2)
  std::optional<int> receive_buffer_bytes;  ///< SO_RCVBUF request [bytes]
  /// SO_TIMESTAMPNS: the kernel stamps each datagram on arrival, and a receive reports how long
  /// it waited queued (UdpReceived::queued_ns: the reader's wake-up latency plus any time it was
  /// busy elsewhere), the one delay a thread's own clock cannot see. Linux turns stamping on
  /// from a work queue just after the first socket asks: datagrams before that read ~0.
  bool receive_timestamps = false;
  /// Wait by re-reading the socket (non-blocking) until the deadline instead of sleeping in
  /// ppoll(): the CPU then never idles, so a datagram never waits for it to wake from an idle
  /// state (or, in a virtual machine, for the host to run a halted vCPU again). Burns the CPU:
  /// for a thread on an isolated core.
  bool spin_wait = false;
};

enum class OptionState : std::uint8_t { kNotRequested, kApplied, kFailed, kUnsupported };

struct OptionOutcome {
  OptionState state = OptionState::kNotRequested;
  ErrorText reason;  ///< set when kFailed
};

struct UdpOptionReport {
  OptionOutcome reuse_address;
  OptionOutcome priority;
  OptionOutcome busy_poll;
  OptionOutcome tos;
  OptionOutcome receive_buffer;
  OptionOutcome receive_timestamps;
  int receive_buffer_bytes = 0;  ///< effective SO_RCVBUF (the kernel doubles and clamps) [bytes]
};

/// Foreign datagrams a receive drops before it may give up with kWrongSource (0 acts as 1): a
/// non-blocking call gives up after this many, a waiting call only once its deadline has also
/// passed. Bounds what a flood costs one cycle (one recvmsg, about a microsecond, each).
inline constexpr std::uint32_t kDefaultMaxDropsPerCall = 64;

struct UdpSocketConfig {
  Ipv4Endpoint local;                          ///< bind address and port (port 0: ephemeral)
  std::optional<Ipv4Endpoint> peer;            ///< destination of send()
  std::optional<Ipv4Endpoint> allowed_source;  ///< receive filter; 0 address/port = any
  UdpOptions options;
  std::uint32_t max_drops_per_call = kDefaultMaxDropsPerCall;
};

struct UdpCounters {
  std::uint64_t received = 0;        ///< datagrams delivered with kOk
  std::uint64_t wrong_source = 0;    ///< dropped: not from the allowed source
  std::uint64_t oversize = 0;        ///< larger than the caller's buffer
  std::uint64_t truncated = 0;       ///< shorter than the caller's minimum
  std::uint64_t timeouts = 0;        ///< deadlines passed with nothing accepted
  std::uint64_t interrupted = 0;     ///< waits or sends cut by a signal
  std::uint64_t receive_errors = 0;  ///< failed recvmsg/ppoll
  std::uint64_t sent = 0;            ///< datagrams sent whole
  std::uint64_t send_errors = 0;     ///< failed, partial or would-block sends
};

struct UdpReceived {
  UdpStatus status = UdpStatus::kError;
  std::size_t size = 0;  ///< datagram length [bytes]; larger than the buffer when kOversize
  Ipv4Endpoint source;   ///< sender of the datagram (valid when size > 0)
  /// [ns] from the kernel's arrival stamp to this call taking the datagram (CLOCK_REALTIME on
  /// both ends); -1 without UdpOptions::receive_timestamps or a stamp.
  std::int64_t queued_ns = -1;
};

/// Move-only owner of a non-blocking IPv4 UDP socket. open() is the set-up step; everything
/// after it is noexcept and allocation-free. Not thread-safe: one thread uses a socket.
///
/// Receives: datagrams go straight into the caller's buffer (one copy, sized by the caller's
/// wire format). Queued datagrams are always examined first, then the call waits with ppoll()
/// until the absolute CLOCK_MONOTONIC deadline. A datagram from a source other than the allowed
/// one is dropped, counted, and the call goes on to the next one within the same deadline, so
/// foreign traffic cannot hide the real datagram. kTimeout is returned only once the monotonic
/// clock has reached the deadline. On any status but kOk, kOversize and kTruncated the buffer
/// contents are unspecified.
class UdpSocket {
 public:
  UdpSocket() noexcept = default;  ///< closed; open() it
  ~UdpSocket();
  UdpSocket(UdpSocket&& other) noexcept;
  UdpSocket& operator=(UdpSocket&& other) noexcept;
  UdpSocket(const UdpSocket&) = delete;
  UdpSocket& operator=(const UdpSocket&) = delete;

  /// Creates, configures and binds the socket (closing any previous one). kOk, or kError with
  /// errorText() when the socket cannot be created or bound; option failures only go to
  /// optionReport().
  [[nodiscard]] UdpStatus open(const UdpSocketConfig& config) noexcept;
  void close() noexcept;

  [[nodiscard]] bool isOpen() const noexcept { return fd_ >= 0; }
  [[nodiscard]] int fd() const noexcept { return fd_; }
  /// Bound address and port as the kernel reports them (the ephemeral port when bound to 0).
  [[nodiscard]] Ipv4Endpoint localEndpoint() const noexcept { return local_; }

  void setPeer(Ipv4Endpoint peer) noexcept { peer_ = peer; }
  /// Accept only datagrams from this address (and port, unless it is 0).
  void setAllowedSource(Ipv4Endpoint source) noexcept { allowed_source_ = source; }
  void allowAnySource() noexcept { allowed_source_.reset(); }

  /// Returns at once: a queued datagram, or kWouldBlock.
  [[nodiscard]] UdpReceived tryReceive(std::span<std::byte> buffer,
                                       std::size_t min_size = 0) noexcept;
  /// Waits until the absolute CLOCK_MONOTONIC deadline.
  [[nodiscard]] UdpReceived receiveUntil(std::span<std::byte> buffer, const timespec& deadline,
                                         std::size_t min_size = 0) noexcept;
  /// Waits up to timeout from now.
  [[nodiscard]] UdpReceived receiveFor(std::span<std::byte> buffer,
                                       std::chrono::nanoseconds timeout,
                                       std::size_t min_size = 0) noexcept;

  /// Sends to the peer (kError with EDESTADDRREQ if none is set). Never blocks.
  [[nodiscard]] UdpStatus send(std::span<const std::byte> datagram) noexcept;
  [[nodiscard]] UdpStatus sendTo(std::span<const std::byte> datagram,
                                 Ipv4Endpoint destination) noexcept;

  [[nodiscard]] const UdpCounters& counters() const noexcept { return counters_; }
  [[nodiscard]] const UdpOptionReport& optionReport() const noexcept { return report_; }
  /// Last kError: what failed and errno's text.
  [[nodiscard]] const char* errorText() const noexcept { return error_.str(); }
  [[nodiscard]] int lastErrno() const noexcept { return error_.error(); }

 private:
  UdpReceived receive(std::span<std::byte> buffer, std::size_t min_size,
                      const timespec* deadline) noexcept;
  UdpReceived receiveFailed(int error, const char* context) noexcept;
  [[nodiscard]] bool accepts(const Ipv4Endpoint& source) const noexcept;
  void applyOptions(const UdpOptions& options) noexcept;

  int fd_ = -1;
  Ipv4Endpoint local_;
  std::optional<Ipv4Endpoint> peer_;
  std::optional<Ipv4Endpoint> allowed_source_;
  std::uint32_t max_drops_per_call_ = kDefaultMaxDropsPerCall;
  bool spin_wait_ = false;
  UdpCounters counters_;
  UdpOptionReport report_;
  ErrorText error_;
};

}  // namespace rt
