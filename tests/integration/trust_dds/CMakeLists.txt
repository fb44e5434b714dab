# trustfly-trust as a child process over DDS: this test plays simulator and perception.
trustfly_add_gtest(NAME test_trust_dds
  SOURCES test_trust_node.cpp
  LIBS trustfly::dds trustfly::mission_core trustfly::trust_core
  LABELS integration DDS
  TIMEOUT 120)
target_compile_definitions(test_trust_dds PRIVATE
  TRUSTFLY_TRUST_BIN="$<TARGET_FILE:trustfly-trust>"
  TRUSTFLY_SOURCE_ROOT="${PROJECT_SOURCE_DIR}")
add_dependencies(test_trust_dds trustfly-trust)
