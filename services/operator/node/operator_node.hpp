// trustfly-operator node: the DDS wrapper of the operator core (docs/loop.md, step 4). At every
// cycle-tick VehicleState(n) (n % cycle_every_states == 0) it asks its source for the stick
// command and publishes OperatorInput(n) (sequence_number = n, stamp = state stamp).
//   synthetic: SyntheticPilot(pilots[N-1], world, seed, configs.pilot), exactly as the batch loop
//              (services/mission/core/src/mission.cpp); the world comes from the latched
//              ForestWorld. The pilot's own trust stays in this process (optional --trace CSV).
//   keyboard:  KeyboardTeleop fed by the owner (main's raw-terminal loop) through onKey().
//   ros2:      /cmd_vel (geometry_msgs/Twist) through CmdVelInput; silence judged on wall time.
//   joystick:  JoystickInput (SDL2 game controller) polled by the owner (main's loop), handed over
//              through onJoystick(); the node never touches SDL.
// DDS callbacks only push into the node's queue; the work runs on the node's own thread.
// Malformed or non-finite inputs are dropped and counted, never propagated.
// Restarts (docs/loop.md "Restarts in lockstep"): the VehicleState of the cycle tick last acted
// on, arriving again unchanged, is not shown to the pilot twice; OperatorInput(n) is re-sent.
#pragma once

#include "trustfly/dds/endpoint.hpp"
#include "trustfly/mission/mission.hpp"
#include "trustfly/operator/cmd_vel_input.hpp"
#include "trustfly/operator/input_counter.hpp"
#include "trustfly/operator/joystick_input.hpp"
#include "trustfly/operator/keyboard_teleop.hpp"
#include "trustfly/operator/operator_config.hpp"
#include "trustfly/operator/synthetic_pilot.hpp"

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <cstdio>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

namespace trustfly::op {

enum class PilotKind { kSynthetic, kKeyboard, kRos2, kJoystick };

struct OperatorNodeOptions {
  PilotKind kind{PilotKind::kSynthetic};
  int synthetic_pilot{1};        // 1-based index into MissionConfigs::pilots
  std::optional<std::uint64_t> seed;  // mission seed for the synthetic pilot; unset: world's seed
  bool lockstep{false};          // act on every cycle tick in order (no backlog skipping)
  double world_timeout_s{30.0};  // synthetic: wait this long for the latched ForestWorld
  double lockstep_wait_s{10.0};  // lockstep: log + count when VehicleState(n) is this late
  std::string trace_path;        // synthetic: per-cycle CSV of the pilot (own trust etc.)
};

// Counters printed on exit (summary()) and read by tests.
struct OperatorCounters {
  std::uint64_t states{0};           // VehicleState samples handed to the node thread
  std::uint64_t states_malformed{0};  // non-finite / non-unit quaternion: dropped
  std::uint64_t states_stale{0};     // sequence not after the last one processed: dropped
  std::uint64_t states_repeated{0};  // the last cycle tick again, unchanged (restarted sim)
  std::uint64_t republished{0};      // OperatorInput(n) re-sent for such a repeat
  std::uint64_t backlog_skipped{0};  // realtime: older cycle ticks superseded by a newer one
  std::uint64_t missed_ticks{0};     // cycle ticks whose VehicleState never arrived (gaps)
  std::uint64_t wait_timeouts{0};    // lockstep: VehicleState(n) later than lockstep_wait_s
  std::uint64_t queue_overflow{0};   // events dropped because the queue was full
  std::uint64_t cycles{0};           // cycle ticks acted on
  std::uint64_t published{0};        // OperatorInput samples written
  std::uint64_t publish_failures{0};
  std::uint64_t worlds_malformed{0};  // ForestWorld rejected (non-finite / non-positive)
  std::uint64_t worlds_ignored{0};    // a further ForestWorld after the pilot was built
  std::uint64_t pilot_dropped{0};     // observations the synthetic pilot rejected
  std::uint64_t twists{0}, twists_rejected{0}, twists_clamped{0}, silence_timeouts{0};
  std::uint64_t keys{0};
  // Joystick: the source's own counters (JoystickStatus) at its last poll.
  std::uint64_t joystick_connects{0}, joystick_disconnects{0}, deadman_releases{0};
  std::uint64_t joystick_clamped{0};
  bool joystick_connected{false};
  std::uint64_t inputs{0};  // input_count of the last published sample
};

// trustfly_msgs/ForestWorld -> trustfly::ForestWorld (every field the message carries; the
// start/goal zones are generator settings and keep their defaults). False with *why when a
// field is non-finite or out of range.
bool worldFromMsg(const trustfly_msgs::msg::ForestWorld& in, ForestWorld* out, std::string* why);
void worldToMsg(const ForestWorld& in, const std::string& density,
                trustfly_msgs::msg::ForestWorld* out);

class OperatorNode {
 public:
  // Creates the readers and the writer (throws DdsError / ConfigError / std::invalid_argument at
  // start-up). The node thread starts in start().
  OperatorNode(dds::Participant& participant, const OperatorNodeOptions& options,
               const mission::MissionConfigs& mission, const OperatorConfig& config);
  ~OperatorNode();
  OperatorNode(const OperatorNode&) = delete;
  OperatorNode& operator=(const OperatorNode&) = delete;

  void start();
  void stop();
  // False once the node thread ended on a runtime failure (failure() says why).
  bool failed() const { return failed_.load(); }
  std::string failure() const;

  // Keyboard mode: one decoded key from the terminal (any thread). Publishes at once when the
  // held command changed and a VehicleState was already seen.
  void onKey(Key key);
  bool quitRequested() const { return quit_.load(); }

  // Joystick mode: the source's state after one of its polls (any thread, one at a time). It is
  // published at every cycle tick (stick_centred = no controller or deadman not held), and at
  // once when the command falls to the centred stick (deadman released, controller unplugged,
  // sticks back inside the dead zone) and a VehicleState was already seen.
  void onJoystick(const JoystickStatus& status);

  OperatorCounters counters() const;
  std::string summary() const;

 private:
  struct Event {
    enum class Kind { kState, kTwist } kind{Kind::kState};
    trustfly_msgs::msg::VehicleState state;
    TwistCommand twist;
    double wall_s{0.0};  // steady clock when the callback handed it over
  };

  void push(Event&& event);
  void run();
  bool buildPilot();
  // act: false for a realtime backlog cycle tick superseded by a newer one.
  void handleState(const trustfly_msgs::msg::VehicleState& msg, bool act);
  void updateTwistCounters();
  void cycle(const VehicleStateSample& state);
  // Writes OperatorInput(state.sequence) and returns it.
  trustfly_msgs::msg::OperatorInput publish(const VehicleStateSample& state,
                                            const StickCommand& command, std::uint64_t input_count,
                                            InputSource source, bool stick_centred);
  double wallNow_s() const;

  OperatorNodeOptions options_;
  mission::MissionConfigs mission_;
  OperatorConfig config_;
  std::uint64_t cycle_every_{5};

  // Node-thread state.
  std::unique_ptr<SyntheticPilot> pilot_;
  CmdVelInput cmd_vel_;
  std::optional<std::uint64_t> last_sequence_;
  std::optional<std::uint64_t> last_cycle_;
  // The last cycle tick acted on: its state and the OperatorInput published for it (re-sent when
  // that state arrives again from a restarted sim).
  trustfly_msgs::msg::VehicleState last_cycle_state_msg_;
  std::optional<trustfly_msgs::msg::OperatorInput> last_cycle_input_;
  std::FILE* trace_{nullptr};
  std::atomic<std::uint64_t> world_samples_used_{0};
  std::chrono::steady_clock::time_point t0_;

  // Keyboard and joystick state (main thread + node thread).
  mutable std::mutex key_mutex_;
  KeyboardTeleop teleop_;
  InputCounter key_counter_;
  JoystickStatus joystick_;
  std::optional<VehicleStateSample> last_state_;  // for key-change publishes
  std::atomic<bool> quit_{false};

  // Queue between DDS callbacks and the node thread.
  static constexpr std::size_t kQueueCapacity = 4096;
  mutable std::mutex queue_mutex_;
  std::condition_variable queue_cv_;
  std::deque<Event> queue_;

  mutable std::mutex counters_mutex_;
  OperatorCounters counters_;
  mutable std::mutex failure_mutex_;
  std::string failure_;
  std::atomic<bool> stop_{false};
  std::atomic<bool> failed_{false};
  std::thread thread_;

  // DDS endpoints last: destroyed first, so no callback outlives the state above.
  std::unique_ptr<dds::Writer<trustfly_msgs::msg::OperatorInputPubSubType>> writer_;
  std::unique_ptr<dds::Reader<trustfly_msgs::msg::ForestWorldPubSubType>> world_reader_;
  std::unique_ptr<dds::Reader<trustfly_msgs::msg::VehicleStatePubSubType>> state_reader_;
  std::unique_ptr<dds::Reader<geometry_msgs::msg::TwistPubSubType>> cmd_vel_reader_;
};

}  // namespace trustfly::op
