// The link codecs of the control cycle (issue 5: each <= 2 us): encoding a torque command
// (7 positions + 7 torques), decoding a typical ~475 B monitoring message, decoding an RDT
// record into SI units. Per call: median, p99 and worst (per_call.hpp).

#include <benchmark/benchmark.h>

#include <array>
#include <cstddef>

#include "firmware/link/fri_codec.hpp"
#include "firmware/link/rdt_codec.hpp"
#include "tools/bench/per_call.hpp"
#include "tools/reference/fri_typical.hpp"

namespace bench {
void reportWorstCase(benchmark::internal::Benchmark* b);  // main.cpp: adds the "max" statistic
}

namespace {

using namespace firmware::link;

void friEncodeCommand(benchmark::State& state) {
  FriCommand command = reference_fri::typicalCommand();
  std::array<std::byte, kFriMaxDatagramBytes> buf{};
  std::size_t size = 0;
  bench::perCall(state, [&] {
    ++command.header.sequence_counter;
    const FriEncodeResult r = encodeCommand(command, buf);
    size = r.size;
    benchmark::DoNotOptimize(r);
    benchmark::DoNotOptimize(buf.data());
  });
  state.counters["bytes"] = static_cast<double>(size);
}

void friDecodeMonitoring(benchmark::State& state) {
  std::array<std::byte, kFriMaxDatagramBytes> buf{};
  const FriEncodeResult encoded = encodeMonitoring(reference_fri::typicalMonitoring(), buf);
  if (!encoded.ok()) {
    state.SkipWithError(toString(encoded.error));
    return;
  }
  const std::span<const std::byte> wire(buf.data(), encoded.size);
  FriMonitoring out;
  bench::perCall(state, [&] {
    benchmark::DoNotOptimize(wire.data());
    const FriDecodeError e = decodeMonitoring(wire, out);
    benchmark::DoNotOptimize(e);
    benchmark::DoNotOptimize(out);
  });
  state.counters["bytes"] = static_cast<double>(encoded.size);
}

void rdtDecode(benchmark::State& state) {
  std::array<std::byte, kRdtRecordBytes> buf{};
  (void)encodeRecord(RdtRecord{7, 123456, 0, {1000000, -2000000, 300, -4, 5, 60000}}, buf);
  const RdtScale scale{};
  RdtRecord record;
  bench::perCall(state, [&] {
    benchmark::DoNotOptimize(buf.data());
    const RdtDecodeError e = decodeRecord(buf, record);
    Wrench w = toWrench(record, scale);
    benchmark::DoNotOptimize(e);
    benchmark::DoNotOptimize(w);
  });
}

}  // namespace

BENCHMARK(friEncodeCommand)->Name("link/fri_encode_command")->Apply(bench::reportWorstCase);
BENCHMARK(friDecodeMonitoring)->Name("link/fri_decode_monitoring")->Apply(bench::reportWorstCase);
BENCHMARK(rdtDecode)->Name("link/rdt_decode")->Apply(bench::reportWorstCase);
