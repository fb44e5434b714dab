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
    if(_name STREQUAL "dataplane" AND NOT TRUSTFLY_BUILD_DDS)
      continue()
    endif()
    add_subdirectory(${_dir})
  endif()
endforeach()
