# Unit tests of the MPD trust core (services/trust/core): equations, replay, config, fit.
trustfly_add_gtest(NAME test_trust
  SOURCES test_trust_model.cpp test_trust_replay.cpp test_trust_fit.cpp
  LIBS trustfly::trust_core
  LABELS unit
  TIMEOUT 60)
target_compile_definitions(test_trust PRIVATE
  TRUSTFLY_TRUST_CONFIG_YAML="${CMAKE_CURRENT_SOURCE_DIR}/../../../services/trust/config/trust.yaml")

# The dense-grid (EsdfView) sphere kernels against the per-query path, at every SIMD level.
trustfly_add_gtest(NAME test_trust_grid_kernel
  SOURCES test_trust_grid_kernel.cpp
  LIBS trustfly::trust_core
  LABELS unit
  TIMEOUT 60)

# The fast forward prediction (prediction.mode fast) against the exact one: error bounds,
# chained segments == whole paths, determinism, config key.
trustfly_add_gtest(NAME test_trust_fast_prediction
  SOURCES test_trust_fast_prediction.cpp
  LIBS trustfly::trust_core
  LABELS unit
  TIMEOUT 60)
target_compile_definitions(test_trust_fast_prediction PRIVATE
  TRUSTFLY_TRUST_CONFIG_YAML="${CMAKE_CURRENT_SOURCE_DIR}/../../../services/trust/config/trust.yaml")
