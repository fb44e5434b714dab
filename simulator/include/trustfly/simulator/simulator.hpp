// The simulator core (SPEC 3.2): world + quadrotor + SE(3) controller + trajectory
// follower (fail-safe) + depth sensor + collision checking, stepped at the physics rate. No DDS:
// the trustfly-sim service wraps this class.
#pragma once

#include "trustfly/common/forest.hpp"
#include "trustfly/common/trajectory.hpp"
#include "trustfly/simulator/collision_checker.hpp"
#include "trustfly/simulator/controller.hpp"
#include "trustfly/simulator/depth_sensor.hpp"
#include "trustfly/simulator/quadrotor.hpp"
#include "trustfly/simulator/trajectory_follower.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

namespace trustfly::simulator {

struct SimulatorConfig {
  double physics_rate_hz{1000.0};  // RK4 step = 1 / physics_rate_hz; >= 500 Hz
  Eigen::Vector3d start_position_W{1.5, 0.0, 1.0};
  double start_yaw_rad{0.0};
  bool check_ground_contact{true};  // touching z = 0 raises a collision event (tree_index -1)
  QuadrotorParams quadrotor;
  ControllerConfig controller;
  FollowerConfig failsafe;
  DepthSensorConfig depth_sensor;
};

// Loads the YAML file (root key `simulator`, see simulator/config/simulator.yaml). Throws
// ConfigError naming the key on unknown keys, out-of-range values or wrong types.
SimulatorConfig loadSimulatorConfig(const std::string& yaml_path);
// Same, from a parsed document (its root must hold the `simulator` map).
SimulatorConfig parseSimulatorConfig(const YAML::Node& root);

struct SimulatorState {
  double time_s{0.0};
  Eigen::Vector3d position_W{Eigen::Vector3d::Zero()};
  Eigen::Vector3d velocity_W{Eigen::Vector3d::Zero()};
  Eigen::Vector3d acceleration_W{Eigen::Vector3d::Zero()};  // kinematic, incl. gravity
  Eigen::Quaterniond attitude_WB{Eigen::Quaterniond::Identity()};
  Eigen::Vector3d body_rates_B{Eigen::Vector3d::Zero()};
  RotorSpeeds rotor_speeds_radps{RotorSpeeds::Zero()};
};

class Simulator {
 public:
  // Throws std::invalid_argument on a physics rate below 500 Hz or an invalid sensor config.
  Simulator(const SimulatorConfig& config, ForestWorld world);

  // Hands a trajectory to the follower (see TrajectoryFollower::setTrajectory).
  bool setTrajectory(const Trajectory& trajectory, std::string* why = nullptr);

  // One physics step. Returns false (and does nothing) once the state has become non-finite;
  // error() then says why. Never throws.
  bool step();
  // Steps until time() has advanced by dt_s (rounded to whole steps). False on error.
  bool advance(double dt_s);

  double time() const { return static_cast<double>(steps_) * dt_s_; }
  std::uint64_t stepCount() const { return steps_; }
  double stepSize() const { return dt_s_; }
  SimulatorState state() const;

  // Depth frame at the present pose (world-frame hits + camera pose).
  void captureDepth(DepthFrame* frame);
  // Events raised since the previous call (one per contact onset with a tree or the ground).
  std::vector<CollisionEvent> takeCollisionEvents();
  std::uint64_t collisionCount() const { return collision_count_; }
  // Clearance [m] of the body to the nearest tree now, and the minimum over every step since
  // construction / resetHover (updated every step only when track_min_clearance is on).
  double clearance() const;
  double minClearance() const { return min_clearance_m_; }
  void setTrackMinClearance(bool on) { track_min_clearance_ = on; }

  // Hover at rest at position_W with yaw_rad, forgetting every plan and event; time continues.
  void resetHover(const Eigen::Vector3d& position_W, double yaw_rad);

  const ForestWorld& world() const { return world_; }
  const SimulatorConfig& config() const { return config_; }
  FollowerMode followerMode() const { return follower_.mode(); }
  const FlatOutput& lastReference() const { return last_reference_; }
  // The operator's yaw-rate command [rad/s] (the latest one the planner used): the yaw follows it
  // while the reference is slow (ControllerConfig::hover_yaw_follows_operator). Non-finite -> 0.
  void setOperatorYawRate(double radps) { operator_yaw_rate_radps_ = std::isfinite(radps) ? radps : 0.0; }
  double operatorYawRate() const { return operator_yaw_rate_radps_; }
  const ControlOutput& lastControl() const { return last_control_; }
  std::uint64_t saturatedSteps() const { return saturated_steps_; }
  bool ok() const { return error_.empty(); }
  const std::string& error() const { return error_; }

 private:
  void checkCollisions();

  SimulatorConfig config_;
  ForestWorld world_;
  double dt_s_;
  Quadrotor quadrotor_;
  SE3Controller controller_;
  TrajectoryFollower follower_;
  DepthSensor sensor_;
  CollisionChecker collision_;
  std::uint64_t steps_{0};
  FlatOutput last_reference_;
  double operator_yaw_rate_radps_{0.0};
  ControlOutput last_control_;
  Eigen::Vector3d acceleration_W_{Eigen::Vector3d::Zero()};
  std::vector<CollisionEvent> events_;
  int contact_tree_{-1};
  bool ground_contact_{false};
  std::uint64_t collision_count_{0};
  std::uint64_t saturated_steps_{0};
  bool track_min_clearance_{false};
  double min_clearance_m_;
  std::string error_;
};

}  // namespace trustfly::simulator
