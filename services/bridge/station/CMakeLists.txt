# The pilot station (a browser page served by trustfly-bridge, docs/pilot_station.md): target
# trustfly_station runs `npm ci` from the committed package-lock.json in the build tree and
# bundles the page with esbuild into ${CMAKE_CURRENT_BINARY_DIR}/dist, the bridge's default
# --station-dir. Without node and npm it is not built (a message here); without a registry the
# build goes on without it (tools/build_station.py).
find_program(TRUSTFLY_NODE_EXE node)
find_program(TRUSTFLY_NPM_EXE npm)
if(NOT TRUSTFLY_NODE_EXE OR NOT TRUSTFLY_NPM_EXE)
  message(STATUS "trustfly: pilot station not built (node or npm not found); "
                 "trustfly-bridge serves no page")
  return()
endif()
file(GLOB _station_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.js)
add_custom_command(
  OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/station.stamp
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tools/build_station.py
          --npm ${TRUSTFLY_NPM_EXE} --node ${TRUSTFLY_NODE_EXE}
          ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/package.json ${CMAKE_CURRENT_SOURCE_DIR}/package-lock.json
          ${CMAKE_CURRENT_SOURCE_DIR}/index.html ${CMAKE_CURRENT_SOURCE_DIR}/mapping.yaml
          ${CMAKE_CURRENT_SOURCE_DIR}/tools/build_station.py
          ${CMAKE_CURRENT_SOURCE_DIR}/tools/mapping_to_json.py ${_station_sources}
  COMMENT "Pilot station: npm ci and esbuild into ${CMAKE_CURRENT_BINARY_DIR}/dist"
  VERBATIM)
add_custom_target(trustfly_station ALL DEPENDS ${CMAKE_CURRENT_BINARY_DIR}/station.stamp)
