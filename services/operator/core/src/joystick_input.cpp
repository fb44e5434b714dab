#include "trustfly/operator/joystick_input.hpp"

#include <SDL.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace trustfly::op {

double applyDeadZone(double deflection, double dead_zone_fraction) {
  if (!std::isfinite(deflection)) {
    return 0.0;
  }
  const double x = std::clamp(deflection, -1.0, 1.0);
  const double dz = std::clamp(dead_zone_fraction, 0.0, 0.9);
  const double magnitude = std::abs(x);
  if (magnitude <= dz) {
    return 0.0;
  }
  return std::copysign((magnitude - dz) / (1.0 - dz), x);
}

struct JoystickInput::Sdl {
  SDL_GameController* controller{nullptr};
  SDL_JoystickID instance_id{-1};
  SDL_GameControllerAxis forward{SDL_CONTROLLER_AXIS_INVALID};
  SDL_GameControllerAxis yaw{SDL_CONTROLLER_AXIS_INVALID};
  SDL_GameControllerAxis climb{SDL_CONTROLLER_AXIS_INVALID};
  SDL_GameControllerButton deadman{SDL_CONTROLLER_BUTTON_INVALID};
  SDL_GameControllerButton turbo{SDL_CONTROLLER_BUTTON_INVALID};  // INVALID: no turbo button
};

namespace {

// Names are checked by validateJoystickConfig; these only translate them.
SDL_GameControllerAxis axisOf(const std::string& name) {
  return SDL_GameControllerGetAxisFromString(name.c_str());
}

SDL_GameControllerButton buttonOf(const std::string& name) {
  return name == "none" ? SDL_CONTROLLER_BUTTON_INVALID
                        : SDL_GameControllerGetButtonFromString(name.c_str());
}

}  // namespace

JoystickInput::JoystickInput(const JoystickConfig& config, const CommandLimits& limits,
                             const StickDeadBand& dead_band)
    : config_(config), limits_(limits), counter_(dead_band), sdl_(std::make_unique<Sdl>()) {
  validateJoystickConfig(config_);
  sdl_->forward = axisOf(config_.forward.axis);
  sdl_->yaw = axisOf(config_.yaw.axis);
  sdl_->climb = axisOf(config_.climb.axis);
  sdl_->deadman = buttonOf(config_.deadman_button);
  sdl_->turbo = buttonOf(config_.turbo_button);
  // SDL would otherwise install SIGINT/SIGTERM handlers that turn the signals into SDL_QUIT
  // events, and the service would never see its stop request.
  SDL_SetHint(SDL_HINT_NO_SIGNAL_HANDLERS, "1");
  // There is no window to have focus: without this, a controller's events could be dropped as
  // "background" ones.
  SDL_SetHint(SDL_HINT_JOYSTICK_ALLOW_BACKGROUND_EVENTS, "1");
  if (SDL_InitSubSystem(SDL_INIT_GAMECONTROLLER) != 0) {
    throw std::runtime_error(std::string("SDL game controller subsystem: ") + SDL_GetError());
  }
}

JoystickInput::~JoystickInput() {
  if (sdl_->controller != nullptr) {
    SDL_GameControllerClose(sdl_->controller);
  }
  SDL_QuitSubSystem(SDL_INIT_GAMECONTROLLER);
}

void JoystickInput::openFirst() {
  const int n = SDL_NumJoysticks();
  for (int i = 0; i < n; ++i) {
    if (SDL_IsGameController(i) != SDL_TRUE) {
      continue;  // a joystick SDL has no controller mapping for: its axes mean nothing known
    }
    SDL_GameController* c = SDL_GameControllerOpen(i);
    if (c == nullptr) {
      continue;
    }
    sdl_->controller = c;
    sdl_->instance_id = SDL_JoystickInstanceID(SDL_GameControllerGetJoystick(c));
    const char* name = SDL_GameControllerName(c);
    name_ = name != nullptr ? name : "unnamed controller";
    status_.connected = true;
    ++status_.connects;
    // A freshly opened controller reports its triggers as released until SDL next updates it:
    // update now, so the first command read from it is the stick as it is.
    SDL_GameControllerUpdate();
    return;
  }
}

void JoystickInput::close() {
  if (sdl_->controller == nullptr) {
    return;
  }
  SDL_GameControllerClose(sdl_->controller);
  sdl_->controller = nullptr;
  sdl_->instance_id = -1;
  name_.clear();
  status_.connected = false;
  status_.deadman_held = false;
  status_.turbo_held = false;
  ++status_.disconnects;
}

StickCommand JoystickInput::read() {
  SDL_GameController* c = sdl_->controller;
  const bool deadman = SDL_GameControllerGetButton(c, sdl_->deadman) != 0;
  const bool turbo =
      sdl_->turbo != SDL_CONTROLLER_BUTTON_INVALID && SDL_GameControllerGetButton(c, sdl_->turbo);
  if (status_.deadman_held && !deadman) {
    ++status_.deadman_releases;
  }
  status_.deadman_held = deadman;
  status_.turbo_held = turbo;
  if (!deadman) {
    return centredStick();
  }
  auto deflection = [&](SDL_GameControllerAxis axis, bool inverted) {
    // SDL reports [-32768, 32767] (triggers [0, 32767]); -32768 is clamped to -1.
    const double raw = SDL_GameControllerGetAxis(c, axis) / 32767.0;
    return applyDeadZone(inverted ? -raw : raw, config_.dead_zone_fraction);
  };
  StickCommand raw;
  raw.forward_mps = deflection(sdl_->forward, config_.forward.inverted) * config_.max_forward_mps *
                    (turbo ? config_.turbo_forward_scale : 1.0);
  raw.yaw_rate_radps = deflection(sdl_->yaw, config_.yaw.inverted) * config_.max_yaw_rate_radps;
  raw.vertical_mps = deflection(sdl_->climb, config_.climb.inverted) * config_.max_vertical_mps;
  StickCommand clean;
  if (sanitizeCommand(raw, limits_, &clean) == SanitizeResult::kClamped) {
    ++status_.clamped;
  }
  return clean;  // finite by construction: deflections are clamped, scales validated
}

const StickCommand& JoystickInput::poll() {
  ++status_.polls;
  // Draining the queue pumps SDL (it updates the controllers' state) and shows the hot-plug
  // events; every other event is of no use here.
  SDL_Event event;
  while (SDL_PollEvent(&event) != 0) {
    if (event.type == SDL_CONTROLLERDEVICEREMOVED && sdl_->controller != nullptr &&
        event.cdevice.which == sdl_->instance_id) {
      close();
    }
  }
  // A device that vanished without its event yet (or whose event another reader took).
  if (sdl_->controller != nullptr && SDL_GameControllerGetAttached(sdl_->controller) != SDL_TRUE) {
    close();
  }
  // Added devices (SDL_CONTROLLERDEVICEADDED, also those present at start) are found here.
  if (sdl_->controller == nullptr) {
    openFirst();
  }
  if (sdl_->controller == nullptr) {
    // Nobody is holding a stick: centred, and not an operator input (as a silent /cmd_vel).
    status_.command = centredStick();
    counter_.resetHeld(status_.command);
  } else {
    status_.command = read();
    counter_.observe(status_.command);
  }
  status_.input_count = counter_.count();
  return status_.command;
}

}  // namespace trustfly::op
