# Field-by-field check of the standard ROS 2 messages under idl/ against their public ROS 2
# definitions, through ROS 2's own IDL parser (python3-rosidl). Debian's interpreter is named
# explicitly: a pyenv shim on PATH would hide Debian's dist-packages.
add_test(NAME ros2_msgs.standard_messages_match_ros2
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_standard_msgs.py
                 ${PROJECT_SOURCE_DIR}/idl)
set_tests_properties(ros2_msgs.standard_messages_match_ros2 PROPERTIES LABELS unit TIMEOUT 60)

# idl/trustfly_msgs as a colcon/ament package: package.xml and CMakeLists.txt agree with msg/.
add_test(NAME ros2_msgs.trustfly_msgs_package
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_interface_package.py
                 ${PROJECT_SOURCE_DIR}/idl/trustfly_msgs)
set_tests_properties(ros2_msgs.trustfly_msgs_package PROPERTIES LABELS unit TIMEOUT 60)

# The RViz2 config (orchestration/rviz/trustfly.rviz) against the topic registry.
add_test(NAME ros2_msgs.rviz_config_matches_registry
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_rviz_config.py
                 ${PROJECT_SOURCE_DIR}/orchestration/rviz/trustfly.rviz
                 ${PROJECT_SOURCE_DIR}/common/dds/include/trustfly/dds/topics.hpp)
set_tests_properties(ros2_msgs.rviz_config_matches_registry PROPERTIES LABELS unit TIMEOUT 60)
