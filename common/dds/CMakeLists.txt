# trustfly_dds: the only DDS code outside services/ — participant from the QoS profiles, the
# topic registry, typed writers/readers with the zero-copy path, the DDS Security preflight.
find_package(fastrtps 2.9 REQUIRED)
find_package(OpenSSL 3 REQUIRED)  # libcrypto: security_check.cpp (Fast DDS links it too)
add_library(trustfly_dds
  src/participant.cpp
  src/endpoint.cpp
  src/topics.cpp
  src/convert.cpp
  src/security_check.cpp
)
add_library(trustfly::dds ALIAS trustfly_dds)
target_include_directories(trustfly_dds PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(trustfly_dds PUBLIC trustfly::msgs trustfly::common fastrtps Threads::Threads
                                   PRIVATE trustfly::options OpenSSL::Crypto)
target_compile_definitions(trustfly_dds PRIVATE
  TRUSTFLY_DEFAULT_QOS_PROFILES="${PROJECT_SOURCE_DIR}/orchestration/qos/profiles.xml")

add_executable(trustfly-topics src/topics_main.cpp)
target_link_libraries(trustfly-topics PRIVATE trustfly::dds trustfly::options)
