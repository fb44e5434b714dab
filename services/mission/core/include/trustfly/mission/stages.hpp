// The per-tick logic of the perception, trust and planner services, DDS-free, so the batch
// mission (one process) and the DDS nodes (one process each) run exactly the same code on the
// same values in the same order (docs/loop.md). The simulator (trustfly::simulator::Simulator)
// and the synthetic pilot (trustfly::op::SyntheticPilot) are used as they are.
#pragma once

#include "trustfly/common/esdf_view.hpp"
#include "trustfly/common/vehicle_state.hpp"
#include "trustfly/mission/metrics.hpp"
#include "trustfly/perception/local_mapper.hpp"
#include "trustfly/planner/planner.hpp"
#include "trustfly/trust/trust_model.hpp"

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace trustfly::mission {

// ---- perception -------------------------------------------------------------------------------
// Metadata of one published ESDF window (the LocalEsdf header fields).
struct EsdfMeta {
  double stamp_s{0.0};
  std::uint64_t sequence{0};  // state tick of the cloud it integrates
  Eigen::Vector3d origin_W{Eigen::Vector3d::Zero()};
  Eigen::Vector3i size{Eigen::Vector3i::Zero()};
  double resolution_m{0.1};
  bool unknown_as_occupied{false};
};

class PerceptionStage {
 public:
  explicit PerceptionStage(const perception::LocalMapper::Config& config);

  // Scrolls the window to the vehicle and integrates one cloud (world-frame xyz floats).
  // False (counted in the mapper's stats) for malformed or out-of-order clouds.
  bool integrate(double stamp_s, const Eigen::Vector3d& sensor_origin_W, const float* points_xyz,
                 std::size_t num_points, const Eigen::Vector3d& vehicle_W, std::string* error);
  // Computes the signed distances into out (capacity floats) and fills *meta.
  bool computeEsdf(double stamp_s, std::uint64_t sequence, float* out, std::size_t capacity,
                   EsdfMeta* meta);

  perception::LocalMapper& mapper() { return mapper_; }

 private:
  perception::LocalMapper mapper_;
};

// ---- trust --------------------------------------------------------------------------------------
// What a TrustState message carries: enough for any consumer to rebuild the exact filter state.
struct TrustSnapshot {
  double stamp_s{0.0};
  std::uint64_t sequence{0};
  int k{0};
  bool is_update{false};
  bool has_sample{false};  // a sample has been accepted (safety and visibility are its S, F)
  double trust{0.5};
  double safety{1.0};
  double visibility{1.0};
  double performance_safety{0.0};
  double performance_visibility{0.0};
  double performance{0.0};
  double capability{0.85};
  double alpha_star{0.0};
  std::uint32_t skipped_samples{0};
  int since_update_count{0};
  std::array<double, trust::kMaxWindowSamples> safety_since_update{};
  std::array<double, trust::kMaxWindowSamples> visibility_since_update{};
};

// The online MPD estimator of trustfly-trust: one sample per Delta t from the vehicle state and
// the latest ESDF. A missing or stale field skips the sample (counted); trust holds its value.
class TrustEstimator {
 public:
  explicit TrustEstimator(const trust::TrustConfig& config);
  const TrustSnapshot& sample(double t_s, std::uint64_t sequence, const VehicleStateSample& state,
                              const DistanceField* field);
  const TrustSnapshot& snapshot() const { return snapshot_; }
  const trust::TrustConfig& config() const { return config_; }

 private:
  trust::TrustConfig config_;
  trust::TrustState state_;
  TrustSnapshot snapshot_;
};

// Rebuilds the filter state a snapshot describes (trust::makeTrustState).
trust::TrustState trustStateFrom(const trust::TrustConfig& config, const TrustSnapshot& snapshot);

// ---- planner ------------------------------------------------------------------------------------
struct PlannerStageConfig {
  double replan_latency_s{0.03};  // plan from the current trajectory at now + latency
  double max_esdf_age_s{0.3};     // older ESDF: refuse to plan (the vehicle's fail-safe brakes)
};

// Forward trust prediction of a candidate (eq. 25) with the trust library, from the state the
// latest TrustState describes, with S and F evaluated on the candidate's samples. Supports the
// planner's tree form: one trust::predictTrustSegment() per tree edge from the parent node's
// prediction (kept per node for the cycle), bit-identical to predicting whole candidates.
// Not thread-safe (one planner per predictor).
class TrustModelPredictor final : public planner::TrustPredictor {
 public:
  TrustModelPredictor(const trust::TrustConfig& config) : config_(config) {}
  void reset(const trust::TrustState& start, const DistanceField* field) {
    start_ = start;
    field_ = field;
  }
  double predictAverageTrust(const planner::CandidateSamples& samples) const override;
  bool beginTree(int nodes) const override;
  double predictNode(int node, int parent,
                     const planner::CandidateSamples& node_samples) const override;

 private:
  trust::TrustConfig config_;
  trust::TrustState start_;
  const DistanceField* field_{nullptr};
  // Per tree node: the prediction of its root-to-node path (grows to the node budget once).
  mutable std::vector<trust::TrustPrediction> nodes_;
};

enum class CycleResult : std::uint8_t {
  kOk = 0,                 // optimised trajectory
  kFallbackPrimitive = 1,  // optimiser output rejected, primitive path
  kFallbackBrake = 2,      // braking trajectory
  kStaleEsdf = 3,          // nothing planned: no or stale ESDF
  kNoTrajectory = 4,       // planner kept the current trajectory
};

struct CycleOutput {
  CycleResult result{CycleResult::kStaleEsdf};
  bool has_trajectory{false};
  Trajectory trajectory;
  planner::PlannerStatus status;
  std::uint32_t stale_esdf_count{0};
};

// The diagnostics of one cycle (metrics.hpp) from the trust estimate the cycle sampled, the
// planner's output and the executed path's clearance. The distributed sim builds the same from
// the TrustState and PlannerStatus messages.
CycleDiagnostics cycleDiagnostics(const TrustSnapshot& trust, const CycleOutput& out,
                                  double clearance_m);

class PlannerStage {
 public:
  PlannerStage(const planner::PlannerConfig& planner, const PlannerStageConfig& stage,
               const trust::TrustConfig& trust);
  // One 20 Hz cycle at sim time t_s. `field` may be null; esdf_stamp_s is its sim time.
  const CycleOutput& cycle(double t_s, const VehicleStateSample& state, const DistanceField* field,
                           double esdf_stamp_s, const planner::UnicycleCommand& command,
                           const TrustSnapshot& trust);
  const Trajectory& current() const { return current_; }
  const planner::Planner& planner() const { return planner_; }

 private:
  planner::Planner planner_;
  PlannerStageConfig stage_;
  trust::TrustConfig trust_config_;
  TrustModelPredictor predictor_;
  Trajectory current_;
  CycleOutput out_;
  std::uint32_t stale_{0};
};

}  // namespace trustfly::mission
