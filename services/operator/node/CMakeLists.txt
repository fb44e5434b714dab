# trustfly-operator: the DDS node over trustfly::operator_core. Subscribes VehicleState (and the
# latched ForestWorld for the synthetic pilot, /cmd_vel for ROS 2 teleop), publishes
# OperatorInput at every cycle tick (docs/loop.md step 4). The joystick pilot's SDL2 source
# (trustfly::operator_joystick) is linked by the executable only; the node gets its states.
add_library(trustfly_operator_node STATIC operator_node.cpp)
target_include_directories(trustfly_operator_node PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(trustfly_operator_node
  PUBLIC trustfly::dds trustfly::mission_core trustfly::operator_core
  PRIVATE trustfly::options)

add_executable(trustfly-operator main.cpp)
target_link_libraries(trustfly-operator
  PRIVATE trustfly_operator_node trustfly::dds trustfly::mission_core trustfly::operator_core
          trustfly::operator_joystick trustfly::options)
target_compile_definitions(trustfly-operator PRIVATE
  TRUSTFLY_SOURCE_ROOT="${PROJECT_SOURCE_DIR}"
  TRUSTFLY_OPERATOR_CONFIG="${PROJECT_SOURCE_DIR}/services/operator/config/operator.yaml"
  TRUSTFLY_JOYSTICK_CONFIG="${PROJECT_SOURCE_DIR}/services/operator/config/joystick.yaml")
