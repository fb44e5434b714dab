# trustfly-bridge: the Foxglove WebSocket protocol core (no DDS, no sockets) and, when DDS is
# built, the node that serves the ROS-facing topics over WebSocket and the pilot station's page.
add_subdirectory(core)
if(TRUSTFLY_BUILD_DDS AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/node/CMakeLists.txt)
  add_subdirectory(node)
  add_subdirectory(station)  # the pilot station page the bridge serves (npm + esbuild)
endif()
