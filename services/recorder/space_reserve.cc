#include "services/recorder/space_reserve.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace iac::svc {

namespace {

// An unnamed file in `dir` (O_TMPFILE, else a named one unlinked at once).
int UnnamedFile(const std::filesystem::path& dir) {
  int fd = ::open(dir.c_str(), O_TMPFILE | O_RDWR | O_CLOEXEC, 0600);
  if (fd >= 0 || (errno != EOPNOTSUPP && errno != EISDIR && errno != EINVAL)) return fd;
  std::string name = (dir / ".iac-reserve.XXXXXX").string();
  fd = ::mkstemp(name.data());
  if (fd >= 0) ::unlink(name.c_str());
  return fd;
}

}  // namespace

SpaceReserve::SpaceReserve(const std::filesystem::path& dir, std::uint64_t bytes) : bytes_(bytes) {
  if (bytes == 0) return;
  const std::filesystem::path d = dir.empty() ? "." : dir;
  fd_ = UnnamedFile(d);
  if (fd_ < 0) {
    problem_ = "cannot create a file in " + d.string() + ": " + std::strerror(errno);
    return;
  }
  const int e = ::posix_fallocate(fd_, 0, static_cast<off_t>(bytes));
  if (e != 0) {
    problem_ = "cannot allocate " + std::to_string(bytes) + " bytes in " + d.string() + ": " +
               std::strerror(e);
    ::close(fd_);
    fd_ = -1;
  }
}

SpaceReserve::~SpaceReserve() { Release(); }

bool SpaceReserve::GrowTo(std::uint64_t bytes) {
  if (fd_ < 0) return false;
  if (bytes <= bytes_) return true;
  if (::posix_fallocate(fd_, 0, static_cast<off_t>(bytes)) != 0) return false;
  bytes_ = bytes;
  return true;
}

std::uint64_t SpaceReserve::Release() {
  if (fd_ < 0) return 0;
  ::close(fd_);
  fd_ = -1;
  return bytes_;
}

}  // namespace iac::svc
