# trustfly-sim: the DDS wrapper of the simulator core (simulator/, no DDS) that runs the tick
# protocol of docs/loop.md and records the flight (MetricsRecorder).
if(TRUSTFLY_BUILD_DDS)
  add_subdirectory(node)
endif()
