#include "trustfly/operator/cmd_vel_input.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace trustfly::op {
namespace {

TwistCommand twist(double lx, double az, double lz) {
  TwistCommand t;
  t.linear_x = lx;
  t.angular_z = az;
  t.linear_z = lz;
  return t;
}

TEST(CmdVel, MapsTwistAxesToOperatorCommand) {
  // GIVEN a Twist with every field set to a distinct value
  TwistCommand t{1.1, 7.0, 0.3, 8.0, 9.0, -0.4};
  // WHEN mapped
  const StickCommand c = stickFromTwist(t);
  // THEN linear.x -> v_x, angular.z -> omega, linear.z -> v_z; the rest is ignored
  EXPECT_DOUBLE_EQ(c.forward_mps, 1.1);
  EXPECT_DOUBLE_EQ(c.yaw_rate_radps, -0.4);
  EXPECT_DOUBLE_EQ(c.vertical_mps, 0.3);
}

TEST(CmdVel, ClampsToLimitsAndCountsClamping) {
  CmdVelInput input;  // limits: v_x in [0, 2], |w| <= 1, |v_z| <= 0.75
  ASSERT_TRUE(input.receive(0.0, twist(5.0, -3.0, 2.0)));
  const StickCommand c = input.command(0.01);
  EXPECT_DOUBLE_EQ(c.forward_mps, 2.0);
  EXPECT_DOUBLE_EQ(c.yaw_rate_radps, -1.0);
  EXPECT_DOUBLE_EQ(c.vertical_mps, 0.75);
  EXPECT_EQ(input.channel().clampedCount(), 1u);
  ASSERT_TRUE(input.receive(0.1, twist(-1.0, 0.2, -0.1)));  // reverse clamps to 0
  EXPECT_DOUBLE_EQ(input.command(0.1).forward_mps, 0.0);
  EXPECT_DOUBLE_EQ(input.command(0.1).yaw_rate_radps, 0.2);
  EXPECT_EQ(input.channel().clampedCount(), 2u);
}

TEST(CmdVel, RejectsNonFiniteAndKeepsLastGoodCommand) {
  CmdVelInput input;
  ASSERT_TRUE(input.receive(0.0, twist(1.0, 0.1, 0.0)));
  const double bad[] = {std::nan(""), std::numeric_limits<double>::infinity(),
                        -std::numeric_limits<double>::infinity()};
  int n = 0;
  for (double b : bad) {
    EXPECT_FALSE(input.receive(0.05, twist(b, 0.0, 0.0)));
    EXPECT_FALSE(input.receive(0.05, twist(0.0, b, 0.0)));
    TwistCommand unused_axis = twist(0.5, 0.0, 0.0);
    unused_axis.angular_x = b;  // even an unused field poisons the message
    EXPECT_FALSE(input.receive(0.05, unused_axis));
    n += 3;
  }
  EXPECT_EQ(input.channel().rejectedCount(), static_cast<std::uint64_t>(n));
  EXPECT_EQ(input.channel().receivedCount(), static_cast<std::uint64_t>(n + 1));
  const StickCommand c = input.command(0.06);
  EXPECT_TRUE(c.isFinite());
  EXPECT_DOUBLE_EQ(c.forward_mps, 1.0);
  EXPECT_DOUBLE_EQ(c.yaw_rate_radps, 0.1);
}

TEST(CmdVel, SilentSourceIsStickCentredAfterTimeout) {
  CmdVelInput::Config config;
  config.silence_timeout_s = 0.5;
  CmdVelInput input(config);
  // GIVEN nothing received yet: centred
  EXPECT_EQ(input.command(0.0), centredStick());
  // WHEN a command arrives at t = 1.0 and nothing after it
  ASSERT_TRUE(input.receive(1.0, twist(1.5, 0.3, 0.0)));
  // THEN it holds up to the timeout, and is centred after it (one timeout recorded)
  EXPECT_DOUBLE_EQ(input.command(1.49).forward_mps, 1.5);
  EXPECT_DOUBLE_EQ(input.command(1.5).forward_mps, 1.5);
  EXPECT_EQ(input.command(1.51), centredStick());
  EXPECT_EQ(input.command(3.0), centredStick());
  EXPECT_EQ(input.channel().timeoutCount(), 1u);
  // AND the timeout is not an operator input; the next deflection is one
  EXPECT_EQ(input.channel().inputCount(), 1u);
  ASSERT_TRUE(input.receive(3.1, twist(1.5, 0.3, 0.0)));
  EXPECT_EQ(input.channel().inputCount(), 2u);
  EXPECT_DOUBLE_EQ(input.command(3.2).forward_mps, 1.5);
}

TEST(CmdVel, RepeatedIdenticalMessagesAreOneInput) {
  // teleop_twist_joy republishes the same Twist at its rate while the stick is held
  CmdVelInput input;
  for (int i = 0; i < 50; ++i) ASSERT_TRUE(input.receive(0.02 * i, twist(2.0, 0.5, 0.0)));
  for (int i = 50; i < 100; ++i) ASSERT_TRUE(input.receive(0.02 * i, twist(2.0, 0.0, 0.0)));
  EXPECT_EQ(input.channel().inputCount(), 2u);
  OperatorInputSample s = input.channel().sample(2.0);
  EXPECT_EQ(s.source, InputSource::kRos2CmdVel);
  EXPECT_EQ(s.input_count, 2u);
  EXPECT_TRUE(s.is_new_input);
  EXPECT_FALSE(input.channel().sample(2.01).is_new_input);
  EXPECT_EQ(input.channel().sample(2.02).sequence, 3u);
}

}  // namespace
}  // namespace trustfly::op
