# trustfly_bench_loop: the closed loop through the live services (SPEC section 7, headline keys
# state_to_trajectory_ms_p99 (realtime, all five services; goal <= 10 ms) and
# mission_realtime_factor (lockstep; goal >= 5x)). Flies missions with `orchestration/trustfly
# fly --no-build` against this build tree and watches them as an extra DDS participant.
add_executable(trustfly_bench_loop bench_loop.cpp)
target_link_libraries(trustfly_bench_loop PRIVATE trustfly::dds trustfly::bench_report
                                                  trustfly::options)
target_compile_definitions(trustfly_bench_loop PRIVATE
  TRUSTFLY_SOURCE_ROOT="${PROJECT_SOURCE_DIR}"
  TRUSTFLY_BUILD_ROOT="${PROJECT_BINARY_DIR}")
# The services it flies must be built with it.
add_dependencies(trustfly_bench_loop trustfly-sim trustfly-perception trustfly-trust
                 trustfly-planner trustfly-operator)
