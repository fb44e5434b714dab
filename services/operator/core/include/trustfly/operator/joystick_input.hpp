// A gamepad or joystick on this machine as an operator input, through SDL2's GameController API
// (a device SDL has a controller mapping for: Xbox, PlayStation, Switch Pro and most USB pads are
// built in; others via SDL_GAMECONTROLLERCONFIG / SDL_GAMECONTROLLERCONFIG_FILE).
// poll() pumps SDL's events, opens the first controller when none is open (also one plugged in
// later), reads the axes and buttons named in JoystickConfig and turns them into the stick
// command:
//   - deadman button not held, no controller, or the controller unplugged: the centred stick,
//     from the poll that sees it;
//   - else per command axis: raw / 32767, sign flipped when inverted, dead zone removed and the
//     rest rescaled to [-1, 1] (applyDeadZone), times the axis' maximum; forward also times
//     turbo_forward_scale while the turbo button is held; then sanitizeCommand(limits).
// Inputs are counted as for every other source (InputCounter): each poll's command is observed,
// so releasing the deadman counts as an input when it centres a deflected stick, while a
// controller that goes away (or none there) centres the held command without counting, as a
// silent /cmd_vel does. Only the video-less joystick subsystems are initialised: no display is
// needed. One instance per process, used from one thread (SDL's event queue is global).
// This header does not include SDL.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "trustfly/operator/input_counter.hpp"
#include "trustfly/operator/joystick_config.hpp"
#include "trustfly/operator/stick_command.hpp"

namespace trustfly::op {

// |deflection| <= dead_zone_fraction -> 0; beyond it the rest of the travel is rescaled to reach
// +-1 at full deflection (continuous at the edge). `deflection` is clamped to [-1, 1] first;
// non-finite -> 0.
double applyDeadZone(double deflection, double dead_zone_fraction);

// What the source holds after a poll (copied to the node, which publishes it).
struct JoystickStatus {
  StickCommand command;         // sanitised; the centred stick unless connected && deadman_held
  std::uint64_t input_count{0};  // InputCounter::count()
  bool connected{false};        // a controller is open
  bool deadman_held{false};
  bool turbo_held{false};
  std::uint64_t polls{0};
  std::uint64_t connects{0};          // controllers opened
  std::uint64_t disconnects{0};       // open controllers that went away
  std::uint64_t deadman_releases{0};  // deadman let go while a controller was open
  std::uint64_t clamped{0};           // commands sanitizeCommand clamped to the limits
};

class JoystickInput {
 public:
  // Validates `config` (ConfigError naming the joystick.* key) and initialises SDL's game
  // controller subsystem without its signal handlers (the service keeps SIGINT/SIGTERM). Throws
  // std::runtime_error with SDL's message when SDL cannot be initialised. Opens nothing yet.
  JoystickInput(const JoystickConfig& config, const CommandLimits& limits,
                const StickDeadBand& dead_band);
  ~JoystickInput();
  JoystickInput(const JoystickInput&) = delete;
  JoystickInput& operator=(const JoystickInput&) = delete;

  // Pumps SDL's events (hot-plug), reads the controller, updates and returns the command in
  // force. Never throws.
  const StickCommand& poll();

  const JoystickStatus& status() const { return status_; }
  const StickCommand& command() const { return status_.command; }
  bool connected() const { return status_.connected; }
  // The open controller's name ("" when none).
  const std::string& controllerName() const { return name_; }
  const InputCounter& counter() const { return counter_; }

 private:
  struct Sdl;  // SDL handles and resolved axis/button ids
  void openFirst();
  void close();
  StickCommand read();

  JoystickConfig config_;
  CommandLimits limits_;
  InputCounter counter_;
  JoystickStatus status_;
  std::string name_;
  std::unique_ptr<Sdl> sdl_;
};

}  // namespace trustfly::op
