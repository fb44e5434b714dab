# `trustfly experiment` batch flights through the flight cache on the local pool and on Dask
# LocalClusters bound to 127.0.0.1 (orchestration/flights; docs/cluster.md). Each test case
# is its own CTest test; all of them together take about two minutes on a loaded 2-core machine.
set(_python /usr/bin/python3)
if(NOT EXISTS ${_python})
  message(STATUS "tests/integration/experiment: ${_python} not found, tests not added")
  return()
endif()
# case; TIMEOUT (s)
# The flights fill both cores: they take the dds lock too, so no timing-sensitive DDS test
# runs beside them.
set(_cases "BadOptionsTest\;30" "FailedFlightTest\;90" "ResumeTest\;120"
           "ClusterMatchesLocalPoolTest\;240" "WorkerLossTest\;150")
foreach(_entry ${_cases})
  list(GET _entry 0 _case)
  list(GET _entry 1 _timeout)
  add_test(NAME integration.experiment_cluster.${_case}
           COMMAND ${_python} ${CMAKE_CURRENT_SOURCE_DIR}/test_experiment_cluster.py
                   ${PROJECT_BINARY_DIR} ${_case})
  set_tests_properties(integration.experiment_cluster.${_case} PROPERTIES
    LABELS integration TIMEOUT ${_timeout} RESOURCE_LOCK "experiment_cpu;dds"
    ENVIRONMENT "MPLBACKEND=Agg;PYTHONDONTWRITEBYTECODE=1")
endforeach()

# `experiment --cluster tcp://...` on a Dask scheduler and two workers, each on a host of its
# own (network namespaces the test makes and removes; root). About a minute on a 2-core machine
# at load 4; exit 77 (skipped) without root or `ip netns`.
add_test(NAME integration.experiment_hosts.ClusterOnHostsMatchesLocalPoolTest
         COMMAND ${_python} ${CMAKE_CURRENT_SOURCE_DIR}/test_experiment_hosts.py
                 ${PROJECT_BINARY_DIR} ClusterOnHostsMatchesLocalPoolTest)
set_tests_properties(integration.experiment_hosts.ClusterOnHostsMatchesLocalPoolTest PROPERTIES
  LABELS integration TIMEOUT 240 RESOURCE_LOCK "experiment_cpu;dds" SKIP_RETURN_CODE 77
  ENVIRONMENT "MPLBACKEND=Agg;PYTHONDONTWRITEBYTECODE=1")
