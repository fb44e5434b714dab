# trustfly_operator_core: synthetic FPV pilots, pilot profiles, input counting and the human
# input adapters (keyboard teleop, /cmd_vel logic). Middleware-free: never links DDS.
add_library(trustfly_operator_core
  src/stick_command.cpp
  src/input_counter.cpp
  src/cmd_vel_input.cpp
  src/keyboard_teleop.cpp
  src/raw_terminal.cpp
  src/pilot_profile.cpp
  src/synthetic_pilot.cpp
  src/operator_config.cpp
)
add_library(trustfly::operator_core ALIAS trustfly_operator_core)
target_include_directories(trustfly_operator_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(trustfly_operator_core
  PUBLIC trustfly::common trustfly::trust_core Eigen3::Eigen
  PRIVATE trustfly::options)

# trustfly_operator_joystick: a gamepad/joystick on this machine as an operator input (SDL2's
# GameController API, Debian libsdl2-dev). A library of its own so that only trustfly-operator
# and its tests link SDL2, not every binary that links the operator core. No DDS either.
find_package(SDL2 REQUIRED)
add_library(trustfly_operator_joystick
  src/joystick_config.cpp
  src/joystick_input.cpp
)
add_library(trustfly::operator_joystick ALIAS trustfly_operator_joystick)
target_link_libraries(trustfly_operator_joystick
  PUBLIC trustfly::operator_core trustfly::common
  PRIVATE SDL2::SDL2 trustfly::options)

# Keyboard teleop in a terminal, printing the command line by line (the node wires it to DDS).
add_executable(trustfly-keyboard-demo tools/keyboard_demo_main.cpp)
target_link_libraries(trustfly-keyboard-demo PRIVATE trustfly::operator_core trustfly::options)

# Writes the generated pilot profiles (services/operator/config/pilots.yaml) to stdout.
add_executable(trustfly-pilot-profiles tools/pilot_profiles_main.cpp)
target_link_libraries(trustfly-pilot-profiles PRIVATE trustfly::operator_core trustfly::options)
