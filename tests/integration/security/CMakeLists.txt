# DDS Security (docs/security.md): authentication, access control and encryption through the real
# participant factory, with the material of orchestration/security/make_security.sh.
add_executable(trustfly_test_security_peer security_peer.cpp)
target_link_libraries(trustfly_test_security_peer PRIVATE trustfly::dds trustfly::options)

trustfly_add_gtest(NAME test_dds_security
  SOURCES test_security.cpp ${CMAKE_CURRENT_SOURCE_DIR}/../dds/shm_address.cpp
  LIBS trustfly::dds
  LABELS integration
  TIMEOUT 120
  DDS)
target_compile_definitions(test_dds_security PRIVATE
  TRUSTFLY_SECURITY_PEER="$<TARGET_FILE:trustfly_test_security_peer>"
  TRUSTFLY_ZERO_COPY_PEER="$<TARGET_FILE:trustfly_test_zero_copy_peer>"
  TRUSTFLY_MAKE_SECURITY="${PROJECT_SOURCE_DIR}/orchestration/security/make_security.sh")
add_dependencies(test_dds_security trustfly_test_security_peer trustfly_test_zero_copy_peer)

# The overhead benchmark (not a test): security off / on / strict on the VehicleState stream.
#   trustfly_security_bench [--reps N] [--json PATH]
add_executable(trustfly_security_bench security_bench.cpp)
target_link_libraries(trustfly_security_bench PRIVATE trustfly::dds trustfly::options)
target_compile_definitions(trustfly_security_bench PRIVATE
  TRUSTFLY_MAKE_SECURITY="${PROJECT_SOURCE_DIR}/orchestration/security/make_security.sh")
