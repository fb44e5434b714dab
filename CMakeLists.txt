cmake_minimum_required(VERSION 3.22)
project(trustfly VERSION 0.1.0 LANGUAGES C CXX)

# ---- Options -------------------------------------------------------------------------------
option(TRUSTFLY_BUILD_DDS "Build the IDL types, the DDS layer, the services and DDS tests" ON)
option(TRUSTFLY_WERROR "Treat compiler warnings as errors (CI turns this on)" OFF)
set(TRUSTFLY_SANITIZE "" CACHE STRING "Sanitizers to build with, e.g. 'address,undefined'")
option(TRUSTFLY_FUZZ "Build the libFuzzer targets of tests/fuzz (clang only; use a separate build tree)" OFF)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(TrustflyTargets)

# ---- Dependencies (all from Debian, see orchestration/debian-packages.txt) ----------------
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(GTest REQUIRED)
find_package(Threads REQUIRED)

enable_testing()

# ---- Libraries, services, tests ------------------------------------------------------------
add_subdirectory(common)
if(TRUSTFLY_BUILD_DDS)
  add_subdirectory(idl)
  add_subdirectory(common/dds)
endif()
set(TRUSTFLY_COMPONENTS "simulator;services/trust;services/perception;services/planner;services/operator;services/sim;services/mission;services/bridge"
    CACHE STRING "Component folders to build (each added if it has a CMakeLists.txt)")
foreach(component ${TRUSTFLY_COMPONENTS})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${component}/CMakeLists.txt)
    add_subdirectory(${component})
  endif()
endforeach()
add_subdirectory(tests)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()
