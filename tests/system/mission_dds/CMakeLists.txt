# Whole missions through the real services (SPEC 5).
add_test(NAME system.sparse_mission_both_methods
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/fly_both_methods.sh ${CMAKE_BINARY_DIR} --compare-batch)
set_tests_properties(system.sparse_mission_both_methods PROPERTIES
  LABELS system TIMEOUT 900 RESOURCE_LOCK dds)

# Two missions on one machine: started at the same moment with default flags, each flies on a
# free DDS domain of its own and equals the batch flight; a third one on an occupied domain is
# refused at once (exit 2) naming the running mission (docs/reliability.md, "Missions on one
# machine").
add_test(NAME system.two_missions_on_one_machine
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/fly_two_missions.py ${CMAKE_BINARY_DIR})
set_tests_properties(system.two_missions_on_one_machine PROPERTIES
  LABELS system TIMEOUT 600 RESOURCE_LOCK dds)

# A live mission flown over /cmd_vel by the Cyclone DDS peer (a ROS 2 stand-in), cut at
# 15 s of sim time. Its own domain (TRUSTFLY_ROS2_MISSION_DOMAIN) so a stray participant of another
# run cannot fly it; the services come from this build tree (TRUSTFLY_BUILD_DIR).
if(TARGET trustfly_cyclone_peer)
  set(TRUSTFLY_ROS2_MISSION_DOMAIN 61 CACHE STRING "DDS domain id of system.ros2_pilot_mission")
  add_test(NAME system.ros2_pilot_mission
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/fly_ros2_pilot.sh
                   $<TARGET_FILE:trustfly_cyclone_peer> ${TRUSTFLY_ROS2_MISSION_DOMAIN})
  set_tests_properties(system.ros2_pilot_mission PROPERTIES
    LABELS system TIMEOUT 240 RESOURCE_LOCK dds
    ENVIRONMENT "TRUSTFLY_BUILD_DIR=${CMAKE_BINARY_DIR}")
endif()
