# trustfly_common: maths shared by every core (trajectory, distance-field interface, config)
# and the service runner every executable uses (flags, signals, status file).
# No DDS here; common/dds is a separate library.
add_library(trustfly_common
  src/trajectory.cpp
  src/config.cpp
  src/esdf_view.cpp
  src/service.cpp
)
add_library(trustfly::common ALIAS trustfly_common)
target_include_directories(trustfly_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(trustfly_common PUBLIC Eigen3::Eigen yaml-cpp Threads::Threads
                                      PRIVATE trustfly::options)

# MCAP recording files (trustfly::mcap)
add_subdirectory(mcap)
