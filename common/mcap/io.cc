#include "common/mcap/io.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <sys/statvfs.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string>

namespace iac::mcap {

std::string FreeSpaceOf(const std::filesystem::path& path) {
  struct statvfs st {};
  const std::filesystem::path dir = path.has_parent_path() ? path.parent_path() : ".";
  if (::statvfs(dir.c_str(), &st) != 0) {
    return "free space unknown: statvfs " + dir.string() + ": " + std::strerror(errno);
  }
  const auto frsize = static_cast<std::uint64_t>(st.f_frsize);
  return std::to_string(static_cast<std::uint64_t>(st.f_bavail) * frsize) + " bytes free of " +
         std::to_string(static_cast<std::uint64_t>(st.f_blocks) * frsize) + " on " + dir.string();
}

namespace {

[[noreturn]] void ThrowErrno(const std::string& what, const std::filesystem::path& path) {
  const int e = errno;
  std::string text = "MCAP: " + what + " " + path.string() + ": " + std::strerror(e);
  if (e == ENOSPC || e == EDQUOT) text += " (" + FreeSpaceOf(path) + ")";
  throw McapIoError(text);
}

}  // namespace

void Sink::TruncateTo(std::uint64_t) { throw McapIoError("MCAP: this sink cannot be cut back"); }

FileSink::FileSink(const std::filesystem::path& path, Existing existing, std::size_t buffer_size)
    : path_(path), buf_(buffer_size) {
  const int mode = existing == Existing::kTruncate ? O_TRUNC : O_EXCL;
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | mode | O_CLOEXEC, 0644);
  if (fd_ < 0) ThrowErrno("cannot create", path);
}

FileSink::~FileSink() {
  if (fd_ >= 0) {
    try {
      Flush();
    } catch (const McapError&) {
      // A destructor cannot report; Close() does.
    }
    ::close(fd_);
  }
}

void FileSink::WriteAll(ByteSpan data) {
  const std::uint8_t* p = data.data();
  std::size_t n = data.size();
  while (n > 0) {
    const ssize_t w = ::write(fd_, p, n);
    if (w < 0) {
      if (errno == EINTR) continue;
      ThrowErrno("cannot write", path_);
    }
    p += w;
    n -= static_cast<std::size_t>(w);
  }
}

void FileSink::Write(ByteSpan data) {
  if (fd_ < 0) throw McapIoError("MCAP: write to closed file " + path_.string());
  if (used_ + data.size() <= buf_.size()) {
    std::memcpy(buf_.data() + used_, data.data(), data.size());
    used_ += data.size();
    return;
  }
  Flush();
  if (data.size() >= buf_.size()) {
    WriteAll(data);
  } else {
    std::memcpy(buf_.data(), data.data(), data.size());
    used_ = data.size();
  }
}

void FileSink::Flush() {
  if (fd_ < 0 || used_ == 0) return;
  const std::size_t n = used_;
  used_ = 0;  // a failed write loses the buffer rather than writing it twice
  WriteAll(ByteSpan(buf_.data(), n));
}

void FileSink::Sync() {
  Flush();
  if (fd_ >= 0 && ::fdatasync(fd_) != 0) ThrowErrno("cannot sync", path_);
}

void FileSink::Close() {
  if (fd_ < 0) return;
  Flush();
  const int fd = fd_;
  fd_ = -1;
  if (::close(fd) != 0) ThrowErrno("cannot close", path_);
}

void FileSink::TruncateTo(std::uint64_t size) {
  if (fd_ < 0) throw McapIoError("MCAP: cannot cut back the closed file " + path_.string());
  used_ = 0;
  if (::ftruncate(fd_, static_cast<off_t>(size)) != 0) ThrowErrno("cannot cut back", path_);
  if (::lseek(fd_, static_cast<off_t>(size), SEEK_SET) < 0) ThrowErrno("cannot seek in", path_);
}

FileSource::FileSource(const std::filesystem::path& path) : path_(path) {
  fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd_ < 0) ThrowErrno("cannot open", path);
  struct stat st {};
  if (::fstat(fd_, &st) != 0) {
    const int e = errno;
    ::close(fd_);
    errno = e;
    ThrowErrno("cannot stat", path);
  }
  if (!S_ISREG(st.st_mode)) {
    ::close(fd_);
    throw McapIoError("MCAP: " + path.string() + " is not a regular file");
  }
  size_ = static_cast<std::uint64_t>(st.st_size);
}

FileSource::~FileSource() {
  if (fd_ >= 0) ::close(fd_);
}

void FileSource::ReadAt(std::uint64_t offset, std::span<std::uint8_t> out) {
  std::size_t done = 0;
  while (done < out.size()) {
    const ssize_t r =
        ::pread(fd_, out.data() + done, out.size() - done, static_cast<off_t>(offset + done));
    if (r < 0) {
      if (errno == EINTR) continue;
      ThrowErrno("cannot read", path_);
    }
    if (r == 0) {
      throw McapIoError("MCAP: " + path_.string() + " shrank while being read (offset " +
                        std::to_string(offset + done) + ")");
    }
    done += static_cast<std::size_t>(r);
  }
}

void MemorySource::ReadAt(std::uint64_t offset, std::span<std::uint8_t> out) {
  if (offset > data_.size() || out.size() > data_.size() - offset) {
    throw McapIoError("MCAP: read past the end of a memory source");
  }
  if (!out.empty()) std::memcpy(out.data(), data_.data() + offset, out.size());
}

}  // namespace iac::mcap
