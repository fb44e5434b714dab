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
// when it rounds up to 1e9). A t the wire cannot carry (outside the int32 seconds range, or not
// finite) is clamped to the range's ends, NaN to 0, so no conversion is undefined; no flight
// comes near them.
inline WireTime splitWireTime(double t_s) {
  constexpr double kMin = -2147483648.0;
  constexpr double kMax = 2147483647.0;
  if (std::isnan(t_s)) t_s = 0.0;
  if (t_s < kMin) t_s = kMin;
  if (t_s > kMax) t_s = kMax;
  const double sec = std::floor(t_s);
  long long ns = std::llround((t_s - sec) * 1e9);
  long long s = static_cast<long long>(sec);
  if (ns >= 1000000000LL) {
    ns -= 1000000000LL;
    ++s;
  }
  if (s > 2147483647LL) return {2147483647, 999999999u};
  return {static_cast<std::int32_t>(s), static_cast<std::uint32_t>(ns)};
}

inline double joinWireTime(const WireTime& t) {
  return static_cast<double>(t.sec) + 1e-9 * static_cast<double>(t.nanosec);
}

// The value a reader of a stamp written from t_s sees.
inline double wireTime(double t_s) { return joinWireTime(splitWireTime(t_s)); }

}  // namespace trustfly
