# trustfly_trust_core: the MPD trust model (eqs. (4)-(19)), config loader, replay and parameter
# fit. Middleware-free: never links DDS.
add_library(trustfly_trust_core
  src/trust_model.cpp
  src/grid_kernel.cpp
  src/fast_kernel.cpp
  src/trust_config.cpp
  src/replay.cpp
  src/fit.cpp
)
add_library(trustfly::trust_core ALIAS trustfly_trust_core)
target_include_directories(trustfly_trust_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(trustfly_trust_core PUBLIC trustfly::common Eigen3::Eigen
                                          PRIVATE trustfly::options)
# The SIMD sphere kernels must give the scalar kernel's bits: no a*b+c -> fma contraction (GCC
# contracts by default for C++, and AVX-512F has FMA instructions).
# The fast kernel (PredictionMode::kFast) uses FMA explicitly (intrinsics) only; its scalar
# window tests must round like the exact path's.
set_source_files_properties(src/grid_kernel.cpp src/fast_kernel.cpp
                            PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
