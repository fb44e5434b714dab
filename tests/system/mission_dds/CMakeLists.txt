# Whole missions through the real services (SPEC 5, issue 8).
add_test(NAME system.sparse_mission_both_methods
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/fly_both_methods.sh)
set_tests_properties(system.sparse_mission_both_methods PROPERTIES
  LABELS system TIMEOUT 900 RESOURCE_LOCK dds)
