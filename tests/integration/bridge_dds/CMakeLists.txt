# trustfly-bridge over DDS and WebSocket: the bridge executable as a child process on its own
# domain (93, loopback only); the test writes /trustfly/odom and /clock, reads /cmd_vel and is
# the Foxglove client (websocketpp).
find_package(websocketpp REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
trustfly_add_gtest(NAME test_bridge_dds
  SOURCES test_bridge_node.cpp
  LIBS trustfly::dds trustfly::bridge_core websocketpp::websocketpp
  LABELS integration tsan
  TIMEOUT 120
  DDS)
add_dependencies(test_bridge_dds trustfly-bridge)
target_compile_definitions(test_bridge_dds PRIVATE
  ASIO_STANDALONE _WEBSOCKETPP_CPP11_STL_
  TRUSTFLY_BRIDGE_EXE="$<TARGET_FILE:trustfly-bridge>")

# The same bridge against Foxglove's own JavaScript client (Node.js + npm packages installed
# into the build tree, never the source tree). bridge_dds.npm_install fetches them once; without
# Node.js or a registry the client test skips itself.
find_program(TRUSTFLY_NODE_EXE node)
find_program(TRUSTFLY_NPM_EXE npm)
if(TRUSTFLY_NODE_EXE AND TRUSTFLY_NPM_EXE)
  set(_npm_dir ${CMAKE_CURRENT_BINARY_DIR}/npm)
  add_test(NAME bridge_dds.npm_install
           COMMAND sh ${PROJECT_SOURCE_DIR}/tests/tools/npm_install.sh ${TRUSTFLY_NPM_EXE} ${_npm_dir}
                   trustfly-bridge-test-client 100
                   @foxglove/ws-protocol@0.8.0 @foxglove/rosmsg@5.0.5 @foxglove/rosmsg2-serialization@3.1.0 ws@8.18.0)
  set_tests_properties(bridge_dds.npm_install PROPERTIES
    LABELS integration TIMEOUT 120 FIXTURES_SETUP bridge_npm)
  add_executable(test_bridge_foxglove_js test_bridge_foxglove_js.cpp)
  target_link_libraries(test_bridge_foxglove_js PRIVATE trustfly::dds nlohmann_json::nlohmann_json
                                                        GTest::gtest GTest::gtest_main trustfly::options)
  add_dependencies(test_bridge_foxglove_js trustfly-bridge)
  target_compile_definitions(test_bridge_foxglove_js PRIVATE
    TRUSTFLY_BRIDGE_EXE="$<TARGET_FILE:trustfly-bridge>"
    TRUSTFLY_NODE_EXE="${TRUSTFLY_NODE_EXE}"
    TRUSTFLY_BRIDGE_NPM_DIR="${_npm_dir}"
    TRUSTFLY_BRIDGE_JS_CLIENT="${CMAKE_CURRENT_SOURCE_DIR}/foxglove_js_client.cjs")
  add_test(NAME BridgeFoxgloveJsClient.SchemasParseOdometryDecodesAndTwistArrives
           COMMAND test_bridge_foxglove_js)
  set_tests_properties(BridgeFoxgloveJsClient.SchemasParseOdometryDecodesAndTwistArrives PROPERTIES
    LABELS integration TIMEOUT 120 RESOURCE_LOCK dds FIXTURES_REQUIRED bridge_npm
    SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]")
endif()

# trustfly-play against the generated types: a recording made with the MCAP Writer played on its
# own domain (94, loopback only), received in order with its stamps; cut files, --loop, bad input.
trustfly_add_gtest(NAME test_play_dds
  SOURCES test_play.cpp
  LIBS trustfly::dds trustfly::mcap trustfly::bridge_core
  LABELS integration
  TIMEOUT 60
  DDS)
add_dependencies(test_play_dds trustfly-play)
target_compile_definitions(test_play_dds PRIVATE TRUSTFLY_PLAY_EXE="$<TARGET_FILE:trustfly-play>")
