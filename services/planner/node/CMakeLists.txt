# trustfly-planner: the DDS node over mission::PlannerStage (docs/loop.md step 5).
add_executable(trustfly-planner
  main.cpp
  planner_node.cpp
)
target_link_libraries(trustfly-planner PRIVATE trustfly::dds trustfly::mission_core trustfly::options)
target_compile_definitions(trustfly-planner PRIVATE
  TRUSTFLY_SOURCE_ROOT="${PROJECT_SOURCE_DIR}"
  TRUSTFLY_PLANNER_DEFAULT_CONFIG="${PROJECT_SOURCE_DIR}/services/planner/config/planner.yaml")
