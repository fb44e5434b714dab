#pragma once
#include <string>
// True when addr lies inside a shared-memory mapping of this process whose path contains
// `needle` (e.g. "/dev/shm/fast_datasharing"), read from /proc/self/maps.
bool addressInSharedMapping(const void* addr, const std::string& needle);
