// Disk space held back for what must still be written once the disk is full
// (docs/deploy.md, "A full disk"): the recorder's last log lines, and the
// room the launcher's summary needs. An unnamed file in a folder, with its
// bytes allocated, that Release() frees, and so does the end of the process,
// however it ends (nothing is left behind after SIGKILL).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

namespace iac::svc {

class SpaceReserve {
 public:
  SpaceReserve() = default;
  // Allocates `bytes` on the file system of `dir` (0: holds nothing). Never
  // throws: a reserve that cannot be made is not held(), and problem() says
  // why.
  SpaceReserve(const std::filesystem::path& dir, std::uint64_t bytes);
  ~SpaceReserve();
  SpaceReserve(const SpaceReserve&) = delete;
  SpaceReserve& operator=(const SpaceReserve&) = delete;

  bool held() const { return fd_ >= 0; }
  std::uint64_t bytes() const { return held() ? bytes_ : 0; }
  const std::string& problem() const { return problem_; }
  // Holds `bytes` in all (more than now); false, holding what it held, if
  // the file system refuses (or nothing is held).
  bool GrowTo(std::uint64_t bytes);
  // Frees the space; returns how many bytes were freed (0 if none was held).
  std::uint64_t Release();

 private:
  int fd_ = -1;
  std::uint64_t bytes_ = 0;
  std::string problem_;
};

}  // namespace iac::svc
