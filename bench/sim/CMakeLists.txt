add_executable(trustfly_bench_sim bench_sim.cpp)
target_link_libraries(trustfly_bench_sim PRIVATE trustfly::simulator trustfly::bench_report
                                                 trustfly::options)
