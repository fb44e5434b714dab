# Container test (SPEC 6): the five services in podman containers on two simulated hosts
# (network namespaces made by the test), one sparse mission. Label `container`: run it with
#   ctest --test-dir BUILD -L container --output-on-failure
# It needs root, podman and runc, else it is skipped (exit 77). It takes the dds lock although
# its traffic stays inside its own namespaces: a mission next to the timing-sensitive DDS tests
# would slow them down on a small machine.

# The Dask worker image (orchestration/containers/build_worker_image.sh) as the one worker of a
# scheduler on an emulated host: the 2 flights of `experiment --operators 1 --forests sparse
# --cluster tcp://...` fly in the container and give the local pool's flights.csv. Needs only
# the mission binary; root, podman, runc, ip netns and python3-distributed, else skipped (77).
if("services/mission" IN_LIST TRUSTFLY_COMPONENTS)
  add_test(NAME container.worker_image_flight
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/worker_image_flight.py
                   ${CMAKE_BINARY_DIR})
  set_tests_properties(container.worker_image_flight PROPERTIES
    LABELS container TIMEOUT 600 RESOURCE_LOCK dds SKIP_RETURN_CODE 77
    ENVIRONMENT "MPLBACKEND=Agg;PYTHONDONTWRITEBYTECODE=1")
endif()

set(_services sim perception trust planner operator)
foreach(_svc ${_services})
  if(NOT "services/${_svc}" IN_LIST TRUSTFLY_COMPONENTS)
    return()  # the image needs all five executables
  endif()
endforeach()
add_test(NAME container.two_hosts_sparse_mission
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/fly_in_containers.sh ${CMAKE_BINARY_DIR})
set_tests_properties(container.two_hosts_sparse_mission PROPERTIES
  LABELS container TIMEOUT 1500 RESOURCE_LOCK dds SKIP_RETURN_CODE 77)
