// libFuzzer target: the FRI command decoder on arbitrary bytes. Beyond "no crash, no
// over-read" (asan, ubsan) it checks a property: whatever decodes re-encodes to bytes that
// decode to the same message. Also replayed over the checked-in corpus by a GCC-built ctest.

#include <array>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <span>

#include "firmware/link/fri_codec.hpp"

// libFuzzer's entry point, named by libFuzzer.
extern "C" int LLVMFuzzerTestOneInput(  // NOLINT(readability-identifier-naming)
    const std::uint8_t* data, std::size_t size) {
  using namespace firmware::link;
  const std::span<const std::byte> input(reinterpret_cast<const std::byte*>(data), size);
  FriCommand decoded;
  const FriDecodeError e = decodeCommand(input, decoded);
  if (toString(e) == nullptr) std::abort();
  if (e != FriDecodeError::kOk) return 0;
  std::array<std::byte, kFriMaxDatagramBytes> buf{};
  const FriEncodeResult r = encodeCommand(decoded, buf);
  if (!r.ok()) {
    // Only size can fail: packed input re-encodes unpacked and may outgrow 1500 bytes.
    if (r.error != FriEncodeError::kBufferTooSmall) std::abort();
    return 0;
  }
  FriCommand again;
  if (decodeCommand(std::span(buf.data(), r.size), again) != FriDecodeError::kOk) std::abort();
  if (!(again == decoded)) std::abort();
  return 0;
}
