# Standalone tools over trustfly_trust_core (no DDS): replay a CSV of samples, fit human factors.
add_executable(trustfly-trust-replay replay_main.cpp)
target_link_libraries(trustfly-trust-replay PRIVATE trustfly::trust_core trustfly::options)

add_executable(trustfly-trust-fit fit_main.cpp)
target_link_libraries(trustfly-trust-fit PRIVATE trustfly::trust_core trustfly::options)
