# Project-wide target helpers: warnings and sanitizers are attached per target through the
# interface library trustfly::options, never through global CMAKE_CXX_FLAGS.
include_guard(GLOBAL)

add_library(trustfly_options INTERFACE)
add_library(trustfly::options ALIAS trustfly_options)
target_compile_options(trustfly_options INTERFACE -Wall -Wextra -Wpedantic -Wshadow=local
                                                  -Wnon-virtual-dtor)
if(TRUSTFLY_WERROR)
  target_compile_options(trustfly_options INTERFACE -Werror)
endif()
if(TRUSTFLY_SANITIZE)
  target_compile_options(trustfly_options INTERFACE -fsanitize=${TRUSTFLY_SANITIZE}
                                                    -fno-omit-frame-pointer -fno-sanitize-recover=all)
  target_link_options(trustfly_options INTERFACE -fsanitize=${TRUSTFLY_SANITIZE})
endif()

if(TRUSTFLY_FUZZ)
  # tests/fuzz: every project library gets libFuzzer's coverage feedback and ASan + UBSan (the
  # fuzz targets themselves link -fsanitize=fuzzer). Clang only, in its own build tree.
  target_compile_options(trustfly_options INTERFACE -fsanitize=fuzzer-no-link,address,undefined
                                                    -fno-omit-frame-pointer -fno-sanitize-recover=all)
  target_link_options(trustfly_options INTERFACE -fsanitize=address,undefined)
endif()

# trustfly_add_gtest(NAME name SOURCES a.cpp b.cpp LIBS lib... LABELS unit|integration|system
#                    [TIMEOUT seconds] [DDS])
# One executable per test file group; every GoogleTest case becomes its own CTest test carrying
# the label, so `ctest -L unit` runs the fast ones. DDS tests take the "dds" resource lock: they
# share one domain and must not see each other's participants, so they never run concurrently.
include(GoogleTest)
function(trustfly_add_gtest)
  cmake_parse_arguments(ARG "DDS" "NAME;TIMEOUT" "SOURCES;LIBS;LABELS" ${ARGN})
  if(NOT ARG_LABELS)
    message(FATAL_ERROR "trustfly_add_gtest(${ARG_NAME}): LABELS (unit|integration|system) required")
  endif()
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 120)
  endif()
  add_executable(${ARG_NAME} ${ARG_SOURCES})
  target_link_libraries(${ARG_NAME} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main
                                            trustfly::options)
  set(extra "")
  if(ARG_DDS)
    set(extra RESOURCE_LOCK dds)
  endif()
  gtest_discover_tests(${ARG_NAME}
    PROPERTIES LABELS "${ARG_LABELS}" TIMEOUT ${ARG_TIMEOUT} ${extra}
    DISCOVERY_TIMEOUT 60)
endfunction()
