# trustfly_planner_core: primitive tree, Frechet selection, MINCO optimisation (paper sec. 5).
# No DDS here: the node wraps this library.
add_library(trustfly_planner_core
  src/primitive.cpp
  src/frechet.cpp
  src/safety_check.cpp
  src/primitive_tree.cpp
  src/minco.cpp
  src/trajectory_optimizer.cpp
  src/planner.cpp
  src/planner_config.cpp
)
add_library(trustfly::planner_core ALIAS trustfly_planner_core)
target_include_directories(trustfly_planner_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(trustfly_planner_core PUBLIC trustfly::common Eigen3::Eigen
                                            PRIVATE trustfly::options)
