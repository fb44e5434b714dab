# trustfly_generate_idl(TARGET name ROOT dir FILES rel/a.idl rel/b.idl ...)
# Generates C++ types and type supports for the IDL files (paths relative to ROOT, laid out as
# <pkg>/msg/<Type>.idl) in ONE fastddsgen invocation (PLATFORM.md: ~1 s of JVM start per call;
# -replace is mandatory; ROS 2 type names through -typeros2; no -typeobject, so no
# TypeInformation that Cyclone DDS would reject). Output stays in the build tree; the result is a
# static library target `name` whose users include "<pkg>/msg/<Type>.h" / "...PubSubTypes.h".
include_guard(GLOBAL)
find_program(FASTDDSGEN fastddsgen REQUIRED)
find_package(fastcdr REQUIRED)
find_package(fastrtps 2.9 REQUIRED)

function(trustfly_generate_idl)
  cmake_parse_arguments(ARG "" "TARGET;ROOT" "FILES" ${ARGN})
  set(work ${CMAKE_CURRENT_BINARY_DIR}/${ARG_TARGET}_idl)
  set(guarded_dir ${work}/guarded)
  set(gen_dir ${work}/generated)
  set(fwd_dir ${work}/include)
  set(guarded_files "")
  set(gen_sources "")
  set(gen_headers "")
  foreach(rel ${ARG_FILES})
    get_filename_component(base ${rel} NAME_WE)
    get_filename_component(rel_dir ${rel} DIRECTORY)
    string(REGEX REPLACE "\\.idl$" "" name ${rel})
    set(out ${guarded_dir}/${rel})
    add_custom_command(OUTPUT ${out}
      COMMAND ${CMAKE_COMMAND} -E make_directory ${guarded_dir}/${rel_dir}
      COMMAND ${CMAKE_COMMAND} -DIN=${ARG_ROOT}/${rel} -DOUT=${out} -DNAME=${name}
              -P ${PROJECT_SOURCE_DIR}/cmake/GuardIdl.cmake
      DEPENDS ${ARG_ROOT}/${rel} ${PROJECT_SOURCE_DIR}/cmake/GuardIdl.cmake
      COMMENT "Guarding ${rel}" VERBATIM)
    list(APPEND guarded_files ${out})
    list(APPEND gen_sources ${gen_dir}/${base}.cxx ${gen_dir}/${base}PubSubTypes.cxx)
    list(APPEND gen_headers ${gen_dir}/${base}.h ${gen_dir}/${base}PubSubTypes.h)
    # fastddsgen writes one flat folder but its headers include "pkg/msg/Type.h": forwarding
    # headers give both spellings (and let project code write the ROS-style path).
    foreach(suffix "" "PubSubTypes")
      set(fwd ${fwd_dir}/${rel_dir}/${base}${suffix}.h)
      if(NOT EXISTS ${fwd})
        file(WRITE ${fwd} "#pragma once\n#include <${base}${suffix}.h>  // flat generated folder\n")
      endif()
    endforeach()
  endforeach()

  # The file list travels in a file: a CMake list does not survive a command line intact.
  file(WRITE ${work}/idl_files.txt "${guarded_files}")
  add_custom_command(OUTPUT ${gen_sources} ${gen_headers}
    COMMAND ${CMAKE_COMMAND} -DFASTDDSGEN=${FASTDDSGEN} -DGEN_DIR=${gen_dir}
            -DINCLUDE_DIR=${guarded_dir} -DLIST_FILE=${work}/idl_files.txt -DLOG=${work}/fastddsgen.log
            -P ${PROJECT_SOURCE_DIR}/cmake/RunFastddsgen.cmake
    DEPENDS ${guarded_files} ${PROJECT_SOURCE_DIR}/cmake/RunFastddsgen.cmake
    COMMENT "fastddsgen: ${ARG_TARGET} (${work}/generated)"
    VERBATIM)

  add_library(${ARG_TARGET} STATIC ${gen_sources})
  target_include_directories(${ARG_TARGET} SYSTEM PUBLIC ${gen_dir} ${fwd_dir})
  target_link_libraries(${ARG_TARGET} PUBLIC fastrtps fastcdr)
  target_compile_options(${ARG_TARGET} PRIVATE -w)  # generated code is not ours to warn about
endfunction()
