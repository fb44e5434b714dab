# Generates C++ types and type supports for every IDL file in one fastddsgen invocation
# (PLATFORM.md: ~1 s of JVM start per call; -replace is mandatory; ROS 2 type names through
# -typeros2; no -typeobject, so no TypeInformation that Cyclone DDS would reject).
# Output stays in the build tree; target trustfly::msgs.
find_program(FASTDDSGEN fastddsgen REQUIRED)
find_package(fastcdr REQUIRED)
find_package(fastrtps 2.9 REQUIRED)

file(GLOB_RECURSE TRUSTFLY_IDL_FILES RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/*/msg/*.idl)
list(SORT TRUSTFLY_IDL_FILES)
set(TRUSTFLY_IDL_FILES ${TRUSTFLY_IDL_FILES} PARENT_SCOPE)

set(guarded_dir ${CMAKE_CURRENT_BINARY_DIR}/guarded)
set(gen_dir ${CMAKE_CURRENT_BINARY_DIR}/generated)
set(fwd_dir ${CMAKE_CURRENT_BINARY_DIR}/include)
set(guarded_files "")
set(gen_sources "")
set(gen_headers "")
foreach(rel ${TRUSTFLY_IDL_FILES})
  get_filename_component(base ${rel} NAME_WE)
  get_filename_component(rel_dir ${rel} DIRECTORY)
  string(REGEX REPLACE "\\.idl$" "" name ${rel})
  set(out ${guarded_dir}/${rel})
  add_custom_command(OUTPUT ${out}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${guarded_dir}/${rel_dir}
    COMMAND ${CMAKE_COMMAND} -DIN=${CMAKE_CURRENT_SOURCE_DIR}/${rel} -DOUT=${out} -DNAME=${name}
            -P ${PROJECT_SOURCE_DIR}/cmake/GuardIdl.cmake
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${rel} ${PROJECT_SOURCE_DIR}/cmake/GuardIdl.cmake
    COMMENT "Guarding ${rel}" VERBATIM)
  list(APPEND guarded_files ${out})
  # fastddsgen writes one flat folder but its headers include "pkg/msg/Type.h": forwarding
  # headers give both spellings (and let project code write the ROS-style path).
  foreach(suffix "" "PubSubTypes")
    set(fwd ${fwd_dir}/${rel_dir}/${base}${suffix}.h)
    if(NOT EXISTS ${fwd})
      file(WRITE ${fwd} "#pragma once\n#include <${base}${suffix}.h>  // flat generated folder\n")
    endif()
  endforeach()
  list(APPEND gen_sources ${gen_dir}/${base}.cxx ${gen_dir}/${base}PubSubTypes.cxx)
  list(APPEND gen_headers ${gen_dir}/${base}.h ${gen_dir}/${base}PubSubTypes.h)
endforeach()

add_custom_command(OUTPUT ${gen_sources} ${gen_headers}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${gen_dir}
  COMMAND ${FASTDDSGEN} -replace -typeros2 -cs -d ${gen_dir} -I ${guarded_dir} ${guarded_files}
          > ${CMAKE_CURRENT_BINARY_DIR}/fastddsgen.log
  DEPENDS ${guarded_files}
  COMMENT "fastddsgen: generating ${CMAKE_CURRENT_BINARY_DIR}/generated from idl/"
  VERBATIM)

add_library(trustfly_msgs ${gen_sources})
add_library(trustfly::msgs ALIAS trustfly_msgs)
target_include_directories(trustfly_msgs SYSTEM PUBLIC ${gen_dir} ${fwd_dir})
target_link_libraries(trustfly_msgs PUBLIC fastrtps fastcdr)
# Generated code is not ours to warn about.
target_compile_options(trustfly_msgs PRIVATE -w)
