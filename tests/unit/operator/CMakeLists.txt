trustfly_add_gtest(NAME test_operator_inputs
  SOURCES test_input_counter.cpp test_cmd_vel_input.cpp test_keyboard_teleop.cpp
          test_operator_config.cpp
  LIBS trustfly::operator_core
  LABELS unit TIMEOUT 60)
# The pseudo-terminal test drives the real demo executable.
add_dependencies(test_operator_inputs trustfly-keyboard-demo)
target_compile_definitions(test_operator_inputs PRIVATE
  TRUSTFLY_KEYBOARD_DEMO="$<TARGET_FILE:trustfly-keyboard-demo>")

trustfly_add_gtest(NAME test_operator_pilot
  SOURCES test_pilot_profile.cpp test_synthetic_pilot.cpp
  LIBS trustfly::operator_core
  LABELS unit TIMEOUT 60)
target_compile_definitions(test_operator_pilot PRIVATE
  TRUSTFLY_PILOTS_YAML="${PROJECT_SOURCE_DIR}/services/operator/config/pilots.yaml")

# The joystick pilot, driven by SDL's virtual joystick in the test process (no device, no display).
find_package(SDL2 REQUIRED)
trustfly_add_gtest(NAME test_operator_joystick
  SOURCES test_joystick_input.cpp
  LIBS trustfly::operator_joystick SDL2::SDL2
  LABELS unit TIMEOUT 60)
target_compile_definitions(test_operator_joystick PRIVATE
  TRUSTFLY_JOYSTICK_YAML="${PROJECT_SOURCE_DIR}/services/operator/config/joystick.yaml")
