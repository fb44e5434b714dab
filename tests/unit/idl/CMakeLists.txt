# IDL validity against ROS 2's own parser (python3-rosidl). Debian's interpreter is named
# explicitly: a pyenv shim on PATH would hide Debian's dist-packages.
add_test(NAME idl.ros2_parser_accepts_every_file
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_ros2_idl.py ${PROJECT_SOURCE_DIR}/idl)
set_tests_properties(idl.ros2_parser_accepts_every_file PROPERTIES LABELS unit TIMEOUT 120)
