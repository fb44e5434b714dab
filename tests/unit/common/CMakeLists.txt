trustfly_add_gtest(NAME test_common
  SOURCES test_trajectory.cpp test_config.cpp test_service.cpp
  LIBS trustfly::common
  LABELS unit)
