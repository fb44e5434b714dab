# trustfly-perception: local ESDF + global OctoMap core (no DDS) and the DDS node (lead).
add_subdirectory(core)
if(TRUSTFLY_BUILD_DDS AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/node/CMakeLists.txt)
  add_subdirectory(node)
endif()
