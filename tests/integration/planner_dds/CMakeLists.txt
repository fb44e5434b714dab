# trustfly-planner over DDS: the test plays sim, perception, trust and operator.
if(TARGET trustfly-planner)
  trustfly_add_gtest(NAME test_planner_dds
    SOURCES test_planner_node.cpp
    LIBS trustfly::dds
    LABELS integration
    TIMEOUT 120
    DDS)
  target_compile_definitions(test_planner_dds PRIVATE
    TRUSTFLY_PLANNER_EXE="$<TARGET_FILE:trustfly-planner>")
  add_dependencies(test_planner_dds trustfly-planner)
endif()
