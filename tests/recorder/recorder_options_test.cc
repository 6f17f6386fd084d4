// The recorder's option checks and its rule for splitting a recording
// (docs/mcap.md, "The recorder"), and the disk space it holds back for a
// full disk (services/recorder/space_reserve.h), without DDS.
#include <gtest/gtest.h>
#include <sys/mount.h>
#include <sys/statvfs.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "services/recorder/recorder.h"
#include "services/recorder/space_reserve.h"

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

std::uint64_t FreeBytes(const std::filesystem::path& dir) {
  struct statvfs st {};
  EXPECT_EQ(::statvfs(dir.c_str(), &st), 0);
  return static_cast<std::uint64_t>(st.f_bavail) * st.f_frsize;
}

// Tests that a reserve holds its bytes without a name in the folder, frees
// them once, and says why when it cannot be made.
TEST(SpaceReserveTest, HoldsItsBytesUnnamedAndFreesThemOnce) {
  const auto dir = std::filesystem::path(::testing::TempDir()) / "reserve";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  SpaceReserve r(dir, 64 * 1024);
  ASSERT_TRUE(r.held()) << r.problem();
  EXPECT_EQ(r.bytes(), 64u * 1024);
  EXPECT_TRUE(std::filesystem::is_empty(dir)) << "the reserve has a name";
  EXPECT_EQ(r.Release(), 64u * 1024);
  EXPECT_FALSE(r.held());
  EXPECT_EQ(r.Release(), 0u);
  EXPECT_FALSE(SpaceReserve(dir, 0).held());
  EXPECT_EQ(SpaceReserve(dir, 0).problem(), "");
  const SpaceReserve missing(dir / "no-such-folder", 4096);
  EXPECT_FALSE(missing.held());
  EXPECT_EQ(missing.problem().rfind("cannot create a file in " + (dir / "no-such-folder").string() +
                                        ": No such file or directory",
                                    0),
            0u)
      << missing.problem();
}

// Tests, on a 1 MiB tmpfs of its own (root only), that the bytes are taken
// from the file system (as it grows too) and given back, and that a reserve
// bigger than the free space is refused with the reason.
TEST(SpaceReserveTest, TakesItsBytesFromTheFileSystem) {
  const auto dir = std::filesystem::path(::testing::TempDir()) / "reserve-tmpfs";
  std::filesystem::create_directories(dir);
  if (::mount("tmpfs", dir.c_str(), "tmpfs", 0, "size=1m") != 0) {
    GTEST_SKIP() << "cannot mount a tmpfs on " << dir << ": " << std::strerror(errno);
  }
  struct Unmount {
    std::filesystem::path dir;
    ~Unmount() { EXPECT_EQ(::umount2(dir.c_str(), 0), 0) << std::strerror(errno); }
  } unmount{dir};
  const std::uint64_t free = FreeBytes(dir);
  EXPECT_EQ(free, 1024u * 1024);
  {
    SpaceReserve r(dir, 256 * 1024);
    ASSERT_TRUE(r.held()) << r.problem();
    EXPECT_EQ(FreeBytes(dir), free - 256 * 1024);
    EXPECT_TRUE(r.GrowTo(512 * 1024));
    EXPECT_EQ(r.bytes(), 512u * 1024);
    EXPECT_EQ(FreeBytes(dir), free - 512 * 1024);
    EXPECT_FALSE(r.GrowTo(2 * 1024 * 1024));  // more than the file system holds
    EXPECT_EQ(r.bytes(), 512u * 1024);
    EXPECT_TRUE(r.held());
    EXPECT_EQ(r.Release(), 512u * 1024);
    EXPECT_EQ(FreeBytes(dir), free);
    const SpaceReserve big(dir, 2 * 1024 * 1024);
    EXPECT_FALSE(big.held());
    EXPECT_EQ(big.problem(),
              "cannot allocate 2097152 bytes in " + dir.string() + ": No space left on device");
    EXPECT_EQ(FreeBytes(dir), free) << "a refused reserve keeps nothing";
  }
}

}  // namespace
}  // namespace iac::svc
