# trustfly-bridge: the Foxglove WebSocket server (websocketpp over standalone Asio) on the DDS
# side of trustfly: forwards the ROS-facing topics as raw CDR, accepts /cmd_vel from clients.
# trustfly-record: an MCAP recording (common/mcap) of the same topics.
# trustfly-play: a recording published back over DDS, every channel as raw CDR.
find_package(websocketpp REQUIRED)  # 0.8.2; its version file accepts exact requests only
add_library(trustfly_bridge_sources STATIC ros_sources.cpp)
target_include_directories(trustfly_bridge_sources PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(trustfly_bridge_sources
  PUBLIC trustfly::dds trustfly::bridge_core PRIVATE trustfly::options)

add_library(trustfly_bridge_node STATIC bridge_node.cpp)
target_include_directories(trustfly_bridge_node PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(trustfly_bridge_node
  PUBLIC trustfly::dds trustfly::bridge_core trustfly_bridge_sources
  PRIVATE websocketpp::websocketpp trustfly::options)
# websocketpp 0.8.2 on Debian with Debian's standalone Asio (libasio-dev), not Boost.Asio.
target_compile_definitions(trustfly_bridge_node PRIVATE ASIO_STANDALONE _WEBSOCKETPP_CPP11_STL_)

add_executable(trustfly-bridge main.cpp)
target_link_libraries(trustfly-bridge PRIVATE trustfly_bridge_node trustfly::dds trustfly::options)
# The pilot station's bundle (services/bridge/station, target trustfly_station): the default of
# --station-dir when it was built.
target_compile_definitions(trustfly-bridge PRIVATE
  TRUSTFLY_STATION_DIR="${PROJECT_BINARY_DIR}/services/bridge/station/dist")

add_library(trustfly_recorder_node STATIC recorder_node.cpp)
target_include_directories(trustfly_recorder_node PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(trustfly_recorder_node
  PUBLIC trustfly::dds trustfly::bridge_core trustfly::mcap trustfly_bridge_sources
  PRIVATE trustfly::options)

add_executable(trustfly-record record_main.cpp)
target_link_libraries(trustfly-record PRIVATE trustfly_recorder_node trustfly::dds trustfly::options)

add_library(trustfly_player_node STATIC player_node.cpp)
target_include_directories(trustfly_player_node PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(trustfly_player_node
  PUBLIC trustfly::dds trustfly::mcap
  PRIVATE trustfly::bridge_core trustfly_bridge_sources trustfly::options)

add_executable(trustfly-play play_main.cpp)
target_link_libraries(trustfly-play PRIVATE trustfly_player_node trustfly::dds trustfly::options)
