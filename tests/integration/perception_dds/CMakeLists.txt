# trustfly-perception over DDS: the node executable as a child process, the test playing the
# simulator (clouds, loaned) and the consumers (ESDF, loaned; occupancy).
trustfly_add_gtest(NAME test_perception_dds
  SOURCES test_perception_node.cpp
  LIBS trustfly::dds
  LABELS integration
  TIMEOUT 120
  DDS)
target_compile_definitions(test_perception_dds PRIVATE
  TRUSTFLY_PERCEPTION_EXE="$<TARGET_FILE:trustfly-perception>")
add_dependencies(test_perception_dds trustfly-perception)
