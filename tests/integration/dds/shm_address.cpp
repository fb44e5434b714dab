#include "shm_address.hpp"

#include <cstdint>
#include <fstream>
#include <sstream>

bool addressInSharedMapping(const void* addr, const std::string& needle) {
  std::ifstream maps("/proc/self/maps");
  const auto a = reinterpret_cast<std::uintptr_t>(addr);
  std::string line;
  while (std::getline(maps, line)) {
    if (line.find(needle) == std::string::npos) {
      continue;
    }
    std::uintptr_t lo = 0, hi = 0;
    char dash = 0;
    std::istringstream is(line);
    is >> std::hex >> lo >> dash >> hi;
    if (a >= lo && a < hi) {
      return true;
    }
  }
  return false;
}
