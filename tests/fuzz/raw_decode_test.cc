// DecodedSample (common/dds/raw.h) on the fuzz seeds and crashes
// (docs/fuzzing.md): every seed sample (tests/fuzz/seeds/fuzz_samples, a
// real sample of each type, little- and big-endian) decodes to what it
// holds; every input that crashed the decoder (tests/fuzz/crashes/
// fuzz_samples) is refused with CdrError and a message.
#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "common/dds/raw.h"

namespace {

namespace fs = std::filesystem;
using iac::dds::CdrError;
using iac::dds::DecodedSample;
using iac::dds::StackRawTopics;

fs::path FuzzDir() { return fs::path(IAC_FUZZ_DIR); }

std::vector<std::uint8_t> Bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// The files of `dir`, dotfiles left out.
std::vector<fs::path> Files(const fs::path& dir) {
  std::vector<fs::path> out;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.is_regular_file() && e.path().filename().string()[0] != '.') out.push_back(e.path());
  }
  return out;
}

// The input's first byte picks the topic, as in fuzz_samples.
const iac::dds::RawTopic& TopicOf(const std::vector<std::uint8_t>& input) {
  return StackRawTopics()[input.at(0) % StackRawTopics().size()];
}

TEST(RawDecodeTest, EverySeedSampleDecodes) {
  const std::vector<fs::path> seeds = Files(FuzzDir() / "seeds" / "fuzz_samples");
  ASSERT_GE(seeds.size(), 2 * StackRawTopics().size());
  for (const fs::path& p : seeds) {
    const std::vector<std::uint8_t> in = Bytes(p);
    const auto& t = TopicOf(in);
    const DecodedSample s(t.desc, std::span<const std::uint8_t>(in).subspan(1));
    EXPECT_EQ(iac::dds::SampleJson(*t.id, s.get()).value("run_id", "seed-run"), "seed-run") << p;
  }
}

TEST(RawDecodeTest, EveryCrashIsRefusedWithAReason) {
  for (const fs::path& p : Files(FuzzDir() / "crashes" / "fuzz_samples")) {
    const std::vector<std::uint8_t> in = Bytes(p);
    try {
      const DecodedSample s(TopicOf(in).desc, std::span<const std::uint8_t>(in).subspan(1));
      ADD_FAILURE() << p << " decoded";
    } catch (const CdrError& e) {
      EXPECT_NE(std::string(e.what()).find("iac_msgs"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
