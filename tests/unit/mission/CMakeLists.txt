trustfly_add_gtest(NAME test_mission_metrics
  SOURCES test_metrics.cpp
  LIBS trustfly::mission_core
  LABELS unit)
trustfly_add_gtest(NAME test_mission_batch
  SOURCES test_batch_mission.cpp
  LIBS trustfly::mission_core
  LABELS integration
  TIMEOUT 300)
target_compile_definitions(test_mission_batch PRIVATE TRUSTFLY_SOURCE_ROOT="${PROJECT_SOURCE_DIR}")
