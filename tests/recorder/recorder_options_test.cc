// The recorder's option checks and its rule for splitting a recording
// (docs/mcap.md, "The recorder"), without DDS.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "services/recorder/recorder.h"

namespace iac::svc {
namespace {

// The flag a ConfigError names ("" when nothing is thrown).
std::string BadFlag(const RecorderOptions& ro) {
  try {
    ValidateRecorderOptions(ro);
  } catch (const ConfigError& e) {
    return e.field();
  }
  return "";
}

// Tests that the defaults pass and that each bad option names its flag.
TEST(RecorderOptionsTest, EachBadOptionNamesItsFlag) {
  RecorderOptions ro;
  EXPECT_EQ(BadFlag(ro), "");
  ro.compression = "none";
  EXPECT_EQ(BadFlag(ro), "");
  ro.compression = "lz4";
  EXPECT_EQ(BadFlag(ro), "--compression");
  ro = RecorderOptions{};
  ro.chunk_kib = 0;
  EXPECT_EQ(BadFlag(ro), "--chunk-kib");
  ro = RecorderOptions{};
  ro.queue_mib = 0;
  EXPECT_EQ(BadFlag(ro), "--queue-mib");
  ro = RecorderOptions{};
  ro.split_seconds = -1;
  EXPECT_EQ(BadFlag(ro), "--split-mib/--split-seconds");
  ro = RecorderOptions{};
  ro.split_mib = std::nan("");
  EXPECT_EQ(BadFlag(ro), "--split-mib/--split-seconds");
}

// Tests the split rule: only a file with messages splits, by size (MCAP
// only: JSON lines pass no size) or by age, and never when neither is set.
TEST(RecorderOptionsTest, SplitDueBySizeOrAge) {
  RecorderOptions ro;
  EXPECT_FALSE(SplitDue(ro, 10, std::uint64_t{1} << 40, 1e9));  // splitting off
  ro.split_mib = 2;
  EXPECT_FALSE(SplitDue(ro, 10, 2 * 1048576 - 1, 0));
  EXPECT_TRUE(SplitDue(ro, 10, 2 * 1048576, 0));
  EXPECT_FALSE(SplitDue(ro, 0, 2 * 1048576, 0));      // no messages yet
  EXPECT_FALSE(SplitDue(ro, 10, std::nullopt, 1e9));  // JSON lines: no size rule
  ro.split_seconds = 5;
  EXPECT_FALSE(SplitDue(ro, 10, std::nullopt, 4.999));
  EXPECT_TRUE(SplitDue(ro, 10, std::nullopt, 5));
  EXPECT_TRUE(SplitDue(ro, 1, 0, 5));
  EXPECT_FALSE(SplitDue(ro, 0, 0, 5));
}

// Tests the names of the files of a split recording.
TEST(RecorderOptionsTest, RecordingFileNames) {
  EXPECT_EQ(RecordingFileName("out/rec.mcap", false, 3), "out/rec.mcap");
  EXPECT_EQ(RecordingFileName("out/rec.mcap", true, 0), "out/rec_0.mcap");
  EXPECT_EQ(RecordingFileName("rec.jsonl", true, 12), "rec_12.jsonl");
}

// Tests that a recording path that exists gives way to the next free one.
TEST(RecorderOptionsTest, FreeRecordingPathNeverNamesAnExistingFile) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("iac-free-" + std::to_string(getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::string out = (dir / "rec.mcap").string();
  EXPECT_EQ(FreeRecordingPath(out, false), out);
  std::ofstream(out) << "x";
  EXPECT_EQ(FreeRecordingPath(out, false), (dir / "rec.1.mcap").string());
  std::ofstream(dir / "rec.1.mcap") << "x";
  EXPECT_EQ(FreeRecordingPath(out, false), (dir / "rec.2.mcap").string());
  // Split: the first file of the set decides.
  EXPECT_EQ(FreeRecordingPath(out, true), out);
  std::ofstream(dir / "rec_0.mcap") << "x";
  EXPECT_EQ(FreeRecordingPath(out, true), (dir / "rec.1.mcap").string());
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace iac::svc
