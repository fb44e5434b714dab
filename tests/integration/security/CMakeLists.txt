# DDS Security (docs/security.md): authentication, access control and encryption through the real
# participant factory, with the material of orchestration/security/make_security.sh.
add_executable(trustfly_test_security_peer security_peer.cpp)
target_link_libraries(trustfly_test_security_peer PRIVATE trustfly::dds trustfly::options)

trustfly_add_gtest(NAME test_dds_security
  SOURCES test_security.cpp ${CMAKE_CURRENT_SOURCE_DIR}/../dds/shm_address.cpp
  LIBS trustfly::dds trustfly_test_security_material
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

# The preflight of the security material (trustfly/dds/security_check.hpp): make_security.sh's
# material passes; expired, not-yet-valid, wrongly signed, tampered copies are refused naming the
# file and the identity. No participant is created (no DDS lock).
add_library(trustfly_test_security_material STATIC security_material.cpp)
target_link_libraries(trustfly_test_security_material PRIVATE trustfly::options)
target_compile_definitions(trustfly_test_security_material PRIVATE
  TRUSTFLY_MAKE_SECURITY="${PROJECT_SOURCE_DIR}/orchestration/security/make_security.sh")

trustfly_add_gtest(NAME test_dds_security_preflight
  SOURCES test_security_preflight.cpp
  LIBS trustfly::dds trustfly_test_security_material
  LABELS integration
  TIMEOUT 60)

# The real service executables on bad material: exit 2 with the preflight's message.
set(_security_services_built TRUE)
foreach(_target trustfly-sim trustfly-perception trustfly-trust trustfly-planner trustfly-operator)
  if(NOT TARGET ${_target})
    set(_security_services_built FALSE)
  endif()
endforeach()
if(_security_services_built)
  trustfly_add_gtest(NAME test_dds_security_services
    SOURCES test_security_services.cpp
    LIBS trustfly_test_security_material
    LABELS integration
    TIMEOUT 120
    DDS)  # a service that got past the preflight would join domain 63
  target_compile_definitions(test_dds_security_services PRIVATE
    TRUSTFLY_SIM_BIN="$<TARGET_FILE:trustfly-sim>"
    TRUSTFLY_PERCEPTION_BIN="$<TARGET_FILE:trustfly-perception>"
    TRUSTFLY_TRUST_BIN="$<TARGET_FILE:trustfly-trust>"
    TRUSTFLY_PLANNER_BIN="$<TARGET_FILE:trustfly-planner>"
    TRUSTFLY_OPERATOR_BIN="$<TARGET_FILE:trustfly-operator>")
  add_dependencies(test_dds_security_services trustfly-sim trustfly-perception trustfly-trust
                   trustfly-planner trustfly-operator)
endif()
