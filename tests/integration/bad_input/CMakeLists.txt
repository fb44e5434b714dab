# Bad input (docs/reliability.md "Bad input"):
#  - test_bad_input_validators (unit): the message validators of common/dds convert.hpp.
#  - test_bad_input_dds (integration, DDS lock, domain 92): the real service executables get
#    garbage over DDS and broken configs; they keep running (or exit 2 naming the key) and count.
trustfly_add_gtest(NAME test_bad_input_validators
  SOURCES test_validators.cpp
  LIBS trustfly::dds
  LABELS unit)

trustfly_add_gtest(NAME test_bad_input_dds
  SOURCES test_bad_input.cpp
  LIBS trustfly::dds
  LABELS integration
  TIMEOUT 180
  DDS)
target_compile_definitions(test_bad_input_dds PRIVATE
  TRUSTFLY_SOURCE_ROOT="${PROJECT_SOURCE_DIR}"
  TRUSTFLY_SIM_BIN="$<TARGET_FILE:trustfly-sim>"
  TRUSTFLY_PERCEPTION_BIN="$<TARGET_FILE:trustfly-perception>"
  TRUSTFLY_TRUST_BIN="$<TARGET_FILE:trustfly-trust>"
  TRUSTFLY_PLANNER_BIN="$<TARGET_FILE:trustfly-planner>"
  TRUSTFLY_OPERATOR_BIN="$<TARGET_FILE:trustfly-operator>")
add_dependencies(test_bad_input_dds trustfly-sim trustfly-perception trustfly-trust
                 trustfly-planner trustfly-operator)
