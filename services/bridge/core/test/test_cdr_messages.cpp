// /cmd_vel from clients: the CDR bytes ROS 2 puts on the wire and the JSON form, with
// non-finite and incomplete input refused.
#include "trustfly/bridge/cdr_messages.hpp"

#include <gtest/gtest.h>

#include <cstring>
#include <limits>
#include <string>

namespace trustfly::bridge {
namespace {

TEST(TwistInput, CdrLayoutIsEncapsulationHeaderThenSixDoublesLittleEndian) {
  const TwistInput t{1.5, 0, 0, 0, 0, -0.25};
  const std::string cdr = encodeTwistCdr(t);
  ASSERT_EQ(cdr.size(), 52u);
  EXPECT_EQ(cdr.substr(0, 4), std::string("\x00\x01\x00\x00", 4));
  // 1.5 = 0x3FF8000000000000, little-endian at offset 4
  EXPECT_EQ(cdr.substr(4, 8), std::string("\x00\x00\x00\x00\x00\x00\xF8\x3F", 8));
  // -0.25 = 0xBFD0000000000000 at offset 4 + 5 * 8
  EXPECT_EQ(cdr.substr(44, 8), std::string("\x00\x00\x00\x00\x00\x00\xD0\xBF", 8));
  const auto back = decodeTwistCdr(cdr);
  ASSERT_TRUE(std::holds_alternative<TwistInput>(back)) << std::get<std::string>(back);
  EXPECT_EQ(std::get<TwistInput>(back).linear_x, 1.5);
  EXPECT_EQ(std::get<TwistInput>(back).angular_z, -0.25);
}

TEST(TwistInput, CdrBigEndianIsReadToo) {
  std::string be("\x00\x00\x00\x00", 4);
  const char one[] = {0x3F, static_cast<char>(0xF0), 0, 0, 0, 0, 0, 0};  // 1.0 big-endian
  be.append(one, 8);
  be.append(40, '\0');
  const auto t = decodeTwistCdr(be);
  ASSERT_TRUE(std::holds_alternative<TwistInput>(t));
  EXPECT_EQ(std::get<TwistInput>(t).linear_x, 1.0);
}

TEST(TwistInput, CdrRefusesWrongSizesEncapsulationsAndNonFiniteValues) {
  const std::string ok = encodeTwistCdr({});
  EXPECT_TRUE(std::holds_alternative<std::string>(decodeTwistCdr(ok.substr(0, 51))));
  EXPECT_TRUE(std::holds_alternative<std::string>(decodeTwistCdr(ok + std::string(4, '\0'))));
  EXPECT_TRUE(std::holds_alternative<TwistInput>(decodeTwistCdr(ok + std::string(3, '\0'))));
  std::string pl = ok;
  pl[1] = 0x03;  // PL_CDR_LE
  EXPECT_TRUE(std::holds_alternative<std::string>(decodeTwistCdr(pl)));
  const auto nan = decodeTwistCdr(encodeTwistCdr({0, 0, 0, 0, 0, std::numeric_limits<double>::quiet_NaN()}));
  ASSERT_TRUE(std::holds_alternative<std::string>(nan));
  EXPECT_NE(std::get<std::string>(nan).find("angular.z"), std::string::npos);
  EXPECT_TRUE(std::holds_alternative<std::string>(
      decodeTwistCdr(encodeTwistCdr({std::numeric_limits<double>::infinity(), 0, 0, 0, 0, 0}))));
}

TEST(TwistInput, JsonTakesLinearAndAngularWithAbsentComponentsZero) {
  const auto t = decodeTwistJson(R"({"linear":{"x":1.25},"angular":{"z":-0.5}})");
  ASSERT_TRUE(std::holds_alternative<TwistInput>(t)) << std::get<std::string>(t);
  EXPECT_EQ(std::get<TwistInput>(t).linear_x, 1.25);
  EXPECT_EQ(std::get<TwistInput>(t).linear_y, 0.0);
  EXPECT_EQ(std::get<TwistInput>(t).angular_z, -0.5);
}

TEST(TwistInput, JsonRefusesMissingWrongAndNonFiniteFields) {
  for (const char* bad : {R"({"linear":{"x":1}})", R"({"angular":{"z":1}})", "[]", "nope",
                          R"({"linear":{"x":"1"},"angular":{}})",
                          R"({"linear":{"x":1},"angular":{"z":null}})",
                          R"({"linear":5,"angular":{}})",
                          R"({"linear":{"x":1e999},"angular":{}})",
                          R"({"linear":{"x":NaN},"angular":{}})",
                          R"({"linear":{"w":1},"angular":{}})",
                          R"({"linear":{},"angular":{},"extra":1})"}) {
    EXPECT_TRUE(std::holds_alternative<std::string>(decodeTwistJson(bad))) << bad;
  }
}

TEST(ClockCdr, SecAndNanosecBecomeNanoseconds) {
  const std::string cdr = encodeClockCdr(12, 500'000'000u);
  ASSERT_EQ(cdr.size(), 12u);
  EXPECT_EQ(cdr, std::string("\x00\x01\x00\x00\x0C\x00\x00\x00\x00\x65\xCD\x1D", 12));
  EXPECT_EQ(decodeClockCdr(cdr), 12'500'000'000ull);
  EXPECT_EQ(decodeClockCdr(std::string("\x00\x00\x00\x00\x00\x00\x00\x02\x00\x00\x00\x03", 12)),
            2'000'000'003ull);  // big-endian
  EXPECT_FALSE(decodeClockCdr(cdr.substr(0, 11)));
  EXPECT_FALSE(decodeClockCdr(encodeClockCdr(-1, 0)));
  EXPECT_FALSE(decodeClockCdr(encodeClockCdr(1, 1'000'000'000u)));
}

}  // namespace
}  // namespace trustfly::bridge
