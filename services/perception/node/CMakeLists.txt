# trustfly-perception: the DDS node over the perception stage of trustfly::mission_core (the same
# code the batch mission runs). Thin: clouds in (zero-copy), ESDF out (zero-copy loan), occupied
# voxels for display, OctoMap saved on exit.
add_executable(trustfly-perception
  main.cpp
  perception_node.cpp
)
target_include_directories(trustfly-perception PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(trustfly-perception PRIVATE trustfly::dds trustfly::mission_core
                                                  trustfly::options Threads::Threads)
target_compile_definitions(trustfly-perception PRIVATE
  TRUSTFLY_SOURCE_ROOT="${PROJECT_SOURCE_DIR}"
  TRUSTFLY_PERCEPTION_DEFAULT_CONFIG="${PROJECT_SOURCE_DIR}/services/perception/config/perception.yaml")
