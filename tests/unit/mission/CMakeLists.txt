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
# About 8 s here; the ASan + UBSan pass runs it several times slower.
trustfly_add_gtest(NAME test_mission_trust_metrics
  SOURCES test_trust_metrics.cpp
  LIBS trustfly::mission_core
  LABELS unit
  TIMEOUT 400)
target_compile_definitions(test_mission_trust_metrics PRIVATE TRUSTFLY_SOURCE_ROOT="${PROJECT_SOURCE_DIR}")
# Thirty short dense batch flights (about two minutes on two cores).
trustfly_add_gtest(NAME test_mission_trust_mechanism
  SOURCES test_trust_mechanism.cpp
  LIBS trustfly::mission_core
  LABELS integration
  TIMEOUT 600)
target_compile_definitions(test_mission_trust_mechanism PRIVATE TRUSTFLY_SOURCE_ROOT="${PROJECT_SOURCE_DIR}")
