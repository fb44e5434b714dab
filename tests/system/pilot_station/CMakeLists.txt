# The pilot station (services/bridge/station) flown in Debian's chromium by puppeteer-core during
# a live `fly --pilot web` mission. pilot_station.npm_install puts puppeteer-core into the build
# tree; without chromium, Node.js, the package or the station's bundle the test skips itself.
# fly's --pilot web flags (refused speeds, --hide-method) are checked without flying.
add_test(NAME integration.fly_pilot_web_flags
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_fly_web_flags.py)
set_tests_properties(integration.fly_pilot_web_flags PROPERTIES LABELS integration TIMEOUT 60)

find_program(TRUSTFLY_NODE_EXE node)
find_program(TRUSTFLY_NPM_EXE npm)
if(TRUSTFLY_NODE_EXE AND TRUSTFLY_NPM_EXE)
  set(_npm_dir ${CMAKE_CURRENT_BINARY_DIR}/npm)
  add_test(NAME pilot_station.npm_install
           COMMAND sh ${PROJECT_SOURCE_DIR}/tests/tools/npm_install.sh ${TRUSTFLY_NPM_EXE} ${_npm_dir}
                   trustfly-pilot-station-test 200
                   puppeteer-core@25.16.0)
  set_tests_properties(pilot_station.npm_install PROPERTIES
    LABELS system TIMEOUT 240 FIXTURES_SETUP pilot_station_npm)
  add_test(NAME system.pilot_station
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_pilot_station.py
                   ${CMAKE_BINARY_DIR} ${_npm_dir})
  set_tests_properties(system.pilot_station PROPERTIES
    LABELS system TIMEOUT 240 RESOURCE_LOCK dds FIXTURES_REQUIRED pilot_station_npm
    SKIP_RETURN_CODE 77)
endif()
