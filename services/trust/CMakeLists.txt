# trustfly-trust: MPD trust model core (no DDS), replay / fit tools, and the DDS node (lead).
add_subdirectory(core)
add_subdirectory(tools)
if(TRUSTFLY_BUILD_DDS AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/node/CMakeLists.txt)
  add_subdirectory(node)
endif()
