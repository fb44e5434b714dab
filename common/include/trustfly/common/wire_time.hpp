// Sim time as the wire carries it: builtin_interfaces/Time (whole seconds + nanoseconds). Every
// stamp a service reads has been through this split, so its value is wireTime(t), not t. The
// batch mission applies wireTime() to the same times, which makes it compute bit for bit what the
// distributed services compute (docs/loop.md, "Batch and distributed"). DDS-free: the DDS
// conversions (trustfly/dds/convert.hpp timeToMsg/timeFromMsg) are built on these two functions.
#pragma once

#include <cmath>
#include <cstdint>

namespace trustfly {

struct WireTime {
  std::int32_t sec{0};
  std::uint32_t nanosec{0};  // < 1e9
};

// Whole seconds (floor) and the remainder rounded to the nearest nanosecond (carried into sec
// when it rounds up to 1e9). Finite t within the int32 seconds range.
inline WireTime splitWireTime(double t_s) {
  const double sec = std::floor(t_s);
  long long ns = std::llround((t_s - sec) * 1e9);
  long long s = static_cast<long long>(sec);
  if (ns >= 1000000000LL) {
    ns -= 1000000000LL;
    ++s;
  }
  return {static_cast<std::int32_t>(s), static_cast<std::uint32_t>(ns)};
}

inline double joinWireTime(const WireTime& t) {
  return static_cast<double>(t.sec) + 1e-9 * static_cast<double>(t.nanosec);
}

// The value a reader of a stamp written from t_s sees.
inline double wireTime(double t_s) { return joinWireTime(splitWireTime(t_s)); }

}  // namespace trustfly
