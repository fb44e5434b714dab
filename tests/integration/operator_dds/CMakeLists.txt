# trustfly-operator over DDS: the node executable as a child process, the other services played
# by writers/readers in the test process.
trustfly_add_gtest(NAME test_operator_dds
  SOURCES test_operator_node.cpp
  LIBS trustfly_operator_node trustfly::dds trustfly::mission_core trustfly::operator_core
  LABELS integration
  TIMEOUT 120
  DDS)
add_dependencies(test_operator_dds trustfly-operator)
target_compile_definitions(test_operator_dds PRIVATE
  TRUSTFLY_OPERATOR_EXE="$<TARGET_FILE:trustfly-operator>"
  TRUSTFLY_SOURCE_ROOT="${PROJECT_SOURCE_DIR}")
