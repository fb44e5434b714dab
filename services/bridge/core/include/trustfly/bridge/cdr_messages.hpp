// The two ROS 2 messages the bridge reads itself (everything else it forwards as bytes):
// rosgraph_msgs/msg/Clock from /clock (for Time frames), and geometry_msgs/msg/Twist from a
// client's publish on /cmd_vel, in either supported encoding:
//   "cdr":  the serialized message as ROS 2 puts it on the wire: a 4-byte encapsulation header
//           (0x00 0x01 CDR little-endian or 0x00 0x00 big-endian, 2 option bytes) followed by
//           six float64 (linear x y z, angular x y z); 52 bytes, up to 3 bytes of end padding.
//   "json": {"linear": {"x": .., "y": .., "z": ..}, "angular": {"x": .., "y": .., "z": ..}};
//           both objects required, a component left out is 0, any other key is refused.
// Every component must be finite. Errors are returned as text (no exception).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <variant>

namespace trustfly::bridge {

struct TwistInput {
  double linear_x{0}, linear_y{0}, linear_z{0};    // m/s, body frame (REP 103)
  double angular_x{0}, angular_y{0}, angular_z{0};  // rad/s
};

std::variant<TwistInput, std::string> decodeTwistCdr(std::string_view payload);
std::variant<TwistInput, std::string> decodeTwistJson(std::string_view payload);
// The CDR little-endian encoding of the twist (52 bytes), what decodeTwistCdr reads.
std::string encodeTwistCdr(const TwistInput& twist);

// rosgraph_msgs/msg/Clock as CDR (encapsulation header, int32 sec, uint32 nanosec): the time
// in nanoseconds, or nullopt for a short payload, an unknown encapsulation, a negative sec or
// nanosec >= 1e9.
std::optional<std::uint64_t> decodeClockCdr(std::string_view payload);
std::string encodeClockCdr(std::int32_t sec, std::uint32_t nanosec);

}  // namespace trustfly::bridge
