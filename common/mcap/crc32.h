// CRC-32 as MCAP uses it (the zlib / ISO-HDLC CRC: reflected polynomial
// 0xEDB88320, initial value and final xor 0xFFFFFFFF), computed eight bytes
// at a time from tables.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

namespace iac::mcap {

// A running CRC-32: Update() any number of times, then value().
class Crc32 {
 public:
  void Update(std::span<const std::uint8_t> data);
  std::uint32_t value() const { return ~state_; }
  void Reset() { state_ = 0xFFFFFFFFu; }

 private:
  std::uint32_t state_ = 0xFFFFFFFFu;
};

// CRC-32 of one buffer.
std::uint32_t ComputeCrc32(std::span<const std::uint8_t> data);

}  // namespace iac::mcap
