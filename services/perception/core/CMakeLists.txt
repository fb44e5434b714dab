# trustfly_perception_core: ray-cast local occupancy window, exact signed EDT, incremental global
# OctoMap and the config loader. Middleware-free: never links DDS.
find_package(octomap REQUIRED)

add_library(trustfly_perception_core
  src/signed_edt.cpp
  src/global_map.cpp
  src/local_mapper.cpp
  src/perception_config.cpp
)
add_library(trustfly::perception_core ALIAS trustfly_perception_core)
target_include_directories(trustfly_perception_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# OctoMap stays a private dependency: global_map.hpp only forward-declares octomap::OcTree.
target_include_directories(trustfly_perception_core SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS})
# sqrt without errno lets the ESDF's final loop vectorise (errno is never read here).
target_compile_options(trustfly_perception_core PRIVATE -fno-math-errno)
target_link_libraries(trustfly_perception_core
  PUBLIC trustfly::common Eigen3::Eigen yaml-cpp
  PRIVATE ${OCTOMAP_LIBRARIES} trustfly::options)
