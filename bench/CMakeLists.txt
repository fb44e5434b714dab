# Benchmarks: each subfolder builds one executable `trustfly_bench_<name>` that prints a Markdown
# table and, with `--json PATH`, writes {"benchmark": name, "metrics": {...}}. Run them as
# `orchestration/trustfly bench <name> [--json PATH]`.
add_library(trustfly_bench_report INTERFACE)
add_library(trustfly::bench_report ALIAS trustfly_bench_report)
target_include_directories(trustfly_bench_report INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)

file(GLOB _dirs LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(_dir ${_dirs})
  get_filename_component(_name ${_dir} NAME)
  if(IS_DIRECTORY ${_dir} AND EXISTS ${_dir}/CMakeLists.txt)
    # A benchmark is built when what it measures is (TRUSTFLY_COMPONENTS, TRUSTFLY_BUILD_DDS).
    set(_enabled FALSE)
    if(_name STREQUAL "dataplane" OR _name STREQUAL "loop")
      set(_enabled ${TRUSTFLY_BUILD_DDS})
    else()
      foreach(_component ${TRUSTFLY_COMPONENTS})
        get_filename_component(_component_name ${_component} NAME)
        if(_component_name STREQUAL _name OR (_component_name STREQUAL "simulator" AND _name STREQUAL "sim"))
          set(_enabled TRUE)
        endif()
      endforeach()
    endif()
    if(NOT _enabled)
      continue()
    endif()
    add_subdirectory(${_dir})
  endif()
endforeach()
