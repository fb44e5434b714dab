# The closed loop: per-service stages shared by the batch mission and the DDS nodes, metrics and
# report files, and the batch mission CLI (trustfly-mission).
add_library(trustfly_mission_core
  core/src/stages.cpp
  core/src/metrics.cpp
  core/src/mission.cpp
)
add_library(trustfly::mission_core ALIAS trustfly_mission_core)
target_include_directories(trustfly_mission_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/core/include)
target_link_libraries(trustfly_mission_core
  PUBLIC trustfly::common trustfly::simulator trustfly::perception_core trustfly::trust_core
         trustfly::planner_core trustfly::operator_core
  PRIVATE trustfly::options)

add_executable(trustfly-mission app/mission_main.cpp)
target_link_libraries(trustfly-mission PRIVATE trustfly::mission_core trustfly::options)
target_compile_definitions(trustfly-mission PRIVATE TRUSTFLY_SOURCE_ROOT="${PROJECT_SOURCE_DIR}")
