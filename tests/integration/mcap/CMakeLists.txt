# trustfly::mcap against Foxglove's own MCAP reader (Node.js + npm packages installed into the
# build tree, never the source tree): mcap.npm_install fetches them once; without Node.js or a
# registry the reader test skips itself. No DDS.
find_package(nlohmann_json 3.10 REQUIRED)
find_program(TRUSTFLY_NODE_EXE node)
find_program(TRUSTFLY_NPM_EXE npm)
if(TRUSTFLY_NODE_EXE AND TRUSTFLY_NPM_EXE)
  set(_npm_dir ${CMAKE_CURRENT_BINARY_DIR}/npm)
  add_test(NAME mcap.npm_install
           COMMAND sh ${PROJECT_SOURCE_DIR}/tests/tools/npm_install.sh ${TRUSTFLY_NPM_EXE} ${_npm_dir}
                   trustfly-mcap-test-reader 100
                   @mcap/core@2.2.2 @foxglove/wasm-zstd@1.0.1 @foxglove/wasm-lz4@1.0.2 @foxglove/rosmsg@5.0.5 @foxglove/rosmsg2-serialization@3.1.0)
  set_tests_properties(mcap.npm_install PROPERTIES
    LABELS integration TIMEOUT 120 FIXTURES_SETUP mcap_npm)
  add_executable(test_mcap_js_reader test_mcap_js_reader.cpp)
  target_link_libraries(test_mcap_js_reader PRIVATE trustfly::mcap nlohmann_json::nlohmann_json
                                                    GTest::gtest GTest::gtest_main trustfly::options)
  target_compile_definitions(test_mcap_js_reader PRIVATE
    TRUSTFLY_NODE_EXE="${TRUSTFLY_NODE_EXE}"
    TRUSTFLY_MCAP_NPM_DIR="${_npm_dir}"
    TRUSTFLY_MCAP_JS_READER="${CMAKE_CURRENT_SOURCE_DIR}/read_mcap.cjs")
  add_test(NAME McapJsReader.IndexedAndStreamReadsSeeEveryMessage COMMAND test_mcap_js_reader)
  set_tests_properties(McapJsReader.IndexedAndStreamReadsSeeEveryMessage PROPERTIES
    LABELS integration TIMEOUT 60 FIXTURES_REQUIRED mcap_npm
    SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]")
endif()
