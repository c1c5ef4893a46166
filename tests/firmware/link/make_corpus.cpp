// Writes the seed corpus of the link fuzz targets (tests/firmware/link/corpus/<decoder>/):
// valid messages serialised by libprotobuf (the oracle, with unknown fields), some of their
// truncations and bit flips, and hand-made RDT datagrams. Run by hand, output checked in:
//   link_corpus_gen tests/firmware/link/corpus

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "firmware/link/rdt_codec.hpp"
#include "tests/firmware/link/fri_oracle.hpp"

namespace {

void write(const std::filesystem::path& dir, const std::string& name, const std::string& bytes) {
  std::filesystem::create_directories(dir);
  std::ofstream(dir / name, std::ios::binary) << bytes;
}

template <class Pb, class Random>
void friCorpus(const std::filesystem::path& dir, const Pb& typical, Random&& random,
               std::uint64_t seed) {
  fri_oracle::Rng rng(seed);
  const std::string t = typical.SerializeAsString();
  write(dir, "typical.bin", t);
  write(dir, "typical_truncated_half.bin", t.substr(0, t.size() / 2));
  write(dir, "typical_truncated_minus1.bin", t.substr(0, t.size() - 1));
  int written = 0;
  while (written < 12) {
    Pb pb = fri_oracle::toProto(random(rng));
    fri_oracle::addUnknownFields(pb, rng);
    std::string wire = pb.SerializeAsString();
    if (wire.size() > firmware::link::kFriMaxDatagramBytes) continue;
    const std::string id = std::to_string(written++);
    write(dir, "valid_" + id + ".bin", wire);
    write(dir, "truncated_" + id + ".bin", wire.substr(0, rng() % wire.size()));
    std::string flipped = wire;
    flipped[rng() % flipped.size()] ^= static_cast<char>(1 << (rng() % 8));
    write(dir, "flipped_" + id + ".bin", flipped);
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s <corpus root>\n", argv[0]);
    return 2;
  }
  const std::filesystem::path root(argv[1]);
  friCorpus(root / "fri_monitoring", fri_oracle::toProto(fri_oracle::typicalMonitoring()),
            fri_oracle::randomMonitoring, 1);
  friCorpus(root / "fri_command", fri_oracle::toProto(fri_oracle::typicalCommand()),
            fri_oracle::randomCommand, 2);

  using namespace firmware::link;
  const auto rdt = root / "rdt";
  std::array<std::byte, kRdtRecordBytes> record{};
  RdtRecord r{7, 123456, 0, {1000000, -2000000, 300, -4, 5, 2147483647}};
  (void)encodeRecord(r, record);
  const std::string rec = fri_oracle::asString(record);
  write(rdt, "record.bin", rec);
  write(rdt, "record_truncated.bin", rec.substr(0, 35));
  write(rdt, "record_twice.bin", rec + rec);
  std::array<std::byte, kRdtRequestBytes> request{};
  for (const RdtCommand c : {RdtCommand::kStopStreaming, RdtCommand::kStartRealTime,
                             RdtCommand::kStartBuffered, RdtCommand::kSetSoftwareBias}) {
    (void)encodeRequest({c, 10}, request);
    write(rdt, "request_" + std::to_string(static_cast<int>(c)) + ".bin",
          fri_oracle::asString(request));
  }
  write(rdt, "request_bad_header.bin", std::string("\x43\x21\x00\x02\x00\x00\x00\x00", 8));
  write(rdt, "empty.bin", "");
  std::printf("corpus written to %s\n", root.c_str());
  return 0;
}
