// CRC-32 as MCAP uses it (the IEEE 802.3 / zlib CRC: reflected polynomial 0xEDB88320, initial
// value and final XOR 0xFFFFFFFF). Check value: crc32("123456789") = 0xCBF43926.
// Table-driven, eight bytes per step (slicing-by-8): about 1 GB/s on one core.
#pragma once

#include <cstddef>
#include <cstdint>

namespace trustfly::mcap {

// Running CRC over bytes fed in pieces; value() of the pieces equals crc32() of their
// concatenation.
class Crc32 {
 public:
  void update(const void* data, std::size_t size);
  std::uint32_t value() const { return state_ ^ 0xFFFFFFFFu; }
  void reset() { state_ = 0xFFFFFFFFu; }

 private:
  std::uint32_t state_ = 0xFFFFFFFFu;
};

std::uint32_t crc32(const void* data, std::size_t size);

}  // namespace trustfly::mcap
