// The sim's flight checkpoint (docs/reliability.md "Faults"): an append-only journal of every
// input that reached the simulator from outside - the trajectories it handed to the follower,
// the planner cycles it recorded and the status and diagnostics each cycle tick was labelled
// with - committed once per cycle tick. The simulator core and the metrics recorder are deterministic, so replaying the
// journal from tick 0 rebuilds the exact vehicle, follower, depth-noise and recorder state of the
// last committed tick (bit for bit, no state of the core has to be serialised), and a sim killed
// mid-flight continues where it was with metrics.json covering the whole flight.
//
// File format (text, one record per line, doubles as C99 hex floats so they round-trip exactly):
//   trustfly-sim-checkpoint 2 <forest> <seed> <method> <pilot> <lockstep|realtime>
//   T <tick> <a|b> <planned_from> <start_s> <pieces> {<duration_s> <27 coefficients>}...
//        trajectory applied at <tick>: a = before the state (realtime), b = after the status
//   P <tick> <total_ms> <result>          planner cycle recorded at <tick>
//   R <tick> 0 <diagnostics> | R <tick> 1 <trust> <input_count> <vx> <wz> <vz> <lambda_t>
//        <lambda_o> <ms> <diagnostics>
//        the status the cycle tick <tick> was recorded with (0: none yet) and its diagnostics
//        (mission::CycleDiagnostics but the clearance, which the replay measures itself):
//        <safety> <visibility> <performance> <capability> <planned 0|1> <lambda_t> <lambda_o>
//        <safety_distance_m> <trust_spread> <selected 0|1> <trust_decided 0|1>
//        <optimizer_samples> <obstacle_active_samples> <intent_distance_m>   (nan: not available)
//   C <tick>                              every record above it is complete up to <tick>
// The records of one cycle tick reach the file in one write(2) with its C line; a torn tail
// (kill -9 inside a write) is cut at the last C line on load. No DDS here.
#pragma once

#include "trustfly/common/trajectory.hpp"
#include "trustfly/mission/metrics.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace trustfly::sim {

// What a PlannerStatus contributes to the recorder (recordCycle).
struct CycleStatus {
  double trust_used{0.0};
  std::uint64_t input_count{0};
  Eigen::Vector3d command{Eigen::Vector3d::Zero()};  // v_x [m/s], omega [rad/s], v_z [m/s]
  double lambda_t{0.0};
  double lambda_o{0.0};
  double total_ms{0.0};
  bool operator==(const CycleStatus& o) const;
};

// Identity of a flight: a checkpoint resumes only the flight that wrote it.
struct CheckpointHeader {
  std::string forest;
  std::uint64_t seed{0};
  std::string method;
  int pilot{0};
  bool lockstep{true};
  bool operator==(const CheckpointHeader& o) const;
  std::string describe() const;
};

struct JournalEvent {
  enum class Kind : char {
    kTrajectoryBeforeState = 'a',  // realtime: applied at the start of the tick
    kTrajectoryAfterStatus = 'b',  // lockstep: applied after PlannerStatus(tick)
    kPlannerCycle = 'P',
    kRecord = 'R',
  };
  Kind kind{Kind::kRecord};
  std::uint64_t tick{0};
  // Trajectories.
  std::uint64_t planned_from{0};
  Trajectory trajectory;
  // Planner cycles.
  double total_ms{0.0};
  int result{0};
  // Records.
  bool has_status{false};
  CycleStatus status;
  mission::CycleDiagnostics diagnostics;  // clearance_m is not journaled (NaN when read)
  bool operator==(const JournalEvent& o) const;
};

struct Checkpoint {
  CheckpointHeader header;
  std::vector<JournalEvent> events;        // committed events, in the order they happened
  std::optional<std::uint64_t> committed;  // last committed tick (none: nothing to replay)
  std::uint64_t valid_bytes{0};            // file length up to the last C line
};

// Reads a checkpoint. nullopt with *why set when the file is missing, unreadable or has no valid
// header; records after the last C line (a torn tail) are ignored, a malformed record before it
// is an error.
std::optional<Checkpoint> loadCheckpoint(const std::string& path, std::string* why);

// Appends to a checkpoint file. Never throws after open(); a failed write is reported once on
// stderr and counted (the flight goes on without a checkpoint rather than crash).
class CheckpointWriter {
 public:
  CheckpointWriter() = default;
  ~CheckpointWriter();
  CheckpointWriter(const CheckpointWriter&) = delete;
  CheckpointWriter& operator=(const CheckpointWriter&) = delete;

  // Starts a new file (truncating) with the header, or, with `resume`, continues `resume`'s file
  // cut at its last commit. False with *why on failure.
  bool open(const std::string& path, const CheckpointHeader& header, const Checkpoint* resume,
            std::string* why);
  bool isOpen() const { return fd_ >= 0; }

  void add(const JournalEvent& e);
  // Writes the buffered records and "C tick" in one write(2).
  void commit(std::uint64_t tick);
  std::uint64_t commits() const { return commits_; }
  std::uint64_t writeFailures() const { return write_failures_; }

 private:
  int fd_{-1};
  std::string buffer_;
  std::uint64_t commits_{0};
  std::uint64_t write_failures_{0};
};

// One record as text (without the newline); exposed for the tests.
std::string formatEvent(const JournalEvent& e);
std::string formatHeader(const CheckpointHeader& h);

}  // namespace trustfly::sim
