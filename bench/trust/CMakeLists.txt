# trustfly_bench_trust: forward trust prediction for 200 candidate paths x 40 samples
# (SPEC section 7, headline predict_200x40_ms_p50, goal <= 0.5 ms on one core).
add_executable(trustfly_bench_trust bench_trust.cpp)
target_link_libraries(trustfly_bench_trust PRIVATE trustfly::trust_core trustfly::bench_report
                                                   trustfly::options)
