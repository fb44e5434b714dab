# trustfly-trust: the DDS service over mission::TrustEstimator (docs/loop.md step 3), and the
# replay CLI (trust::runTrustCli) when started with --replay.
add_executable(trustfly-trust
  main.cpp
  trust_node.cpp
)
target_link_libraries(trustfly-trust PRIVATE trustfly::dds trustfly::mission_core
                                             trustfly::trust_core trustfly::options)
target_compile_definitions(trustfly-trust PRIVATE
  TRUSTFLY_SOURCE_ROOT="${PROJECT_SOURCE_DIR}"
  TRUSTFLY_DEFAULT_TRUST_CONFIG="${PROJECT_SOURCE_DIR}/services/trust/config/trust.yaml")
