trustfly_add_gtest(NAME test_perception
  SOURCES test_esdf_view.cpp test_signed_edt.cpp test_local_mapper.cpp test_perception_config.cpp
  LIBS trustfly::perception_core trustfly::common
  LABELS unit)
target_compile_definitions(test_perception PRIVATE
  TRUSTFLY_PERCEPTION_CONFIG="${CMAKE_CURRENT_SOURCE_DIR}/../../../services/perception/config/perception.yaml")
