#include "operator_node.hpp"

#include "trustfly/dds/convert.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <utility>
#include <vector>

namespace trustfly::op {

namespace {

bool finitePositive(double v) { return std::isfinite(v) && v > 0.0; }

const char* kindName(PilotKind kind) {
  switch (kind) {
    case PilotKind::kSynthetic:
      return "synthetic";
    case PilotKind::kKeyboard:
      return "keyboard";
    case PilotKind::kRos2:
      return "ros2";
    case PilotKind::kJoystick:
      return "joystick";
  }
  return "?";
}

// OperatorInput.source. The message has no joystick constant (its readers refuse unknown
// sources), so the joystick goes out as the keyboard: the other human device at this machine.
std::uint8_t wireSource(InputSource source) {
  namespace C = trustfly_msgs::msg::OperatorInput_Constants;
  switch (source) {
    case InputSource::kSynthetic:
      return C::SOURCE_SYNTHETIC;
    case InputSource::kKeyboard:
    case InputSource::kJoystick:
      return C::SOURCE_KEYBOARD;
    case InputSource::kRos2CmdVel:
      return C::SOURCE_ROS2;
  }
  return C::SOURCE_SYNTHETIC;
}

}  // namespace

bool worldFromMsg(const trustfly_msgs::msg::ForestWorld& in, ForestWorld* out, std::string* why) {
  ForestWorld w;
  w.seed = in.seed();
  w.length_m = in.length_m();
  w.width_m = in.width_m();
  w.height_m = in.height_m();
  w.min_altitude_m = in.min_altitude_m();
  w.max_altitude_m = in.max_altitude_m();
  if (!finitePositive(w.length_m) || !finitePositive(w.width_m) || !finitePositive(w.height_m)) {
    if (why) *why = "forest world extent is non-finite or not positive";
    return false;
  }
  if (!std::isfinite(w.min_altitude_m) || !std::isfinite(w.max_altitude_m) ||
      w.min_altitude_m > w.max_altitude_m) {
    if (why) *why = "forest world altitude bounds are non-finite or inverted";
    return false;
  }
  w.trees.reserve(in.trees().size());
  for (const auto& t : in.trees()) {
    Tree tree;
    tree.x_m = t.x_m();
    tree.y_m = t.y_m();
    tree.radius_m = t.radius_m();
    tree.height_m = t.height_m();
    if (!std::isfinite(tree.x_m) || !std::isfinite(tree.y_m) || !finitePositive(tree.radius_m) ||
        !std::isfinite(tree.height_m) || tree.height_m < 0.0) {
      if (why) *why = "forest world has a tree with a non-finite or non-positive field";
      return false;
    }
    w.trees.push_back(tree);
  }
  *out = std::move(w);
  return true;
}

void worldToMsg(const ForestWorld& in, const std::string& density,
                trustfly_msgs::msg::ForestWorld* out) {
  out->seed(in.seed);
  out->density(density);
  out->length_m(in.length_m);
  out->width_m(in.width_m);
  out->height_m(in.height_m);
  out->min_altitude_m(in.min_altitude_m);
  out->max_altitude_m(in.max_altitude_m);
  out->trees().clear();
  for (const Tree& t : in.trees) {
    trustfly_msgs::msg::Tree m;
    m.x_m(t.x_m);
    m.y_m(t.y_m);
    m.radius_m(t.radius_m);
    m.height_m(t.height_m);
    out->trees().push_back(m);
  }
}

OperatorNode::OperatorNode(dds::Participant& participant, const OperatorNodeOptions& options,
                           const mission::MissionConfigs& mission, const OperatorConfig& config)
    : options_(options),
      mission_(mission),
      config_(config),
      cycle_every_(static_cast<std::uint64_t>(std::max(1, mission.loop.cycle_every_states))),
      cmd_vel_(config.human),
      t0_(std::chrono::steady_clock::now()),
      teleop_(config.keyboard),
      key_counter_(config.human.dead_band) {
  if (options_.kind == PilotKind::kSynthetic &&
      (options_.synthetic_pilot < 1 ||
       options_.synthetic_pilot > static_cast<int>(mission_.pilots.size()))) {
    throw std::invalid_argument("--pilot synthetic:" + std::to_string(options_.synthetic_pilot) +
                                ": pilot number is not in 1.." +
                                std::to_string(mission_.pilots.size()));
  }
  if (!options_.trace_path.empty()) {
    trace_ = std::fopen(options_.trace_path.c_str(), "w");
    if (trace_ == nullptr) {
      throw std::runtime_error("cannot write trace file " + options_.trace_path);
    }
    std::fprintf(trace_,
                 "t_s,sequence,forward_mps,yaw_rate_radps,vertical_mps,input_count,pilot_trust,"
                 "reason\n");
  }
  writer_ = std::make_unique<dds::Writer<trustfly_msgs::msg::OperatorInputPubSubType>>(
      participant, dds::topics::kOperatorInput);
  if (options_.kind == PilotKind::kSynthetic) {
    world_reader_ = std::make_unique<dds::Reader<trustfly_msgs::msg::ForestWorldPubSubType>>(
        participant, dds::topics::kWorld);
  }
  if (options_.kind == PilotKind::kRos2) {
    cmd_vel_reader_ = std::make_unique<dds::Reader<geometry_msgs::msg::TwistPubSubType>>(
        participant, dds::topics::kCmdVel, [this](const geometry_msgs::msg::Twist& m) {
          Event e;
          e.kind = Event::Kind::kTwist;
          e.twist = {m.linear().x(),  m.linear().y(),  m.linear().z(),
                     m.angular().x(), m.angular().y(), m.angular().z()};
          e.wall_s = wallNow_s();
          push(std::move(e));
        });
  }
  state_reader_ = std::make_unique<dds::Reader<trustfly_msgs::msg::VehicleStatePubSubType>>(
      participant, dds::topics::kVehicleState, [this](const trustfly_msgs::msg::VehicleState& m) {
        Event e;
        e.kind = Event::Kind::kState;
        e.state = m;
        e.wall_s = wallNow_s();
        push(std::move(e));
      });
}

OperatorNode::~OperatorNode() {
  stop();
  // Readers first: no callback may run into a half-destroyed node.
  cmd_vel_reader_.reset();
  state_reader_.reset();
  world_reader_.reset();
  writer_.reset();
  if (trace_ != nullptr) {
    std::fclose(trace_);
  }
}

void OperatorNode::start() {
  if (!thread_.joinable()) {
    thread_ = std::thread([this] { run(); });
  }
}

void OperatorNode::stop() {
  stop_.store(true);
  queue_cv_.notify_all();
  if (thread_.joinable()) {
    thread_.join();
  }
  // The last command (the centred stick of a quit) reaches the planner before the process
  // ends: a reliable sample still in flight would be lost with the participant.
  if (writer_) writer_->waitForAcknowledgments(0.5);
}

std::string OperatorNode::failure() const {
  std::lock_guard<std::mutex> lock(failure_mutex_);
  return failure_;
}

double OperatorNode::wallNow_s() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
}

void OperatorNode::push(Event&& event) {
  {
    std::lock_guard<std::mutex> lock(queue_mutex_);
    if (queue_.size() >= kQueueCapacity) {
      queue_.pop_front();
      std::lock_guard<std::mutex> c(counters_mutex_);
      ++counters_.queue_overflow;
    }
    queue_.push_back(std::move(event));
  }
  queue_cv_.notify_one();
}

bool OperatorNode::buildPilot() {
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::duration<double>(options_.world_timeout_s);
  std::uint64_t seen = 0;
  while (!stop_.load()) {
    const std::uint64_t received = world_reader_->received();
    if (received > seen) {
      seen = received;
      const auto msg = world_reader_->latest();
      ForestWorld world;
      std::string why;
      if (msg && worldFromMsg(*msg, &world, &why)) {
        // The batch loop: SyntheticPilot(pilots[N-1], world, seed, configs.pilot).
        // The mission seed; the simulator generated this forest from it, so it is the default.
        const std::uint64_t seed = options_.seed ? *options_.seed : world.seed;
        pilot_ = std::make_unique<SyntheticPilot>(
            mission_.pilots[static_cast<std::size_t>(options_.synthetic_pilot - 1)], world, seed,
            mission_.pilot);
        world_samples_used_.store(seen);
        std::fprintf(stderr,
                     "trustfly-operator: forest world seed %llu (%s, %zu trees), pilot %d, "
                     "seed %llu\n",
                     static_cast<unsigned long long>(world.seed), msg->density().c_str(),
                     world.trees.size(), options_.synthetic_pilot,
                     static_cast<unsigned long long>(seed));
        return true;
      }
      std::lock_guard<std::mutex> c(counters_mutex_);
      ++counters_.worlds_malformed;
      std::fprintf(stderr, "trustfly-operator: dropped forest world: %s\n", why.c_str());
    }
    if (std::chrono::steady_clock::now() >= deadline) {
      std::lock_guard<std::mutex> lock(failure_mutex_);
      std::ostringstream s;
      s << "no valid ForestWorld on " << dds::topics::kWorld.ddsName() << " within "
        << options_.world_timeout_s << " s (is trustfly-sim running on this domain?)";
      failure_ = s.str();
      return false;
    }
    world_reader_->waitForData(seen, 0.1);
  }
  return false;
}

void OperatorNode::run() {
  try {
    if (options_.kind == PilotKind::kSynthetic && !buildPilot()) {
      if (!stop_.load()) {
        failed_.store(true);
      }
      return;
    }
    auto last_activity = std::chrono::steady_clock::now();
    bool wait_logged = false;
    std::vector<Event> batch;
    while (!stop_.load()) {
      batch.clear();
      {
        std::unique_lock<std::mutex> lock(queue_mutex_);
        queue_cv_.wait_for(lock, std::chrono::milliseconds(100),
                           [&] { return stop_.load() || !queue_.empty(); });
        while (!queue_.empty()) {
          batch.push_back(std::move(queue_.front()));
          queue_.pop_front();
        }
      }
      if (batch.empty()) {
        // Lockstep: the next cycle tick's state is overdue. Nothing to act on without it:
        // log and count once per silence, keep waiting (docs/loop.md).
        const double idle_s =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - last_activity)
                .count();
        if (options_.lockstep && last_cycle_ && !wait_logged && idle_s > options_.lockstep_wait_s) {
          wait_logged = true;
          std::fprintf(stderr, "trustfly-operator: VehicleState(%llu) not received within %.0f s\n",
                       static_cast<unsigned long long>(*last_cycle_ + cycle_every_),
                       options_.lockstep_wait_s);
          std::lock_guard<std::mutex> c(counters_mutex_);
          ++counters_.wait_timeouts;
        }
        continue;
      }
      last_activity = std::chrono::steady_clock::now();
      wait_logged = false;
      // Realtime: act on the newest cycle-tick state only (older ones in the backlog are
      // superseded). Lockstep: every cycle tick, in order.
      std::size_t newest_cycle = batch.size();
      for (std::size_t i = 0; i < batch.size(); ++i) {
        if (batch[i].kind == Event::Kind::kState &&
            batch[i].state.sequence_number() % cycle_every_ == 0) {
          newest_cycle = i;
        }
      }
      for (std::size_t i = 0; i < batch.size(); ++i) {
        Event& e = batch[i];
        if (e.kind == Event::Kind::kTwist) {
          cmd_vel_.receive(e.wall_s, e.twist);
          updateTwistCounters();
          continue;
        }
        handleState(e.state, options_.lockstep || i == newest_cycle);
      }
    }
  } catch (const std::exception& e) {
    std::lock_guard<std::mutex> lock(failure_mutex_);
    failure_ = e.what();
    failed_.store(true);
  }
}

void OperatorNode::handleState(const trustfly_msgs::msg::VehicleState& msg, bool act) {
  VehicleStateSample state;
  std::string why;
  if (!dds::fromMsg(msg, &state, &why)) {
    std::lock_guard<std::mutex> c(counters_mutex_);
    if (counters_.states_malformed++ < 5) {
      std::fprintf(stderr, "trustfly-operator: dropped VehicleState(%llu): %s\n",
                   static_cast<unsigned long long>(msg.sequence_number()), why.c_str());
    }
    return;
  }
  if (last_sequence_ && state.sequence <= *last_sequence_) {
    if (last_cycle_input_ && last_cycle_input_->sequence_number() == state.sequence &&
        msg == last_cycle_state_msg_) {
      // The cycle tick last acted on, again and unchanged (a restarted sim resending its
      // uncommitted tick, docs/loop.md "Restarts in lockstep"): the pilot must not see it twice
      // (its inputs, noise and reaction time would run one cycle ahead). OperatorInput(n) is
      // re-sent as it was, for a planner that may be waiting for it.
      const bool ok = writer_->write(*last_cycle_input_);
      std::lock_guard<std::mutex> c(counters_mutex_);
      if (counters_.states_repeated++ < 5) {
        std::fprintf(stderr, "trustfly-operator: VehicleState(%llu) repeated (a restarted sim): "
                             "OperatorInput re-published, the pilot unchanged\n",
                     static_cast<unsigned long long>(state.sequence));
      }
      ++(ok ? counters_.republished : counters_.publish_failures);
      return;
    }
    std::lock_guard<std::mutex> c(counters_mutex_);
    ++counters_.states_stale;
    return;
  }
  last_sequence_ = state.sequence;
  {
    std::lock_guard<std::mutex> c(counters_mutex_);
    ++counters_.states;
  }
  {
    std::lock_guard<std::mutex> k(key_mutex_);
    last_state_ = state;
  }
  if (state.sequence % cycle_every_ != 0) {
    return;
  }
  {
    std::lock_guard<std::mutex> c(counters_mutex_);
    if (last_cycle_ && state.sequence > *last_cycle_ + cycle_every_) {
      counters_.missed_ticks += (state.sequence - *last_cycle_) / cycle_every_ - 1;
    }
    if (!act) {
      ++counters_.backlog_skipped;
    }
  }
  last_cycle_ = state.sequence;
  if (act) {
    last_cycle_input_.reset();
    cycle(state);
    if (last_cycle_input_) last_cycle_state_msg_ = msg;
  }
}

void OperatorNode::cycle(const VehicleStateSample& state) {
  {
    std::lock_guard<std::mutex> c(counters_mutex_);
    ++counters_.cycles;
  }
  switch (options_.kind) {
    case PilotKind::kSynthetic: {
      // Exactly the batch loop's observation (services/mission/core/src/mission.cpp).
      VehicleObservation obs;
      obs.stamp_s = state.time_s;
      obs.position_W = state.position_W;
      obs.velocity_W = state.velocity_W;
      obs.yaw_rad = state.yaw_rad;
      const StickCommand stick = pilot_->update(state.time_s, obs);
      last_cycle_input_ =
          publish(state, stick, pilot_->inputCount(), InputSource::kSynthetic, false);
      if (trace_ != nullptr) {
        std::fprintf(trace_, "%.3f,%llu,%.6f,%.6f,%.6f,%llu,%.6f,%s\n", state.time_s,
                     static_cast<unsigned long long>(state.sequence), stick.forward_mps,
                     stick.yaw_rate_radps, stick.vertical_mps,
                     static_cast<unsigned long long>(pilot_->inputCount()), pilot_->trust(),
                     toString(pilot_->lastReason()));
      }
      std::lock_guard<std::mutex> c(counters_mutex_);
      counters_.pilot_dropped = pilot_->droppedObservations();
      break;
    }
    case PilotKind::kKeyboard: {
      std::lock_guard<std::mutex> k(key_mutex_);
      last_cycle_input_ =
          publish(state, teleop_.command(), key_counter_.count(), InputSource::kKeyboard, false);
      break;
    }
    case PilotKind::kRos2: {
      const double now_s = wallNow_s();
      const StickCommand command = cmd_vel_.command(now_s);
      const bool silent = cmd_vel_.channel().isSilent(now_s);
      last_cycle_input_ = publish(state, command, cmd_vel_.channel().inputCount(),
                                  InputSource::kRos2CmdVel, silent);
      updateTwistCounters();
      break;
    }
    case PilotKind::kJoystick: {
      std::lock_guard<std::mutex> k(key_mutex_);
      last_cycle_input_ =
          publish(state, joystick_.command, joystick_.input_count, InputSource::kJoystick,
                  !joystick_.connected || !joystick_.deadman_held);
      break;
    }
  }
}

void OperatorNode::updateTwistCounters() {
  const HumanInputChannel& ch = cmd_vel_.channel();
  std::lock_guard<std::mutex> c(counters_mutex_);
  counters_.twists = ch.receivedCount();
  counters_.twists_rejected = ch.rejectedCount();
  counters_.twists_clamped = ch.clampedCount();
  counters_.silence_timeouts = ch.timeoutCount();
}

trustfly_msgs::msg::OperatorInput OperatorNode::publish(const VehicleStateSample& state,
                                                       const StickCommand& command,
                                                       std::uint64_t input_count,
                                                       InputSource source, bool stick_centred) {
  trustfly_msgs::msg::OperatorInput msg;
  msg.stamp(dds::timeToMsg(state.time_s));
  msg.sequence_number(state.sequence);
  msg.source(wireSource(source));
  // Every source sanitises before this point; a non-finite command would be a core bug, and
  // even then the wire only ever carries the centred stick.
  const StickCommand safe = command.isFinite() ? command : centredStick();
  msg.forward_velocity_mps(safe.forward_mps);
  msg.yaw_rate_radps(safe.yaw_rate_radps);
  msg.vertical_velocity_mps(safe.vertical_mps);
  msg.input_count(static_cast<std::uint32_t>(input_count));
  msg.stick_centred(stick_centred);
  const bool ok = writer_->write(msg);
  std::lock_guard<std::mutex> c(counters_mutex_);
  if (ok) {
    ++counters_.published;
  } else {
    ++counters_.publish_failures;
  }
  counters_.inputs = input_count;
  return msg;
}

void OperatorNode::onKey(Key key) {
  if (key == Key::kNone) {
    return;
  }
  std::lock_guard<std::mutex> k(key_mutex_);
  {
    std::lock_guard<std::mutex> c(counters_mutex_);
    ++counters_.keys;
  }
  const bool changed = teleop_.apply(key);
  if (changed) {
    key_counter_.observe(teleop_.command());
    std::fprintf(stderr, "\r%s  inputs=%llu   ", formatCommand(teleop_.command()).c_str(),
                 static_cast<unsigned long long>(key_counter_.count()));
    if (last_state_) {
      // Published at once, with the newest state's sequence and stamp.
      publish(*last_state_, teleop_.command(), key_counter_.count(), InputSource::kKeyboard,
              false);
    }
  }
  if (teleop_.quitRequested()) {
    quit_.store(true);
  }
}

void OperatorNode::onJoystick(const JoystickStatus& status) {
  std::lock_guard<std::mutex> k(key_mutex_);
  const bool centring = joystick_.command != centredStick() && status.command == centredStick();
  joystick_ = status;
  {
    std::lock_guard<std::mutex> c(counters_mutex_);
    counters_.joystick_connects = status.connects;
    counters_.joystick_disconnects = status.disconnects;
    counters_.deadman_releases = status.deadman_releases;
    counters_.joystick_clamped = status.clamped;
    counters_.joystick_connected = status.connected;
  }
  if (centring && last_state_) {
    // Letting go must stop the vehicle now, not at the next cycle tick: published at once, with
    // the newest state's sequence and stamp (as a keyboard change).
    publish(*last_state_, joystick_.command, joystick_.input_count, InputSource::kJoystick, true);
  }
}

OperatorCounters OperatorNode::counters() const {
  std::lock_guard<std::mutex> c(counters_mutex_);
  OperatorCounters out = counters_;
  if (world_reader_ && world_samples_used_.load() > 0) {
    out.worlds_ignored = world_reader_->received() - world_samples_used_.load();
  }
  return out;
}

std::string OperatorNode::summary() const {
  const OperatorCounters c = counters();
  std::ostringstream s;
  s << "trustfly-operator: summary pilot=" << kindName(options_.kind);
  if (options_.kind == PilotKind::kSynthetic) {
    s << ':' << options_.synthetic_pilot;
  }
  s << " states=" << c.states << " malformed=" << c.states_malformed
    << " stale=" << c.states_stale << " repeated=" << c.states_repeated
    << " republished=" << c.republished << " cycles=" << c.cycles << " published=" << c.published
    << " publish_failures=" << c.publish_failures << " backlog_skipped=" << c.backlog_skipped
    << " missed_ticks=" << c.missed_ticks << " wait_timeouts=" << c.wait_timeouts
    << " queue_overflow=" << c.queue_overflow << " inputs=" << c.inputs;
  switch (options_.kind) {
    case PilotKind::kSynthetic:
      s << " worlds_malformed=" << c.worlds_malformed << " worlds_ignored=" << c.worlds_ignored
        << " pilot_dropped=" << c.pilot_dropped;
      break;
    case PilotKind::kKeyboard:
      s << " keys=" << c.keys;
      break;
    case PilotKind::kRos2:
      s << " twists=" << c.twists << " rejected=" << c.twists_rejected
        << " clamped=" << c.twists_clamped << " silence_timeouts=" << c.silence_timeouts;
      break;
    case PilotKind::kJoystick:
      s << " connected=" << (c.joystick_connected ? 1 : 0) << " connects=" << c.joystick_connects
        << " disconnects=" << c.joystick_disconnects << " deadman_releases=" << c.deadman_releases
        << " clamped=" << c.joystick_clamped;
      break;
  }
  return s.str();
}

}  // namespace trustfly::op
