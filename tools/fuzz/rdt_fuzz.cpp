// libFuzzer target: the RDT record and request decoders on arbitrary bytes; what decodes must
// re-encode to the same bytes (both formats are fixed-size and have one encoding per value).
// Also replayed over the checked-in corpus by a GCC-built ctest.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <span>

#include "firmware/link/rdt_codec.hpp"

// libFuzzer's entry point, named by libFuzzer.
extern "C" int LLVMFuzzerTestOneInput(  // NOLINT(readability-identifier-naming)
    const std::uint8_t* data, std::size_t size) {
  using namespace firmware::link;
  const std::span<const std::byte> input(reinterpret_cast<const std::byte*>(data), size);
  RdtRecord record;
  if (decodeRecord(input, record) == RdtDecodeError::kOk) {
    std::array<std::byte, kRdtRecordBytes> buf{};
    if (encodeRecord(record, buf) != size || !std::equal(buf.begin(), buf.end(), input.begin())) {
      std::abort();
    }
    const Wrench w = toWrench(record, RdtScale{});
    if (!std::isfinite(w.force[0]) || !std::isfinite(w.torque[2])) std::abort();
  }
  RdtRequest request;
  const RdtDecodeError e = decodeRequest(input, request);
  if (toString(e) == nullptr) std::abort();
  if (e == RdtDecodeError::kOk) {
    std::array<std::byte, kRdtRequestBytes> buf{};
    if (encodeRequest(request, buf) != size || !std::equal(buf.begin(), buf.end(), input.begin())) {
      std::abort();
    }
  }
  return 0;
}
