# trustfly_bench_planner: per-stage cycle times of the planner core in sparse/medium/dense forests.
add_executable(trustfly_bench_planner bench_planner.cpp)
target_include_directories(trustfly_bench_planner PRIVATE ${PROJECT_SOURCE_DIR}/tests/unit/planner)
target_link_libraries(trustfly_bench_planner PRIVATE trustfly::planner_core trustfly::bench_report
                                                     trustfly::options)
