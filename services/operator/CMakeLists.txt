# trustfly-operator: the operator core (synthetic pilots, teleop adapters; no DDS) and, when DDS
# is built, the node that publishes OperatorInput.
add_subdirectory(core)
if(TRUSTFLY_BUILD_DDS AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/node/CMakeLists.txt)
  add_subdirectory(node)
endif()
