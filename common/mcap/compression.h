// Chunk compression: zstd through libzstd, with contexts reused across chunks.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "common/mcap/records.h"

namespace iac::mcap {

class ZstdCompressor {
 public:
  explicit ZstdCompressor(int level);
  ~ZstdCompressor();
  ZstdCompressor(const ZstdCompressor&) = delete;
  ZstdCompressor& operator=(const ZstdCompressor&) = delete;

  // Replaces `out` with one zstd frame (content size recorded) of `in`.
  void Compress(ByteSpan in, std::vector<std::uint8_t>& out);

 private:
  struct Ctx;
  std::unique_ptr<Ctx> ctx_;
  int level_;
};

class ZstdDecompressor {
 public:
  ZstdDecompressor();
  ~ZstdDecompressor();
  ZstdDecompressor(const ZstdDecompressor&) = delete;
  ZstdDecompressor& operator=(const ZstdDecompressor&) = delete;

  // Replaces `out` with the decompression of `in`, which must be exactly
  // `expected_size` bytes. The frame headers are checked against
  // `expected_size` before anything is allocated; throws FormatError
  // ("zstd: ...") on any mismatch or decoding failure.
  void Decompress(ByteSpan in, std::uint64_t expected_size, std::vector<std::uint8_t>& out);

 private:
  struct Ctx;
  std::unique_ptr<Ctx> ctx_;
};

}  // namespace iac::mcap
