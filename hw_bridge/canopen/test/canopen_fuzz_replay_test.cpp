// Corpus replay of the can_frame_fuzz entry point with gcc (the libFuzzer build is separate, see
// run_fuzz.sh). The entry point aborts on a violated invariant (decode/encode round trips, drive
// torque never above 0x6072 or non-zero outside OperationEnabled), so a failing input kills this
// test. Every corpus file is replayed whole, truncated at every length, and with deterministic bit
// flips.
#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <vector>

#include "fuzz_entry.hpp"

namespace fs = std::filesystem;

namespace {
std::vector<std::vector<uint8_t>> loadCorpus() {
  std::vector<std::vector<uint8_t>> out;
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(TORO_CANOPEN_FUZZ_CORPUS))
    if (e.is_regular_file()) files.push_back(e.path());
  std::sort(files.begin(), files.end());  // deterministic order
  for (const auto& p : files) {
    std::ifstream in(p, std::ios::binary);
    out.emplace_back(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  return out;
}
}  // namespace

TEST(CanopenFuzzReplay, CorpusWholeTruncatedAndMutated) {
  const auto corpus = loadCorpus();
  ASSERT_GE(corpus.size(), 8u) << "corpus missing at " << TORO_CANOPEN_FUZZ_CORPUS;
  uint64_t rng = 0x243F6A8885A308D3ULL;
  std::size_t runs = 0;
  for (const auto& input : corpus) {
    ASSERT_FALSE(input.empty());
    EXPECT_EQ(toro::canopen::fuzz::frameFuzzOne(input.data(), input.size()), 0);
    for (std::size_t n = 0; n < input.size(); ++n, ++runs) toro::canopen::fuzz::frameFuzzOne(input.data(), n);
    std::vector<uint8_t> m = input;
    for (int k = 0; k < 300; ++k, ++runs) {
      rng ^= rng << 13;
      rng ^= rng >> 7;
      rng ^= rng << 17;
      m[rng % m.size()] ^= static_cast<uint8_t>(1u << ((rng >> 32) % 8));
      toro::canopen::fuzz::frameFuzzOne(m.data(), m.size());
    }
  }
  EXPECT_GT(runs, 2000u);
}
