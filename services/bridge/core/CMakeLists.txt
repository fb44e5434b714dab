# trustfly::bridge_core: foxglove.websocket.v1 messages (JSON ops, binary frames), the channel
# registry, per-client subscriptions and bounded outgoing queues, ROS 2 message definitions
# (ros2msg). No DDS, no sockets: the node wires it to Fast DDS and websocketpp.
find_package(nlohmann_json 3.10 REQUIRED)
add_library(trustfly_bridge_core
  src/protocol.cpp
  src/outgoing_queue.cpp
  src/bridge_core.cpp
  src/ros2_schemas.cpp
  src/cdr_messages.cpp
  src/station_files.cpp
)
add_library(trustfly::bridge_core ALIAS trustfly_bridge_core)
target_include_directories(trustfly_bridge_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(trustfly_bridge_core PUBLIC nlohmann_json::nlohmann_json
                                           PRIVATE trustfly::options)

trustfly_add_gtest(NAME test_bridge_core
  SOURCES test/test_protocol.cpp test/test_bridge_core.cpp test/test_outgoing_queue.cpp
          test/test_ros2_schemas.cpp test/test_cdr_messages.cpp
          test/test_station_files.cpp
  LIBS trustfly::bridge_core nlohmann_json::nlohmann_json
  LABELS unit
  TIMEOUT 60)
target_compile_definitions(test_bridge_core PRIVATE TRUSTFLY_IDL_ROOT="${PROJECT_SOURCE_DIR}/idl")
