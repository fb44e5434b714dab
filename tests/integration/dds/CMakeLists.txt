include(TrustflyIdl)
trustfly_generate_idl(TARGET trustfly_test_msgs ROOT ${CMAKE_CURRENT_SOURCE_DIR}/idl
                      FILES trustfly_test_msgs/msg/KeyedSample.idl)

trustfly_add_gtest(NAME test_dds_layout
  SOURCES test_layout.cpp
  LIBS trustfly::msgs
  LABELS unit)

add_executable(trustfly_test_zero_copy_peer zero_copy_peer.cpp)
target_link_libraries(trustfly_test_zero_copy_peer PRIVATE trustfly::dds trustfly::options)

add_executable(trustfly_test_vendor_default_peer vendor_default_peer.cpp)
target_link_libraries(trustfly_test_vendor_default_peer PRIVATE trustfly::msgs fastrtps)

trustfly_add_gtest(NAME test_dds_participant
  SOURCES test_participant.cpp test_zero_copy.cpp shm_address.cpp
  LIBS trustfly::dds trustfly_test_msgs
  LABELS integration
  TIMEOUT 120
  DDS)
target_compile_definitions(test_dds_participant PRIVATE
  TRUSTFLY_ZERO_COPY_PEER="$<TARGET_FILE:trustfly_test_zero_copy_peer>"
  TRUSTFLY_VENDOR_DEFAULT_PEER="$<TARGET_FILE:trustfly_test_vendor_default_peer>")
add_dependencies(test_dds_participant trustfly_test_zero_copy_peer trustfly_test_vendor_default_peer)
