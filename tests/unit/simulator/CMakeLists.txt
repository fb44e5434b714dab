# Simulator core unit tests. Each file stays well under a few seconds in Release.
trustfly_add_gtest(NAME test_simulator_world
  SOURCES test_forest_generator.cpp test_depth_sensor.cpp test_collision_checker.cpp
  LIBS trustfly::simulator
  LABELS unit)
trustfly_add_gtest(NAME test_simulator_dynamics
  SOURCES test_quadrotor.cpp test_tracking.cpp test_attitude_error.cpp test_failsafe.cpp
          test_simulator_config.cpp
  LIBS trustfly::simulator
  LABELS unit)
