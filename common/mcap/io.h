// Where MCAP bytes go and come from: a small storage interface for the
// writer (Sink) and the reader (Source), with file and memory versions.
// Tests implement their own to inject faults (a sink that fails or keeps
// only a prefix, a source that is cut short).
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "common/mcap/records.h"

namespace iac::mcap {

// Thrown by sinks and sources on an I/O failure (with errno's text).
class McapIoError : public McapError {
 public:
  using McapError::McapError;
};

// "N bytes free of M on DIR": what statvfs says of the file system that holds
// `path` (DIR is its folder), for the messages of a full disk.
std::string FreeSpaceOf(const std::filesystem::path& path);

// An append-only byte sink. Write() takes all bytes or throws.
class Sink {
 public:
  virtual ~Sink() = default;
  virtual void Write(ByteSpan data) = 0;
  // Hands bytes buffered in this process to the OS: after Flush() they
  // survive the death of the process (SIGKILL), not a power cut.
  virtual void Flush() {}
  // Makes the bytes durable (fsync).
  virtual void Sync() {}
  // Flushes and releases the underlying resource; Write() is not allowed after.
  virtual void Close() {}
  // Drops what is buffered and cuts what was written back to its first
  // `size` bytes; the next Write() goes there. Throws McapIoError when the
  // sink cannot (this default).
  virtual void TruncateTo(std::uint64_t size);
};

// A file written through a user-space buffer of `buffer_size` bytes;
// writes larger than the buffer go straight to the OS. The file is created
// or truncated.
class FileSink final : public Sink {
 public:
  // What opening a path that exists does: truncate it, or refuse
  // (McapIoError), so that nothing recorded is ever overwritten.
  enum class Existing { kTruncate, kRefuse };
  explicit FileSink(const std::filesystem::path& path, Existing existing = Existing::kTruncate,
                    std::size_t buffer_size = std::size_t{1} << 20);
  ~FileSink() override;
  FileSink(const FileSink&) = delete;
  FileSink& operator=(const FileSink&) = delete;

  void Write(ByteSpan data) override;
  void Flush() override;
  void Sync() override;
  void Close() override;
  void TruncateTo(std::uint64_t size) override;

 private:
  void WriteAll(ByteSpan data);

  std::filesystem::path path_;
  int fd_ = -1;
  std::vector<std::uint8_t> buf_;
  std::size_t used_ = 0;
};

// Bytes kept in memory (tests, small files sent elsewhere).
class MemorySink final : public Sink {
 public:
  void Write(ByteSpan data) override { data_.insert(data_.end(), data.begin(), data.end()); }
  const std::vector<std::uint8_t>& data() const { return data_; }
  std::vector<std::uint8_t> Take() { return std::move(data_); }

 private:
  std::vector<std::uint8_t> data_;
};

// Random-access bytes of a fixed size (the size is taken when the source is
// opened: a file still being written is read up to that point).
class Source {
 public:
  virtual ~Source() = default;
  virtual std::uint64_t size() const = 0;
  // Fills `out` from `offset`; offset + out.size() <= size(). Throws
  // McapIoError if the bytes cannot be read.
  virtual void ReadAt(std::uint64_t offset, std::span<std::uint8_t> out) = 0;
};

class FileSource final : public Source {
 public:
  explicit FileSource(const std::filesystem::path& path);
  ~FileSource() override;
  FileSource(const FileSource&) = delete;
  FileSource& operator=(const FileSource&) = delete;

  std::uint64_t size() const override { return size_; }
  void ReadAt(std::uint64_t offset, std::span<std::uint8_t> out) override;

 private:
  std::filesystem::path path_;
  int fd_ = -1;
  std::uint64_t size_ = 0;
};

class MemorySource final : public Source {
 public:
  explicit MemorySource(std::vector<std::uint8_t> data) : data_(std::move(data)) {}
  std::uint64_t size() const override { return data_.size(); }
  void ReadAt(std::uint64_t offset, std::span<std::uint8_t> out) override;
  const std::vector<std::uint8_t>& data() const { return data_; }

 private:
  std::vector<std::uint8_t> data_;
};

}  // namespace iac::mcap
