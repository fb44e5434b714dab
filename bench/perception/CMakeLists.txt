# trustfly_bench_perception: per-stage timing of the perception update in a dense synthetic forest,
# side by side with the naive OctoMap insertPointCloud + DynamicEDTOctomap pipeline.
find_package(octomap REQUIRED)
find_package(dynamicEDT3D REQUIRED)  # the config file is spelt dynamicEDT3DConfig.cmake
add_executable(trustfly_bench_perception bench_perception.cpp forest_sensor.cpp)
target_include_directories(trustfly_bench_perception SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS}
                                                                    ${DYNAMICEDT3D_INCLUDE_DIRS})
target_link_libraries(trustfly_bench_perception PRIVATE
  trustfly::perception_core trustfly::bench_report ${DYNAMICEDT3D_LIBRARIES} ${OCTOMAP_LIBRARIES}
  trustfly::options)
