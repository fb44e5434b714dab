// JoystickInput driven by SDL's virtual joystick inside the test process: no device, no display
// (only the video-less joystick subsystems are initialised; the video driver is set to dummy
// anyway). The virtual controller uses SDL's standard layout: axis i is SDL_GameControllerAxis i,
// button i is SDL_GameControllerButton i.
#include "trustfly/operator/joystick_config.hpp"
#include "trustfly/operator/joystick_input.hpp"

#include <SDL.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>

namespace trustfly::op {
namespace {

constexpr double kFull = 32767.0;

class VirtualJoystickTest : public ::testing::Test {
 protected:
  void SetUp() override {
    SDL_SetHint(SDL_HINT_VIDEODRIVER, "dummy");
    // Only the virtual device (vendor 0, product 0) counts as a controller: a real pad plugged
    // into the machine running the tests must not take its place.
    SDL_SetHint(SDL_HINT_GAMECONTROLLER_IGNORE_DEVICES_EXCEPT, "0x0000/0x0000");
    makeInput(JoystickConfig{}, CommandLimits{});
  }

  void TearDown() override {
    detach();
    input_.reset();
  }

  void makeInput(const JoystickConfig& config, const CommandLimits& limits) {
    detach();
    input_.reset();
    input_ = std::make_unique<JoystickInput>(config, limits, StickDeadBand{});
  }

  // Plugs the virtual controller in (every axis centred, every button up).
  void attach() {
    ASSERT_EQ(joystick_, nullptr);
    index_ = SDL_JoystickAttachVirtual(SDL_JOYSTICK_TYPE_GAMECONTROLLER, SDL_CONTROLLER_AXIS_MAX,
                                       SDL_CONTROLLER_BUTTON_MAX, 0);
    ASSERT_GE(index_, 0) << SDL_GetError();
    joystick_ = SDL_JoystickOpen(index_);  // the test's own handle, to move the sticks
    ASSERT_NE(joystick_, nullptr) << SDL_GetError();
  }

  // Unplugs it.
  void detach() {
    if (joystick_ == nullptr) return;
    SDL_JoystickClose(joystick_);
    joystick_ = nullptr;
    SDL_JoystickDetachVirtual(index_);
  }

  void axis(SDL_GameControllerAxis a, double fraction) {
    ASSERT_EQ(SDL_JoystickSetVirtualAxis(joystick_, a, static_cast<Sint16>(fraction * kFull)), 0)
        << SDL_GetError();
  }
  void button(SDL_GameControllerButton b, bool down) {
    ASSERT_EQ(SDL_JoystickSetVirtualButton(joystick_, b, down ? 1 : 0), 0) << SDL_GetError();
  }

  // The value the source computes for a raw fraction: quantised as SDL stores it.
  static double shaped(double fraction, double dead_zone) {
    return applyDeadZone(static_cast<Sint16>(fraction * kFull) / kFull, dead_zone);
  }

  std::unique_ptr<JoystickInput> input_;
  SDL_Joystick* joystick_{nullptr};
  int index_{-1};
};

TEST_F(VirtualJoystickTest, NoDeviceGivesTheCentredStickAndNoInput) {
  // GIVEN no controller WHEN polled THEN centred, not connected, nothing counted
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(input_->poll(), centredStick());
  }
  EXPECT_FALSE(input_->connected());
  EXPECT_EQ(input_->status().input_count, 0u);
  EXPECT_EQ(input_->status().polls, 3u);
  EXPECT_EQ(input_->controllerName(), "");
}

TEST_F(VirtualJoystickTest, ControllerPluggedInLaterIsOpened) {
  input_->poll();
  ASSERT_FALSE(input_->connected());
  // WHEN a controller is plugged in after start THEN the next poll opens it
  attach();
  input_->poll();
  EXPECT_TRUE(input_->connected());
  EXPECT_EQ(input_->status().connects, 1u);
  EXPECT_FALSE(input_->controllerName().empty());
}

TEST_F(VirtualJoystickTest, AxesMapToForwardYawClimbWithDeadZoneAndScales) {
  attach();
  const JoystickConfig c;  // righty/leftx/lefty, all inverted, dead zone 0.15
  button(SDL_CONTROLLER_BUTTON_LEFTSHOULDER, true);
  // GIVEN the right stick pushed 60 % away, the left stick 50 % right and 40 % away
  axis(SDL_CONTROLLER_AXIS_RIGHTY, -0.6);
  axis(SDL_CONTROLLER_AXIS_LEFTX, 0.5);
  axis(SDL_CONTROLLER_AXIS_LEFTY, -0.4);
  const StickCommand cmd = input_->poll();
  // THEN forward > 0, a right turn (omega < 0), a climb, each dead-zoned and scaled
  EXPECT_NEAR(cmd.forward_mps, shaped(0.6, 0.15) * c.max_forward_mps, 1e-12);
  EXPECT_NEAR(cmd.yaw_rate_radps, -shaped(0.5, 0.15) * c.max_yaw_rate_radps, 1e-12);
  EXPECT_NEAR(cmd.vertical_mps, shaped(0.4, 0.15) * c.max_vertical_mps, 1e-12);
  EXPECT_NEAR(shaped(0.6, 0.15), (0.6 - 0.15) / 0.85, 1e-4);
  EXPECT_GT(cmd.forward_mps, 0.0);
  EXPECT_LT(cmd.yaw_rate_radps, 0.0);
  EXPECT_GT(cmd.vertical_mps, 0.0);

  // WHEN every stick is inside the dead zone THEN zero
  axis(SDL_CONTROLLER_AXIS_RIGHTY, -0.14);
  axis(SDL_CONTROLLER_AXIS_LEFTX, 0.1);
  axis(SDL_CONTROLLER_AXIS_LEFTY, 0.05);
  EXPECT_EQ(input_->poll(), centredStick());

  // WHEN fully deflected THEN the maxima; pulled back THEN no reverse (v_x >= 0, the limits)
  axis(SDL_CONTROLLER_AXIS_RIGHTY, -1.0);
  axis(SDL_CONTROLLER_AXIS_LEFTX, -1.0);
  axis(SDL_CONTROLLER_AXIS_LEFTY, 1.0);
  const StickCommand full = input_->poll();
  EXPECT_DOUBLE_EQ(full.forward_mps, c.max_forward_mps);
  EXPECT_DOUBLE_EQ(full.yaw_rate_radps, c.max_yaw_rate_radps);
  EXPECT_DOUBLE_EQ(full.vertical_mps, -c.max_vertical_mps);
  axis(SDL_CONTROLLER_AXIS_RIGHTY, 1.0);
  EXPECT_DOUBLE_EQ(input_->poll().forward_mps, 0.0);
  EXPECT_TRUE(input_->status().deadman_held);
  EXPECT_GE(input_->status().clamped, 1u);  // the reverse request was clamped to 0
}

TEST_F(VirtualJoystickTest, AxisMapAndScalesComeFromTheConfig) {
  JoystickConfig c;
  c.forward = {"lefttrigger", false};
  c.yaw = {"rightx", false};
  c.climb = {"righty", true};
  c.deadman_button = "a";
  c.turbo_button = "none";
  c.dead_zone_fraction = 0.0;
  c.max_forward_mps = 0.8;
  c.max_yaw_rate_radps = 0.5;
  c.max_vertical_mps = 0.25;
  makeInput(c, CommandLimits{});
  attach();
  button(SDL_CONTROLLER_BUTTON_A, true);
  axis(SDL_CONTROLLER_AXIS_TRIGGERLEFT, 1.0);
  axis(SDL_CONTROLLER_AXIS_RIGHTX, 0.5);
  axis(SDL_CONTROLLER_AXIS_RIGHTY, -1.0);
  axis(SDL_CONTROLLER_AXIS_LEFTY, -1.0);  // not mapped any more
  const StickCommand cmd = input_->poll();
  EXPECT_DOUBLE_EQ(cmd.forward_mps, 0.8);
  EXPECT_NEAR(cmd.yaw_rate_radps, shaped(0.5, 0.0) * 0.5, 1e-12);
  EXPECT_DOUBLE_EQ(cmd.vertical_mps, 0.25);
  // The old deadman does nothing now.
  button(SDL_CONTROLLER_BUTTON_A, false);
  button(SDL_CONTROLLER_BUTTON_LEFTSHOULDER, true);
  EXPECT_EQ(input_->poll(), centredStick());
}

TEST_F(VirtualJoystickTest, NothingWithoutTheDeadman) {
  attach();
  // GIVEN sticks deflected and turbo held but no deadman WHEN polled THEN centred, no input
  axis(SDL_CONTROLLER_AXIS_RIGHTY, -1.0);
  axis(SDL_CONTROLLER_AXIS_LEFTX, 1.0);
  axis(SDL_CONTROLLER_AXIS_LEFTY, -1.0);
  button(SDL_CONTROLLER_BUTTON_RIGHTSHOULDER, true);
  for (int i = 0; i < 5; ++i) {
    EXPECT_EQ(input_->poll(), centredStick());
  }
  EXPECT_TRUE(input_->connected());
  EXPECT_FALSE(input_->status().deadman_held);
  EXPECT_EQ(input_->status().input_count, 0u);
}

TEST_F(VirtualJoystickTest, ReleasingTheDeadmanCentresAtOnce) {
  attach();
  axis(SDL_CONTROLLER_AXIS_RIGHTY, -0.8);
  axis(SDL_CONTROLLER_AXIS_LEFTX, -0.8);
  button(SDL_CONTROLLER_BUTTON_LEFTSHOULDER, true);
  const StickCommand held = input_->poll();
  ASSERT_GT(held.forward_mps, 0.5);
  ASSERT_GT(held.yaw_rate_radps, 0.5);
  EXPECT_EQ(input_->status().input_count, 1u);
  // WHEN the deadman is let go, sticks still deflected THEN the very next poll is centred
  button(SDL_CONTROLLER_BUTTON_LEFTSHOULDER, false);
  EXPECT_EQ(input_->poll(), centredStick());
  EXPECT_EQ(input_->status().deadman_releases, 1u);
  // The pilot's release is an input (the held command changed), as teleop_twist_joy's zero Twist
  EXPECT_EQ(input_->status().input_count, 2u);
  // AND held again THEN the deflection is back
  button(SDL_CONTROLLER_BUTTON_LEFTSHOULDER, true);
  EXPECT_EQ(input_->poll(), held);
  EXPECT_EQ(input_->status().input_count, 3u);
}

TEST_F(VirtualJoystickTest, TurboScalesForwardSpeedOnlyWithinTheLimits) {
  CommandLimits limits;
  limits.max_forward_mps = 1.5;
  makeInput(JoystickConfig{}, limits);  // max_forward_mps 1.0, turbo x2
  attach();
  button(SDL_CONTROLLER_BUTTON_LEFTSHOULDER, true);
  axis(SDL_CONTROLLER_AXIS_RIGHTY, -0.5);
  axis(SDL_CONTROLLER_AXIS_LEFTX, 0.5);
  const StickCommand normal = input_->poll();
  button(SDL_CONTROLLER_BUTTON_RIGHTSHOULDER, true);
  const StickCommand turbo = input_->poll();
  EXPECT_TRUE(input_->status().turbo_held);
  EXPECT_NEAR(turbo.forward_mps, 2.0 * normal.forward_mps, 1e-12);
  EXPECT_DOUBLE_EQ(turbo.yaw_rate_radps, normal.yaw_rate_radps);  // only forward is scaled
  EXPECT_EQ(input_->status().clamped, 0u);
  // Full forward with turbo would be 2.0 m/s: clamped to operator.limits (1.5)
  axis(SDL_CONTROLLER_AXIS_RIGHTY, -1.0);
  EXPECT_DOUBLE_EQ(input_->poll().forward_mps, 1.5);
  EXPECT_EQ(input_->status().clamped, 1u);
  button(SDL_CONTROLLER_BUTTON_RIGHTSHOULDER, false);
  EXPECT_DOUBLE_EQ(input_->poll().forward_mps, 1.0);
}

TEST_F(VirtualJoystickTest, UnpluggingCentresTheStickWithoutCountingAndReplugReopens) {
  attach();
  button(SDL_CONTROLLER_BUTTON_LEFTSHOULDER, true);
  axis(SDL_CONTROLLER_AXIS_RIGHTY, -1.0);
  axis(SDL_CONTROLLER_AXIS_LEFTY, -1.0);
  ASSERT_GT(input_->poll().forward_mps, 0.0);
  const std::uint64_t inputs = input_->status().input_count;
  // WHEN the controller goes away with the deadman held THEN centred at the next poll
  detach();
  EXPECT_EQ(input_->poll(), centredStick());
  EXPECT_FALSE(input_->connected());
  EXPECT_FALSE(input_->status().deadman_held);
  EXPECT_EQ(input_->status().disconnects, 1u);
  // The machine centred it, not the pilot: no input; the held command is centred, so the next
  // deflection counts.
  EXPECT_EQ(input_->status().input_count, inputs);
  EXPECT_EQ(input_->counter().held(), centredStick());
  EXPECT_EQ(input_->poll(), centredStick());
  // WHEN plugged in again THEN reopened, centred until the sticks move with the deadman held
  attach();
  EXPECT_EQ(input_->poll(), centredStick());
  EXPECT_TRUE(input_->connected());
  EXPECT_EQ(input_->status().connects, 2u);
  button(SDL_CONTROLLER_BUTTON_LEFTSHOULDER, true);
  axis(SDL_CONTROLLER_AXIS_RIGHTY, -1.0);
  EXPECT_DOUBLE_EQ(input_->poll().forward_mps, 1.0);
  EXPECT_EQ(input_->status().input_count, inputs + 1);
}

TEST(JoystickDeadZone, RescalesContinuouslyAndRejectsNonFinite) {
  EXPECT_EQ(applyDeadZone(0.1, 0.2), 0.0);
  EXPECT_EQ(applyDeadZone(-0.2, 0.2), 0.0);
  EXPECT_NEAR(applyDeadZone(0.2 + 1e-9, 0.2), 0.0, 1e-8);  // continuous at the edge
  EXPECT_DOUBLE_EQ(applyDeadZone(0.6, 0.2), 0.5);
  EXPECT_DOUBLE_EQ(applyDeadZone(-0.6, 0.2), -0.5);
  EXPECT_DOUBLE_EQ(applyDeadZone(1.0, 0.2), 1.0);
  EXPECT_DOUBLE_EQ(applyDeadZone(-1.5, 0.2), -1.0);  // clamped to full travel
  EXPECT_DOUBLE_EQ(applyDeadZone(0.3, 0.0), 0.3);
  EXPECT_EQ(applyDeadZone(std::nan(""), 0.1), 0.0);
  EXPECT_EQ(applyDeadZone(INFINITY, 0.1), 0.0);
}

std::string errorOf(const std::string& yaml) {
  try {
    ConfigReader reader(YAML::Load(yaml), "joystick");
    loadJoystickConfig(reader);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(JoystickConfigFile, ShippedFileIsTheDefaults) {
  const JoystickConfig f = loadJoystickConfigFile(TRUSTFLY_JOYSTICK_YAML);
  const JoystickConfig d;
  EXPECT_EQ(f.forward.axis, d.forward.axis);
  EXPECT_EQ(f.forward.inverted, d.forward.inverted);
  EXPECT_EQ(f.yaw.axis, d.yaw.axis);
  EXPECT_EQ(f.yaw.inverted, d.yaw.inverted);
  EXPECT_EQ(f.climb.axis, d.climb.axis);
  EXPECT_EQ(f.climb.inverted, d.climb.inverted);
  EXPECT_EQ(f.deadman_button, d.deadman_button);
  EXPECT_EQ(f.turbo_button, d.turbo_button);
  EXPECT_DOUBLE_EQ(f.dead_zone_fraction, d.dead_zone_fraction);
  EXPECT_DOUBLE_EQ(f.max_forward_mps, d.max_forward_mps);
  EXPECT_DOUBLE_EQ(f.turbo_forward_scale, d.turbo_forward_scale);
  EXPECT_DOUBLE_EQ(f.max_yaw_rate_radps, d.max_yaw_rate_radps);
  EXPECT_DOUBLE_EQ(f.max_vertical_mps, d.max_vertical_mps);
}

TEST(JoystickConfigFile, ReadsEveryKey) {
  ConfigReader reader(YAML::Load("axes: {forward: {axis: lefty, inverted: true},\n"
                                 "       yaw: {axis: rightx, inverted: false},\n"
                                 "       climb: {axis: righttrigger}}\n"
                                 "buttons: {deadman: a, turbo: none}\n"
                                 "dead_zone_fraction: 0.05\nmax_forward_mps: 1.5\n"
                                 "turbo_forward_scale: 1.2\nmax_yaw_rate_radps: 0.7\n"
                                 "max_vertical_mps: 0.3\n"),
                      "joystick");
  const JoystickConfig c = loadJoystickConfig(reader);
  EXPECT_EQ(c.forward.axis, "lefty");
  EXPECT_TRUE(c.forward.inverted);
  EXPECT_EQ(c.yaw.axis, "rightx");
  EXPECT_FALSE(c.yaw.inverted);
  EXPECT_EQ(c.climb.axis, "righttrigger");
  EXPECT_TRUE(c.climb.inverted);  // default kept
  EXPECT_EQ(c.deadman_button, "a");
  EXPECT_EQ(c.turbo_button, "none");
  EXPECT_DOUBLE_EQ(c.dead_zone_fraction, 0.05);
  EXPECT_DOUBLE_EQ(c.max_forward_mps, 1.5);
  EXPECT_DOUBLE_EQ(c.turbo_forward_scale, 1.2);
  EXPECT_DOUBLE_EQ(c.max_yaw_rate_radps, 0.7);
  EXPECT_DOUBLE_EQ(c.max_vertical_mps, 0.3);
}

TEST(JoystickConfigFile, BadConfigIsRefusedNamingTheKey) {
  struct Case {
    const char* yaml;
    const char* key;
  };
  const Case cases[] = {
      {"axes: {forward: {axis: throttle}}", "joystick.axes.forward.axis"},
      {"axes: {yaw: {axis: LeftX}}", "joystick.axes.yaw.axis"},
      {"axes: {climb: {axis: righty}}", "joystick.axes.climb.axis"},  // = forward's axis
      {"axes: {yaw: {axis: righty}}", "joystick.axes.yaw.axis"},
      {"axes: {forward: {axis: righty, inverted: maybe}}", "joystick.axes.forward.inverted"},
      {"axes: {forward: {axis: righty, scale: 2}}", "joystick.axes.forward.scale"},
      {"axes: {roll: {axis: rightx}}", "joystick.axes.roll"},
      {"buttons: {deadman: none}", "joystick.buttons.deadman"},
      {"buttons: {deadman: trigger}", "joystick.buttons.deadman"},
      {"buttons: {turbo: leftshoulder}", "joystick.buttons.turbo"},  // = the deadman
      {"buttons: {enable: a}", "joystick.buttons.enable"},
      {"dead_zone_fraction: 0.95", "joystick.dead_zone_fraction"},
      {"dead_zone_fraction: -0.1", "joystick.dead_zone_fraction"},
      {"max_forward_mps: 2.5", "joystick.max_forward_mps"},
      {"turbo_forward_scale: 0.5", "joystick.turbo_forward_scale"},
      {"max_yaw_rate_radps: fast", "joystick.max_yaw_rate_radps"},
      {"max_vertical_mps: -1", "joystick.max_vertical_mps"},
      {"max_speed_mps: 1", "joystick.max_speed_mps"},
  };
  for (const Case& c : cases) {
    const std::string error = errorOf(c.yaml);
    EXPECT_NE(error.find(c.key), std::string::npos) << c.yaml << " -> '" << error << "'";
  }
}

TEST(JoystickConfigFile, FileWithoutTheSectionAndBadConstructorConfigAreRefused) {
  const std::string path = ::testing::TempDir() + "trustfly_joystick_no_section.yaml";
  {
    std::FILE* f = std::fopen(path.c_str(), "w");
    ASSERT_NE(f, nullptr);
    std::fputs("operator: {}\n", f);
    std::fclose(f);
  }
  try {
    loadJoystickConfigFile(path);
    ADD_FAILURE() << "no joystick: section accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("joystick"), std::string::npos) << e.what();
  }
  std::remove(path.c_str());

  JoystickConfig bad;
  bad.climb.axis = bad.yaw.axis;
  try {
    JoystickInput input(bad, CommandLimits{}, StickDeadBand{});
    ADD_FAILURE() << "a config with one axis on yaw and climb accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("joystick.axes.climb.axis"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace trustfly::op
