# libFuzzer targets over everything a service reads from outside
# (docs/reliability.md "Bad input"):
#   fuzz_messages: bytes -> Fast CDR deserialisation (the PubSubType path Fast DDS uses) of each
#                  validated message type -> its validator (common/dds convert.hpp) -> the
#                  DDS-free value; for the plain LocalEsdf / PointCloud the bytes fill the header
#                  fields and the data (data sharing hands any bit pattern to the reader).
#   fuzz_config:   bytes -> YAML file -> every service's config loader; ConfigError is the only
#                  failure allowed.
# Clang only, in a separate tree (orchestration/trustfly test does this):
#   CC=clang CXX=clang++ cmake -S . -B build-fuzz -G Ninja -DTRUSTFLY_FUZZ=ON
#   cmake --build build-fuzz --target trustfly_fuzz && ctest --test-dir build-fuzz -L fuzz
# Each ctest entry runs one fuzzer for TRUSTFLY_FUZZ_SECONDS over the committed seed corpus
# (corpus/, read-only: new inputs go to a scratch folder in the build tree).
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "TRUSTFLY_FUZZ=ON needs clang (CC=clang CXX=clang++), not ${CMAKE_CXX_COMPILER_ID}")
endif()
if(NOT TRUSTFLY_BUILD_DDS)
  message(FATAL_ERROR "TRUSTFLY_FUZZ=ON needs TRUSTFLY_BUILD_DDS=ON (the message types)")
endif()
set(TRUSTFLY_FUZZ_SECONDS 20 CACHE STRING "Wall-clock seconds each ctest fuzz entry runs")

function(trustfly_add_fuzzer name)
  cmake_parse_arguments(ARG "" "CORPUS" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} trustfly::options)
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  set(scratch ${CMAKE_CURRENT_BINARY_DIR}/${name}_scratch)
  add_test(NAME fuzz.${name}
    COMMAND ${CMAKE_COMMAND} -E env UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
            ASAN_OPTIONS=detect_leaks=1
            ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzzer.sh $<TARGET_FILE:${name}> ${scratch}
            ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${ARG_CORPUS} ${TRUSTFLY_FUZZ_SECONDS})
  set_tests_properties(fuzz.${name} PROPERTIES LABELS fuzz
                       TIMEOUT 300)
endfunction()

trustfly_add_fuzzer(fuzz_messages
  SOURCES fuzz_messages.cpp
  LIBS trustfly::dds
  CORPUS messages)

trustfly_add_fuzzer(fuzz_config
  SOURCES fuzz_config.cpp
  LIBS trustfly::mission_core trustfly::simulator trustfly::perception_core trustfly::trust_core
       trustfly::planner_core trustfly::operator_core
  CORPUS config)

# The seed corpus generator of corpus/messages (run by hand after an IDL change).
add_executable(fuzz_make_message_corpus make_message_corpus.cpp)
target_link_libraries(fuzz_make_message_corpus PRIVATE trustfly::dds trustfly::options)

add_custom_target(trustfly_fuzz DEPENDS fuzz_messages fuzz_config)
