# Planner core unit tests. The analytic forest field lives in analytic_forest.hpp.
set(_planner_test_libs trustfly::planner_core trustfly::common)
trustfly_add_gtest(NAME test_planner_primitive SOURCES test_primitive.cpp
                   LIBS ${_planner_test_libs} LABELS unit TIMEOUT 60)
trustfly_add_gtest(NAME test_planner_frechet SOURCES test_frechet.cpp
                   LIBS ${_planner_test_libs} LABELS unit TIMEOUT 60)
trustfly_add_gtest(NAME test_planner_minco SOURCES test_minco.cpp
                   LIBS ${_planner_test_libs} LABELS unit TIMEOUT 60)
trustfly_add_gtest(NAME test_planner_config SOURCES test_trust_weights_config.cpp
                   LIBS ${_planner_test_libs} LABELS unit TIMEOUT 60)
trustfly_add_gtest(NAME test_planner_closed_loop SOURCES test_closed_loop.cpp
                   LIBS ${_planner_test_libs} LABELS unit TIMEOUT 120)
target_compile_definitions(test_planner_config PRIVATE
  TRUSTFLY_PLANNER_CONFIG_FILE="${PROJECT_SOURCE_DIR}/services/planner/config/planner.yaml")
trustfly_add_gtest(NAME test_planner_emergency_brake SOURCES test_emergency_brake.cpp
                   LIBS ${_planner_test_libs} LABELS unit TIMEOUT 60)
