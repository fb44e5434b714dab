# The supervisor (orchestration/supervisor, SPEC 6): `up` / `status` / `down` and launch files.
# Fast checks over fake services, no DDS (integration); whole missions through the five real
# services, on this machine and on two emulated hosts per discovery mode (system). Each mission
# test has its own DDS domain; the two-host ones need root and `ip netns` (exit 77 = skipped).
add_test(NAME integration.supervisor_launch_files_and_runs
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_supervisor.py)
set_tests_properties(integration.supervisor_launch_files_and_runs PROPERTIES
  LABELS integration TIMEOUT 180)

# The DDS domain lock of every mission (orchestration/supervisor/domains.py), in a private lock
# dir: simultaneous allocations, a dead holder's lock taken over, held domains refused.
add_test(NAME integration.supervisor_domain_lock
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_domains.py)
set_tests_properties(integration.supervisor_domain_lock PROPERTIES
  LABELS integration TIMEOUT 60)

# No test disappears silently: the skip policy of `orchestration/trustfly test` on a scratch
# CTest project (skipped and disabled tests counted; in CI only allow-listed ones pass).
add_test(NAME integration.ci_skip_policy
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_skip_policy.py ${CMAKE_BINARY_DIR})
set_tests_properties(integration.ci_skip_policy PROPERTIES LABELS integration TIMEOUT 60)

set(_services_built TRUE)
foreach(_target trustfly-sim trustfly-perception trustfly-trust trustfly-planner trustfly-operator)
  if(NOT TARGET ${_target})
    set(_services_built FALSE)
  endif()
endforeach()
if(TRUSTFLY_BUILD_DDS AND _services_built)
  # name; scenario [mode]; DDS domain id
  set(_missions
    "mission_up_status\;up\;120"
    "restart_after_sigkill\;restart\;121"
    "config_error_not_restarted\;bad_config\;122"
    "two_hosts_multicast\;two_hosts multicast\;123"
    "two_hosts_peers\;two_hosts peers\;124"
    "two_hosts_discovery_server\;two_hosts discovery_server\;125")
  foreach(_entry ${_missions})
    list(GET _entry 0 _name)
    list(GET _entry 1 _scenario)
    list(GET _entry 2 _domain)
    separate_arguments(_scenario)
    add_test(NAME system.supervisor.${_name}
             COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/mission_tests.py ${_scenario}
                     --domain ${_domain} --build ${PROJECT_BINARY_DIR})
    set_tests_properties(system.supervisor.${_name} PROPERTIES
      LABELS system TIMEOUT 300 RESOURCE_LOCK dds SKIP_RETURN_CODE 77
      ENVIRONMENT "ROS_DOMAIN_ID=${_domain}")
  endforeach()
endif()
