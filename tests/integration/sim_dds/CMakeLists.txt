# trustfly-sim over DDS: the test process plays perception/planner against the real executable.
trustfly_add_gtest(NAME test_sim_dds
  SOURCES test_sim_node.cpp
  LIBS trustfly::dds
  LABELS integration
  TIMEOUT 120
  DDS)
target_compile_definitions(test_sim_dds PRIVATE TRUSTFLY_SIM_EXE="$<TARGET_FILE:trustfly-sim>"
                                           TRUSTFLY_SOURCE_ROOT="${PROJECT_SOURCE_DIR}")
add_dependencies(test_sim_dds trustfly-sim)
