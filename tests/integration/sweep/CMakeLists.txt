# `trustfly sweep` over the batch mission binary, and its `--check-config` mode
# (orchestration/flights/sweep.py; docs/cluster.md, "Sweeps"). Each test case is its own CTest
# test; together they take well under three minutes on a loaded 2-core machine.
set(_python /usr/bin/python3)
if(NOT EXISTS ${_python})
  message(STATUS "tests/integration/sweep: ${_python} not found, tests not added")
  return()
endif()
# case; TIMEOUT (s)
set(_cases "CheckConfigTest\;30" "BadSweepTest\;60" "FailedFlightTest\;60" "ResumeTest\;120")
foreach(_entry ${_cases})
  list(GET _entry 0 _case)
  list(GET _entry 1 _timeout)
  add_test(NAME integration.sweep.${_case}
           COMMAND ${_python} ${CMAKE_CURRENT_SOURCE_DIR}/test_sweep.py ${PROJECT_BINARY_DIR}
                   ${_case})
  set_tests_properties(integration.sweep.${_case} PROPERTIES
    LABELS integration TIMEOUT ${_timeout} RESOURCE_LOCK "experiment_cpu;dds"
    ENVIRONMENT "MPLBACKEND=Agg;PYTHONDONTWRITEBYTECODE=1")
endforeach()
