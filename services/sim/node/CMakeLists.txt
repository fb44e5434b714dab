# The flight checkpoint (journal + replay format, checkpoint.hpp): no DDS, unit-tested on its own.
add_library(trustfly_sim_checkpoint STATIC checkpoint.cpp)
target_include_directories(trustfly_sim_checkpoint PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# mission_core: the journaled diagnostics are mission::CycleDiagnostics (metrics.hpp).
target_link_libraries(trustfly_sim_checkpoint PUBLIC trustfly::common trustfly::mission_core
                                              PRIVATE trustfly::options)
add_library(trustfly::sim_checkpoint ALIAS trustfly_sim_checkpoint)

# trustfly-sim executable: the node (tick loop over DDS) and a short main.cpp.
add_executable(trustfly-sim
  main.cpp
  sim_node.cpp
)
target_include_directories(trustfly-sim PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(trustfly-sim PRIVATE trustfly::dds trustfly::mission_core trustfly::simulator
                                           trustfly::sim_checkpoint trustfly::options)
target_compile_definitions(trustfly-sim PRIVATE TRUSTFLY_SOURCE_ROOT="${PROJECT_SOURCE_DIR}")
