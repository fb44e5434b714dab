#include "trustfly/bridge/cdr_messages.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>

namespace trustfly::bridge {

namespace {

constexpr std::size_t kHeaderBytes = 4;
constexpr std::size_t kBodyBytes = 6 * sizeof(double);

double readDouble(const char* p, bool little_endian) {
  unsigned char b[8];
  std::memcpy(b, p, 8);
  std::uint64_t bits = 0;
  for (int i = 0; i < 8; ++i) {
    const int shift = little_endian ? 8 * i : 8 * (7 - i);
    bits |= static_cast<std::uint64_t>(b[i]) << shift;
  }
  double v;
  std::memcpy(&v, &bits, sizeof(v));
  return v;
}

std::string checkFinite(const TwistInput& t) {
  const double values[] = {t.linear_x, t.linear_y, t.linear_z, t.angular_x, t.angular_y, t.angular_z};
  const char* names[] = {"linear.x", "linear.y", "linear.z", "angular.x", "angular.y", "angular.z"};
  for (int i = 0; i < 6; ++i) {
    if (!std::isfinite(values[i])) return std::string("Twist ") + names[i] + " is not finite";
  }
  return {};
}

}  // namespace

std::variant<TwistInput, std::string> decodeTwistCdr(std::string_view payload) {
  if (payload.size() < kHeaderBytes + kBodyBytes || payload.size() > kHeaderBytes + kBodyBytes + 3) {
    return "CDR Twist must be " + std::to_string(kHeaderBytes + kBodyBytes) +
           " bytes (encapsulation header + 6 float64), got " + std::to_string(payload.size());
  }
  const auto kind0 = static_cast<unsigned char>(payload[0]);
  const auto kind1 = static_cast<unsigned char>(payload[1]);
  if (kind0 != 0x00 || (kind1 != 0x00 && kind1 != 0x01)) {
    char text[96];
    std::snprintf(text, sizeof(text),
                  "CDR Twist: unsupported encapsulation %02x %02x (need CDR_BE 00 00 or CDR_LE 00 01)",
                  kind0, kind1);
    return std::string(text);
  }
  const bool le = kind1 == 0x01;
  const char* body = payload.data() + kHeaderBytes;
  TwistInput t;
  t.linear_x = readDouble(body + 0, le);
  t.linear_y = readDouble(body + 8, le);
  t.linear_z = readDouble(body + 16, le);
  t.angular_x = readDouble(body + 24, le);
  t.angular_y = readDouble(body + 32, le);
  t.angular_z = readDouble(body + 40, le);
  if (std::string e = checkFinite(t); !e.empty()) return e;
  return t;
}

std::variant<TwistInput, std::string> decodeTwistJson(std::string_view payload) {
  using nlohmann::json;
  const json j = json::parse(payload.begin(), payload.end(), nullptr, false);
  if (j.is_discarded() || !j.is_object()) return std::string("JSON Twist is not a JSON object");
  for (const auto& item : j.items()) {
    if (item.key() != "linear" && item.key() != "angular") {
      return "JSON Twist: unknown field '" + item.key() + "'";
    }
  }
  TwistInput t;
  const auto vector = [&](const char* name, double* x, double* y, double* z) -> std::string {
    const auto it = j.find(name);
    if (it == j.end()) return std::string("JSON Twist: missing field '") + name + "'";
    if (!it->is_object()) return std::string("JSON Twist: '") + name + "' must be an object";
    double* out[] = {x, y, z};
    const char* keys[] = {"x", "y", "z"};
    for (const auto& item : it->items()) {
      if (item.key() != "x" && item.key() != "y" && item.key() != "z") {
        return std::string("JSON Twist: unknown field '") + name + "." + item.key() + "'";
      }
    }
    for (int k = 0; k < 3; ++k) {
      const auto v = it->find(keys[k]);
      if (v == it->end()) continue;
      if (!v->is_number()) {
        return std::string("JSON Twist: '") + name + "." + keys[k] + "' must be a number";
      }
      *out[k] = v->get<double>();
    }
    return {};
  };
  if (std::string e = vector("linear", &t.linear_x, &t.linear_y, &t.linear_z); !e.empty()) return e;
  if (std::string e = vector("angular", &t.angular_x, &t.angular_y, &t.angular_z); !e.empty()) return e;
  if (std::string e = checkFinite(t); !e.empty()) return e;
  return t;
}

std::string encodeTwistCdr(const TwistInput& t) {
  std::string out = {'\x00', '\x01', '\x00', '\x00'};
  for (double v : {t.linear_x, t.linear_y, t.linear_z, t.angular_x, t.angular_y, t.angular_z}) {
    std::uint64_t bits;
    std::memcpy(&bits, &v, sizeof(bits));
    for (int i = 0; i < 8; ++i) out.push_back(static_cast<char>((bits >> (8 * i)) & 0xFFu));
  }
  return out;
}

std::optional<std::uint64_t> decodeClockCdr(std::string_view payload) {
  if (payload.size() < kHeaderBytes + 8 || static_cast<unsigned char>(payload[0]) != 0x00) {
    return std::nullopt;
  }
  const auto kind = static_cast<unsigned char>(payload[1]);
  if (kind != 0x00 && kind != 0x01) return std::nullopt;
  const bool le = kind == 0x01;
  const auto u32 = [&](std::size_t at) {
    std::uint32_t v = 0;
    for (int i = 0; i < 4; ++i) {
      const auto b = static_cast<std::uint32_t>(static_cast<unsigned char>(payload[at + i]));
      v |= b << (le ? 8 * i : 8 * (3 - i));
    }
    return v;
  };
  const auto sec = static_cast<std::int32_t>(u32(kHeaderBytes));
  const std::uint32_t nanosec = u32(kHeaderBytes + 4);
  if (sec < 0 || nanosec >= 1'000'000'000u) return std::nullopt;
  return static_cast<std::uint64_t>(sec) * 1'000'000'000ull + nanosec;
}

std::string encodeClockCdr(std::int32_t sec, std::uint32_t nanosec) {
  std::string out = {'\x00', '\x01', '\x00', '\x00'};
  const auto put = [&](std::uint32_t v) {
    for (int i = 0; i < 4; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xFFu));
  };
  put(static_cast<std::uint32_t>(sec));
  put(nanosec);
  return out;
}

}  // namespace trustfly::bridge
