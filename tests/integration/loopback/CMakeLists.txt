# DDS stays on loopback: proven inside a network namespace with a watched outside interface.
add_test(NAME loopback.no_udp_leaves_the_machine
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/loopback_only_test.sh $<TARGET_FILE:test_dds_participant>)
set_tests_properties(loopback.no_udp_leaves_the_machine PROPERTIES
  LABELS integration TIMEOUT 180 RESOURCE_LOCK dds SKIP_RETURN_CODE 77)
