# A `fly --secure` mission through the five real services (docs/security.md, "Tests"): exit 0,
# 0 collisions, progress, every service's participant secured with its own identity, no security
# error in any log. Sparse forest, lockstep, 20 s of sim time (~20-40 s wall), a free domain.
add_test(NAME system.secure_mission
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/fly_secure_mission.py ${CMAKE_BINARY_DIR})
set_tests_properties(system.secure_mission PROPERTIES
  LABELS system TIMEOUT 360 RESOURCE_LOCK dds)
