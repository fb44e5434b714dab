# Planning service: the DDS-free core library and, when DDS is built, the node.
add_subdirectory(core)
if(TRUSTFLY_BUILD_DDS AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/node/CMakeLists.txt)
  add_subdirectory(node)
endif()
