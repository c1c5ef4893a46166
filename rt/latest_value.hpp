#pragma once
// Latest-value buffer (triple buffer): one writer thread hands its newest value to one reader
// thread. For values too large to copy more than once each way (the state snapshot, the plan).
//
// Guarantees
// - Wait-free on both sides: publish() is one atomic exchange, fetch() one load and at most one
//   exchange; neither waits for the other thread, neither allocates.
// - No copy beyond the writer's one write into writeBuffer() and the reader's one read of
//   front(): both work in place; publishing swaps buffer indices, not bytes.
// - The reader never sees a torn value: the buffer it holds (front()) is never written until it
//   gives it back at its next fetch(), and a buffer reaches it only once the writer has
//   published it (release/acquire on the exchanges).
// - fetch() takes the newest value published before it, skipping older ones the reader missed,
//   and returns true iff the writer published since the reader's last successful fetch().
//
// How: three buffers; the writer owns one, the reader owns one, and the third ("middle") is
// named by one atomic word with a "fresh" bit. The writer publishes by swapping its buffer into
// the middle with the fresh bit set; the reader, if the bit is set, swaps its buffer into the
// middle with the bit clear. Only the reader clears the bit, so a fresh value seen stays there
// until the reader takes it.

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <type_traits>

namespace rt {

template <class T>
class LatestValue {
  static_assert(std::is_nothrow_default_constructible_v<T>,
                "LatestValue: the three buffers are constructed up front");

 public:
  LatestValue() noexcept = default;
  LatestValue(const LatestValue&) = delete;
  LatestValue& operator=(const LatestValue&) = delete;
  LatestValue(LatestValue&&) = delete;
  LatestValue& operator=(LatestValue&&) = delete;
  ~LatestValue() = default;

  // --- writer side: one thread only ---

  /// The writer's private buffer, to fill in place before publish(). It holds an older value
  /// (T{} or one published two or more publishes ago), not the last one published: write every
  /// field, or keep the state to update incrementally elsewhere.
  [[nodiscard]] T& writeBuffer() noexcept { return buffers_[write_].value; }

  /// Makes the write buffer the newest value and takes another buffer as the write buffer.
  void publish() noexcept {
    // release: our writes to the buffer reach the reader; acquire: the reader's reads of the
    // buffer it gave back are done before we write into it.
    const std::uint32_t prev = middle_.exchange(write_ | kFresh, std::memory_order_acq_rel);
    write_ = prev & kIndexMask;
  }

  /// Copies `value` into the write buffer and publishes it.
  void write(const T& value) noexcept requires std::is_nothrow_copy_assignable_v<T> {
    writeBuffer() = value;
    publish();
  }

  // --- reader side: one (other) thread only ---

  /// Takes the newest published value if one arrived since the last fetch; then front() is it.
  /// Returns whether it did (false: front() is unchanged).
  [[nodiscard]] bool fetch() noexcept {
    if ((middle_.load(std::memory_order_relaxed) & kFresh) == 0) return false;
    // acquire: the writer's writes to the new buffer; release: our reads of the old one.
    const std::uint32_t prev = middle_.exchange(read_, std::memory_order_acq_rel);
    read_ = prev & kIndexMask;
    return true;
  }

  /// The reader's value in place: the newest fetched (T{} before the first). It stays valid and
  /// unchanged until the reader's next fetch() or read().
  [[nodiscard]] const T& front() const noexcept { return buffers_[read_].value; }

  /// fetch(), then copies the new value into `out`; false (and `out` untouched) if none.
  [[nodiscard]] bool read(T& out) noexcept requires std::is_nothrow_copy_assignable_v<T> {
    if (!fetch()) return false;
    out = front();
    return true;
  }

 private:
  static constexpr std::uint32_t kIndexMask = 0b011;  // buffer index 0..2
  static constexpr std::uint32_t kFresh = 0b100;      // middle published, not yet fetched
  // 64 rather than std::hardware_destructive_interference_size: see spsc_ring.hpp.
  static constexpr std::size_t kCacheLine = 64;

  // Each buffer on its own lines, so the writer filling one never invalidates the reader's.
  struct alignas(kCacheLine) alignas(T) Buffer {
    T value{};
  };

  alignas(kCacheLine) std::atomic<std::uint32_t> middle_{1};  // shared by both threads
  alignas(kCacheLine) std::uint32_t write_{0};                // writer's own
  alignas(kCacheLine) std::uint32_t read_{2};                 // reader's own
  std::array<Buffer, 3> buffers_{};
};

}  // namespace rt
