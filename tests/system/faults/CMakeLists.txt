# Faults survived (SPEC 6, docs/reliability.md "Faults"): the sim's checkpoint format (unit) and
# whole missions through the five real services with a fault injected (system, root for netns).
trustfly_add_gtest(NAME test_sim_checkpoint
  SOURCES test_checkpoint.cpp
  LIBS trustfly::sim_checkpoint trustfly::mission_core
  LABELS unit)

# The delay half of netem (no sch_netem in this kernel): NFQUEUE + libnetfilter_queue.
find_package(PkgConfig QUIET)
if(PkgConfig_FOUND)
  pkg_check_modules(NETFILTER_QUEUE QUIET IMPORTED_TARGET libnetfilter_queue)
endif()
set(_nfq_arg "")
if(NETFILTER_QUEUE_FOUND)
  add_executable(nfq_delay ${PROJECT_SOURCE_DIR}/tests/tools/nfq_delay.c)
  target_link_libraries(nfq_delay PRIVATE PkgConfig::NETFILTER_QUEUE)
  target_compile_options(nfq_delay PRIVATE -Wall -Wextra $<$<BOOL:${TRUSTFLY_WERROR}>:-Werror>)
  set(_nfq_arg --nfq-delay $<TARGET_FILE:nfq_delay>)
else()
  message(STATUS "libnetfilter_queue not found: system.faults.link_loss_delay is skipped")
endif()

# One mission per fault, realtime at speed 1 (docs/reliability.md says why); each under ~2 min.
# `resume` flies lockstep instead: the sim killed and restarted from its checkpoint mid-flight,
# the whole flight then compared with the uninterrupted batch flight of the same seed
# (docs/loop.md "Restarts in lockstep"). Exit code 77 (no root / no tool) marks a test skipped.
set(_faults
  "kill_each_service\;kill\;110"
  "planner_host_silent\;cut\;111"
  "link_loss_delay\;lossy\;112"
  "esdf_stops\;esdf\;113"
  "sim_restart_lockstep\;resume\;114")
foreach(_entry ${_faults})
  list(GET _entry 0 _name)
  list(GET _entry 1 _scenario)
  list(GET _entry 2 _domain)
  add_test(NAME system.faults.${_name}
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/fault_mission.py ${_scenario}
                   --build ${PROJECT_BINARY_DIR} --domain ${_domain} ${_nfq_arg})
  set_tests_properties(system.faults.${_name} PROPERTIES
    LABELS system TIMEOUT 300 RESOURCE_LOCK dds SKIP_RETURN_CODE 77)
endforeach()
