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
