#include "common/mcap/compression.h"

#include <zstd.h>

#include <string>

namespace iac::mcap {

struct ZstdCompressor::Ctx {
  ZSTD_CCtx* c = ZSTD_createCCtx();
  ~Ctx() { ZSTD_freeCCtx(c); }
};

ZstdCompressor::ZstdCompressor(int level) : ctx_(std::make_unique<Ctx>()), level_(level) {
  if (ctx_->c == nullptr) throw McapError("zstd: cannot create a compression context");
}

ZstdCompressor::~ZstdCompressor() = default;

void ZstdCompressor::Compress(ByteSpan in, std::vector<std::uint8_t>& out) {
  out.resize(ZSTD_compressBound(in.size()));
  const std::size_t n =
      ZSTD_compressCCtx(ctx_->c, out.data(), out.size(), in.data(), in.size(), level_);
  if (ZSTD_isError(n))
    throw McapError(std::string("zstd: compression failed: ") + ZSTD_getErrorName(n));
  out.resize(n);
}

struct ZstdDecompressor::Ctx {
  ZSTD_DCtx* d = ZSTD_createDCtx();
  ~Ctx() { ZSTD_freeDCtx(d); }
};

ZstdDecompressor::ZstdDecompressor() : ctx_(std::make_unique<Ctx>()) {
  if (ctx_->d == nullptr) throw McapError("zstd: cannot create a decompression context");
}

ZstdDecompressor::~ZstdDecompressor() = default;

void ZstdDecompressor::Decompress(ByteSpan in, std::uint64_t expected_size,
                                  std::vector<std::uint8_t>& out) {
  // Walks the frame headers (no decoding): a size that disagrees with the
  // chunk's uncompressed_size is caught before the buffer is allocated.
  if (in.empty()) {
    if (expected_size != 0) throw FormatError("zstd: the compressed records are empty");
    out.clear();
    return;
  }
  std::uint64_t declared = 0;
  bool unknown = false;
  for (std::size_t pos = 0; pos < in.size();) {
    const unsigned long long frame = ZSTD_getFrameContentSize(in.data() + pos, in.size() - pos);
    if (frame == ZSTD_CONTENTSIZE_ERROR) {
      throw FormatError("zstd: no valid zstd frame at byte " + std::to_string(pos) +
                        " of the compressed records");
    }
    if (frame == ZSTD_CONTENTSIZE_UNKNOWN) {
      unknown = true;
    } else if (frame > expected_size - declared) {
      throw FormatError("zstd: the frames hold more than the chunk's uncompressed_size of " +
                        std::to_string(expected_size) + " bytes");
    } else {
      declared += frame;
    }
    const std::size_t n = ZSTD_findFrameCompressedSize(in.data() + pos, in.size() - pos);
    if (ZSTD_isError(n) || n == 0) {
      throw FormatError("zstd: frame at byte " + std::to_string(pos) +
                        " of the compressed records is cut short");
    }
    pos += n;
  }
  // No zstd block expands by more than 128 KiB per 4 bytes (an RLE block):
  // without declared sizes this bounds what the frames can hold.
  if (unknown && expected_size / 32768 > in.size()) {
    throw FormatError("zstd: " + std::to_string(in.size()) +
                      " compressed bytes cannot hold the chunk's " + std::to_string(expected_size) +
                      " uncompressed bytes");
  }
  if (!unknown && declared != expected_size) {
    throw FormatError(
        "zstd: the frames hold " + std::to_string(declared) +
        " bytes but the chunk says uncompressed_size = " + std::to_string(expected_size));
  }
  out.resize(static_cast<std::size_t>(expected_size));
  const std::size_t n = ZSTD_decompressDCtx(ctx_->d, out.data(), out.size(), in.data(), in.size());
  if (ZSTD_isError(n))
    throw FormatError(std::string("zstd: decompression failed: ") + ZSTD_getErrorName(n));
  if (n != expected_size) {
    throw FormatError("zstd: decompressed " + std::to_string(n) + " bytes, expected " +
                      std::to_string(expected_size));
  }
}

}  // namespace iac::mcap
