#include "trustfly/simulator/simulator.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

namespace trustfly::simulator {

namespace {
double checkedStep(double rate_hz) {
  if (!(rate_hz >= 500.0) || !std::isfinite(rate_hz)) {
    throw std::invalid_argument("Simulator: physics_rate_hz must be >= 500");
  }
  return 1.0 / rate_hz;
}
}  // namespace

Simulator::Simulator(const SimulatorConfig& config, ForestWorld world)
    : config_(config),
      world_(std::move(world)),
      dt_s_(checkedStep(config.physics_rate_hz)),
      quadrotor_(config.quadrotor),
      controller_(config.controller, config.quadrotor),
      follower_(config.failsafe),
      sensor_(config.depth_sensor),
      collision_(world_, config.quadrotor.body_radius_m),
      min_clearance_m_(std::numeric_limits<double>::infinity()) {
  resetHover(config.start_position_W, config.start_yaw_rad);
}

void Simulator::resetHover(const Eigen::Vector3d& position_W, double yaw_rad) {
  QuadrotorState s;
  s.position_W = position_W;
  s.attitude_WB = Eigen::Quaterniond(Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()));
  s.rotor_speeds_radps.setConstant(config_.quadrotor.hoverRotorSpeed());
  quadrotor_.setState(s);
  follower_.resetHover(position_W);
  controller_.setHeldYaw(yaw_rad);
  operator_yaw_rate_radps_ = 0.0;
  last_reference_ = FlatOutput{};
  last_reference_.position_W = position_W;
  acceleration_W_.setZero();
  events_.clear();
  contact_tree_ = -1;
  ground_contact_ = false;
  min_clearance_m_ = std::numeric_limits<double>::infinity();
  error_.clear();
}

bool Simulator::setTrajectory(const Trajectory& trajectory, std::string* why) {
  return follower_.setTrajectory(trajectory, time(), why);
}

bool Simulator::step() {
  if (!error_.empty()) return false;
  const QuadrotorState& s = quadrotor_.state();
  const double t = time();
  last_reference_ = follower_.reference(t, dt_s_, s.position_W, s.velocity_W);
  ControlReference reference;
  reference.flat = last_reference_;
  reference.hover_yaw_rate_radps = operator_yaw_rate_radps_;
  reference.dt_s = dt_s_;
  last_control_ = controller_.compute(s, reference);
  if (last_control_.saturated) ++saturated_steps_;
  if (!last_control_.rotor_speeds_radps.allFinite()) {
    error_ = "controller produced a non-finite rotor command at t = " + std::to_string(t);
    return false;
  }
  const QuadrotorState before = quadrotor_.state();
  quadrotor_.step(dt_s_, last_control_.rotor_speeds_radps);
  if (!quadrotor_.state().isFinite()) {
    quadrotor_.setState(before);  // keep the last finite state for reporting
    error_ = "vehicle state became non-finite at t = " + std::to_string(t);
    return false;
  }
  ++steps_;
  acceleration_W_ =
      quadrotor_.derivative(quadrotor_.state(), last_control_.rotor_speeds_radps).acceleration_W;
  checkCollisions();
  return true;
}

bool Simulator::advance(double dt_s) {
  if (!(dt_s >= 0.0) || !std::isfinite(dt_s)) return false;
  const auto n = static_cast<std::uint64_t>(std::llround(dt_s / dt_s_));
  for (std::uint64_t i = 0; i < n; ++i) {
    if (!step()) return false;
  }
  return error_.empty();
}

void Simulator::checkCollisions() {
  const Eigen::Vector3d& p = quadrotor_.state().position_W;
  const int tree = collision_.firstContact(p);
  if (tree >= 0 && tree != contact_tree_) {
    events_.push_back(CollisionEvent{time(), p, tree});
    ++collision_count_;
  }
  contact_tree_ = tree;
  const bool ground = config_.check_ground_contact && collision_.touchesGround(p);
  if (ground && !ground_contact_) {
    events_.push_back(CollisionEvent{time(), p, -1});
    ++collision_count_;
  }
  ground_contact_ = ground;
  if (track_min_clearance_) {
    min_clearance_m_ = std::min(min_clearance_m_, collision_.clearance(p));
  }
}

double Simulator::clearance() const { return collision_.clearance(quadrotor_.state().position_W); }

SimulatorState Simulator::state() const {
  const QuadrotorState& s = quadrotor_.state();
  SimulatorState out;
  out.time_s = time();
  out.position_W = s.position_W;
  out.velocity_W = s.velocity_W;
  out.acceleration_W = acceleration_W_;
  out.attitude_WB = s.attitude_WB;
  out.body_rates_B = s.body_rates_B;
  out.rotor_speeds_radps = s.rotor_speeds_radps;
  return out;
}

void Simulator::captureDepth(DepthFrame* frame) {
  const QuadrotorState& s = quadrotor_.state();
  sensor_.capture(world_, s.position_W, s.attitude_WB, time(), frame);
}

std::vector<CollisionEvent> Simulator::takeCollisionEvents() {
  std::vector<CollisionEvent> out;
  out.swap(events_);
  return out;
}

}  // namespace trustfly::simulator
