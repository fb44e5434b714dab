# Test tree: unit/ (cores, seconds), integration/ (processes over DDS), system/ (missions).
# Every subfolder that exists is added; each declares its tests with trustfly_add_gtest(... LABELS).
foreach(kind unit integration system)
  file(GLOB _dirs LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/${kind}/*)
  foreach(_dir ${_dirs})
    if(IS_DIRECTORY ${_dir} AND EXISTS ${_dir}/CMakeLists.txt)
      get_filename_component(_name ${_dir} NAME)
      # Tests of a component folder are built only when that component is (TRUSTFLY_COMPONENTS).
      set(_enabled FALSE)
      if(_name STREQUAL "common" OR _name STREQUAL "idl" OR _name STREQUAL "report" OR _name STREQUAL "ros2_msgs" OR
         _name STREQUAL "supervisor" OR _name STREQUAL "mcap")
        set(_enabled TRUE)
      elseif(_name STREQUAL "dds" OR _name STREQUAL "loopback" OR _name STREQUAL "cyclone_dds" OR
             _name STREQUAL "mission_dds" OR _name STREQUAL "security" OR _name STREQUAL "faults")
        set(_enabled ${TRUSTFLY_BUILD_DDS})
      elseif(_name STREQUAL "bad_input" OR _name STREQUAL "secure_mission" OR
             _name STREQUAL "recording" OR _name STREQUAL "pilot_station")
        # Starts every service executable: needs all of them (a recording also the recorder,
        # the pilot station the bridge that serves it).
        set(_enabled ${TRUSTFLY_BUILD_DDS})
        set(_services sim perception trust planner operator)
        if(_name STREQUAL "recording" OR _name STREQUAL "pilot_station")
          list(APPEND _services bridge)
        endif()
        foreach(_service ${_services})
          if(NOT "services/${_service}" IN_LIST TRUSTFLY_COMPONENTS)
            set(_enabled FALSE)
          endif()
        endforeach()
      elseif(_name STREQUAL "experiment" OR _name STREQUAL "sweep")
        # `trustfly experiment` over the batch mission binary.
        if("services/mission" IN_LIST TRUSTFLY_COMPONENTS)
          set(_enabled TRUE)
        endif()
      elseif(_name MATCHES "_dds$")
        # <service>_dds: the DDS tests of a service node, built with that service.
        string(REGEX REPLACE "_dds$" "" _service ${_name})
        if(TRUSTFLY_BUILD_DDS AND "services/${_service}" IN_LIST TRUSTFLY_COMPONENTS)
          set(_enabled TRUE)
        endif()
      else()
        foreach(_component ${TRUSTFLY_COMPONENTS})
          get_filename_component(_component_name ${_component} NAME)
          if(_component_name STREQUAL _name)
            set(_enabled TRUE)
          endif()
        endforeach()
      endif()
      if(NOT _enabled)
        continue()
      endif()
      add_subdirectory(${_dir} ${CMAKE_CURRENT_BINARY_DIR}/${kind}/${_name})
    endif()
  endforeach()
endforeach()

# libFuzzer targets (clang only, separate build tree: see tests/fuzz/CMakeLists.txt).
if(TRUSTFLY_FUZZ)
  add_subdirectory(fuzz)
endif()
if(TRUSTFLY_BUILD_DDS)  # label container (podman, root)
  add_subdirectory(container)
endif()
