include(TrustflyIdl)
trustfly_generate_idl(TARGET trustfly_bench_msgs ROOT ${CMAKE_CURRENT_SOURCE_DIR}/idl
  FILES trustfly_bench_msgs/msg/Payload64K.idl trustfly_bench_msgs/msg/Payload2M.idl
        trustfly_bench_msgs/msg/Payload8M.idl)
add_executable(trustfly_bench_dataplane bench_dataplane.cpp)
target_link_libraries(trustfly_bench_dataplane PRIVATE trustfly::dds trustfly_bench_msgs
                                               trustfly::bench_report trustfly::options)
