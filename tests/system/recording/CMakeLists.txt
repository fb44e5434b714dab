# A mission's MCAP recording (trustfly-record, services/bridge/README.md) read by Foxglove's
# own npm reader; the packages come from mcap.npm_install (tests/integration/mcap).
find_program(TRUSTFLY_NODE_EXE node)
if(TRUSTFLY_NODE_EXE)
  add_test(NAME system.mission_recording
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_mission_recording.py
                   ${CMAKE_BINARY_DIR} ${CMAKE_BINARY_DIR}/tests/integration/mcap/npm)
  set_tests_properties(system.mission_recording PROPERTIES
    LABELS system TIMEOUT 300 RESOURCE_LOCK dds FIXTURES_REQUIRED mcap_npm
    SKIP_RETURN_CODE 77)
endif()

# The bridge killed during a live mission: restarted, the mission unaffected.
add_test(NAME system.bridge_restarts_in_a_live_mission
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_bridge_restart.py
                 ${CMAKE_BINARY_DIR})
set_tests_properties(system.bridge_restarts_in_a_live_mission PROPERTIES
  LABELS system TIMEOUT 240 RESOURCE_LOCK dds)

# Foxglove's own JavaScript client on a live --pilot ros2 mission's bridge: decodes the topics,
# gets a status reply to bad input, flies the vehicle through /cmd_vel; the packages come from
# bridge_dds.npm_install (tests/integration/bridge_dds).
if(TRUSTFLY_NODE_EXE)
  add_test(NAME system.live_foxglove_client
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_live_foxglove_client.py
                   ${CMAKE_BINARY_DIR} ${CMAKE_BINARY_DIR}/tests/integration/bridge_dds/npm)
  set_tests_properties(system.live_foxglove_client PROPERTIES
    LABELS system TIMEOUT 300 RESOURCE_LOCK dds FIXTURES_REQUIRED bridge_npm
    SKIP_RETURN_CODE 77)
endif()
