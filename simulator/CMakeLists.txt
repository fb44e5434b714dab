# trustfly_simulator: the simulator core (world, dynamics, controller, fail-safe, depth sensor,
# collision). No DDS: the trustfly-sim service wraps it.
find_package(fcl REQUIRED)  # Debian libfcl-dev 0.7: imported target `fcl`

add_library(trustfly_simulator
  src/forest_generator.cpp
  src/quadrotor.cpp
  src/controller.cpp
  src/trajectory_follower.cpp
  src/depth_sensor.cpp
  src/collision_checker.cpp
  src/simulator.cpp
  src/simulator_config.cpp
)
add_library(trustfly::simulator ALIAS trustfly_simulator)
target_include_directories(trustfly_simulator PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(trustfly_simulator
  PUBLIC trustfly::common Eigen3::Eigen yaml-cpp
  PRIVATE fcl trustfly::options)
# Default config shipped with the library (tests and the service read it from here).
target_compile_definitions(trustfly_simulator
  PUBLIC TRUSTFLY_SIMULATOR_DEFAULT_CONFIG="${CMAKE_CURRENT_SOURCE_DIR}/config/simulator.yaml")
