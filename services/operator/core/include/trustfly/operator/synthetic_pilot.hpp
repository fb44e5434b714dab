// Synthetic FPV pilot (SPEC 4): a model of a novice who flies the quadrotor through the forest
// with a first-person view and a stick. It knows only what such a pilot knows: the vehicle's
// motion and the trees inside the forward camera's view (90 deg, ~10 m), with perception noise,
// seen after its reaction delay. It never reads the planner's state, the ESDF, the system's trust
// estimate or which method is in use.
//
// Behaviour (why it looks like a novice): it sets a stick command (full forward + some yaw) and
// holds it while satisfied. It re-deflects (one *input*) only when
//   - the heading is about to depart from its intent beyond a tolerance (including overshooting
//     the intent while a turn is held, released with a misjudged lead),
//   - it perceives collision risk (trunk clearance or time to contact below tolerance),
//     and again when the risk has cleared (speed back up),
//   - progress along x stalls over a window (from the second window in a row, the heading it
//     has been pushing along counts as blocked for a while and it looks for another way),
//   - the altitude drifts from where it wants to fly.
// After an input it waits to see the effect (reaction time + a settling pause) before the next.
// Its own trust follows the MPD model (eqs. 16-19, trustfly::trust) fed with S and F computed on
// the trees it perceives; its tolerances tighten as that trust falls (PilotConfig::trust_coupling
// sets how strongly).
//
// Two archetypes (PilotConfig::style) share all of the above and differ in their intent:
//   - kGapChoosing: its intent is the best gap between visible trees towards the far end
//     (x = world.length_m), re-chosen as it flies; at a collision risk it slows down and aims
//     for the best gap at once. It plans its own way through the forest.
//   - kAssistive: its intent is the goal direction (as with no trees: the centre pull and the
//     edge margin). At a collision risk it slows down and keeps that heading; only when contact
//     looks imminent (a trunk in front closer than half its clearance tolerance) it steers away
//     from that trunk, and once the risk has cleared it returns to cruise and to the goal
//     direction. It leaves the avoiding to the assistance. A stall still makes it turn towards a
//     freer heading (for one stall window), as any pilot would.
//
// Deterministic: same profile, seed, config and observation sequence -> same commands (own
// PRNG, no clock). update() does not allocate after construction and never throws.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

#include "trustfly/common/distance_field.hpp"
#include "trustfly/common/forest.hpp"
#include "trustfly/operator/input_counter.hpp"
#include "trustfly/operator/pilot_profile.hpp"
#include "trustfly/common/prng.hpp"
#include "trustfly/operator/stick_command.hpp"
#include "trustfly/trust/trust_model.hpp"

namespace trustfly::op {

// What the pilot sees of the vehicle (from the FPV image and its motion), world frame.
struct VehicleObservation {
  double stamp_s{0.0};
  Eigen::Vector3d position_W{Eigen::Vector3d::Zero()};
  Eigen::Vector3d velocity_W{Eigen::Vector3d::Zero()};
  double yaw_rad{0.0};  // camera yaw (the camera looks along the body x axis)
};

// A tree as the pilot believes it is (position noisy, world frame).
struct PerceivedTree {
  int index{-1};  // index in ForestWorld::trees
  double x_m{0.0};
  double y_m{0.0};
  double radius_m{0.0};
  double range_m{0.0};      // from the vehicle to the trunk centre
  double bearing_rad{0.0};  // relative to the camera axis, positive left
};

// Signed distance to the nearest perceived trunk (infinite vertical cylinders), capped at
// max_distance_m. Defined everywhere: the pilot judges safety and visibility (eqs. 10-15) on
// this instead of the ESDF it does not have.
class PerceivedForestField : public DistanceField {
 public:
  explicit PerceivedForestField(const std::vector<PerceivedTree>* trees,
                                double max_distance_m = 10.0)
      : trees_(trees), max_distance_m_(max_distance_m) {}
  bool distance(const Eigen::Vector3d& p_W, double* distance_m) const override;
  bool distanceAndGradient(const Eigen::Vector3d& p_W, double* distance_m,
                           Eigen::Vector3d* gradient_W) const override;

 private:
  const std::vector<PerceivedTree>* trees_;
  double max_distance_m_;
};

// The pilot archetype (see the file comment).
enum class PilotStyle {
  kGapChoosing,  // "gap": picks its own gap between the trees
  kAssistive,    // "assistive": holds the goal direction, reacts only to danger
};
const char* toString(PilotStyle style);  // "gap" | "assistive"
// Inverse of toString(PilotStyle); throws std::invalid_argument naming `name` otherwise.
PilotStyle parsePilotStyle(const std::string& name);

// Settings shared by all pilots (what the profiles do not vary).
struct PilotConfig {
  PilotStyle style{PilotStyle::kGapChoosing};
  CommandLimits limits{0.0, 2.0, 0.75, 0.75};  // the stick range it uses (planner's |omega|)
  double camera_horizontal_fov_rad{1.5707963267948966};  // 90 deg (sim camera)
  double camera_range_m{10.0};
  bool occlusion{true};            // a trunk hidden behind a nearer one is not seen
  double memory_s{2.0};            // trunks that left the view are remembered this long ...
  double memory_range_m{4.0};      // ... while they are this close
  double path_step_m{0.2};         // resolution of the imagined path towards a gap
  double vehicle_radius_m{0.25};   // how wide it believes the vehicle is
  double heading_search_rad{1.4};  // gap candidates within +-80 deg of the goal direction
  int heading_candidates{41};
  double unseen_free_m{3.0};        // assumed free distance towards directions outside the view
  double goal_weight{0.35};         // score: free/range - goal_weight*|dev from goal|/(pi/2) ...
  double keep_weight{0.25};         // ... - keep_weight*|change of intent|/(pi/2)
  double switch_margin{0.12};       // a better gap must beat the current intent by this score
  double centre_pull_radpm{0.04};   // goal heading = -centre_pull * y (drift back to the middle)
  double edge_margin_m{1.5};        // stays this far inside y = +-width/2
  double settle_time_s{0.4};        // after an input, waits reaction + settle before the next
  // Stuck for a second stall window in a row: the heading it has been pushing along counts as
  // blocked (score -1, as a blocked path) within this half-width for this long, so it looks for
  // another way instead of insisting on a gap the vehicle will not take.
  double blocked_half_width_rad{0.35};
  double blocked_memory_s{10.0};
  double risk_release_factor{1.4};  // risk clears once clearance and TTC exceed tol * factor
  double vertical_gain_per_s{0.8};
  double delay_compensation{1.0};  // share of its own reaction delay it extrapolates over
  // The view's rotation rate it perceives, from the two seen frames this far apart [s]. It
  // extrapolates its delayed view with this rate when the vehicle turns faster than its stick
  // asks (the yaw follows the planned velocity, which bends around trunks).
  double yaw_rate_window_s{0.2};
  // While it holds a turn, an intent up to pi + turn_commit_rad round that way is reached by
  // turning on, not by reversing the stick (facing backwards, the shorter way flips with every
  // noisy look; a pilot that chose a direction keeps it).
  double turn_commit_rad{0.6};
  // Tolerance scaling with own trust: s = clamp((T / nominal_trust)^trust_coupling, min, max);
  // heading tolerance * s, clearance / s, time-to-contact / s, stall window * s, altitude
  // tolerance * s. trust_coupling in [0, 10]: 1 = proportional, 0 = a trust-blind pilot (s = 1),
  // > 1 = a pilot whose caution reacts more strongly to its trust.
  double trust_coupling{1.0};
  double nominal_trust{0.75};
  double min_tolerance_scale{0.5};
  double max_tolerance_scale{1.25};
  int delay_line_capacity{256};  // observations kept (>= reaction time * update rate)
  trust::TrustConfig trust;      // sampling, window, S/F parameters; human.* from the profile
};

enum class CorrectionReason {
  kNone,
  kStart,          // first deflection of the flight
  kHeading,        // heading departs from (or overshoots) the intent
  kCollisionRisk,  // clearance or time to contact below tolerance
  kRiskCleared,    // back to cruise speed
  kStall,          // no progress along x
  kAltitude,
};
const char* toString(CorrectionReason reason);

// The tolerance scale s of a pilot with own trust `trust` under `config` (see PilotConfig).
// trust_coupling == 1 is evaluated as T / nominal_trust exactly (no pow).
double trustToleranceScale(double trust, const PilotConfig& config);

class SyntheticPilot {
 public:
  // Throws ConfigError if the trust parameters are invalid or trust_coupling is outside [0, 10]
  // (start-up only).
  SyntheticPilot(const PilotProfile& profile, const ForestWorld& world, std::uint64_t seed,
                 const PilotConfig& config = PilotConfig{});

  // Called at a fixed rate (e.g. 20 Hz) with the vehicle's current state; acts on the
  // observation from reaction_time_s ago. Returns the stick command held after this call.
  // Non-finite observations are dropped and counted.
  StickCommand update(double t_s, const VehicleObservation& observation);

  // update() packaged as the sample the operator node publishes (source = synthetic; sequence
  // counts calls, input_count the pilot's inputs so far).
  OperatorInputSample step(double t_s, const VehicleObservation& observation);

  const StickCommand& command() const { return counter_.held(); }
  std::uint64_t inputCount() const { return counter_.count(); }
  const InputCounter& counter() const { return counter_; }
  double trust() const { return trust_state_.trust; }
  const trust::TrustState& trustState() const { return trust_state_; }
  double intentHeading() const { return intent_heading_rad_; }  // world yaw it wants [rad]
  bool hasIntent() const { return has_intent_; }
  CorrectionReason lastReason() const { return last_reason_; }
  double lastInputTime() const { return last_input_time_s_; }
  double toleranceScale() const;  // trustToleranceScale(trust(), config)
  PilotStyle style() const { return config_.style; }
  bool evading() const { return evading_; }  // assistive: steering away from a trunk
  const std::vector<PerceivedTree>& perceivedTrees() const { return perceived_; }
  std::uint64_t droppedObservations() const { return dropped_; }
  const PilotProfile& profile() const { return profile_; }

  // Free distance [m] along world heading `heading_rad` from `position_W` for a corridor of
  // half-width `half_width_m`, against the currently perceived trees and the forest edges.
  double freeDistance(const Eigen::Vector3d& position_W, double heading_rad,
                      double half_width_m) const;
  // Free length [m] of the path the pilot imagines when it steers from (position, yaw) towards
  // world heading `heading_rad`: a turn at its stick gain, then straight (it knows the vehicle
  // sweeps the headings in between).
  double pathFreeDistance(const Eigen::Vector3d& position_W, double yaw_rad, double heading_rad,
                          double speed_mps, double half_width_m) const;

 private:
  // Tolerances at the current own trust.
  struct Tolerances {
    double scale{1.0};
    double heading_rad{0.0};
    double clearance_m{0.0};
    double time_to_contact_s{0.0};
  };
  // Collision risk as it perceives it along the direction of motion.
  struct Risk {
    double motion_heading_rad{0.0};
    bool now{false};   // clearance or time to contact below tolerance
    bool gone{false};  // both above tolerance * risk_release_factor
    // A trunk in front (within half the camera's view of the direction of motion) closer than
    // half the clearance tolerance.
    bool imminent{false};
    int nearest_in_front{-1};  // index into perceived_ of the closest trunk in front
  };
  // What it wants on the stick after this look, and the state that goes with it (committed
  // together with the input, or when nothing needs to change).
  struct Decision {
    StickCommand desired;
    CorrectionReason reason{CorrectionReason::kNone};
    bool urgent{false};  // frightened: no settling pause after the last input
    bool risk_active{false};
    bool evading{false};
    int evading_tree{-1};  // ForestWorld index of the trunk it steers away from
  };

  // Newest observation at least `delay_s` old; nullptr if none is.
  const VehicleObservation* delayedObservation(double t_s, double delay_s) const;
  // Stores `observation` in the delay line; true (with *seen) when there is a new delayed
  // observation to act on.
  bool takeDelayedObservation(double t_s, const VehicleObservation& observation,
                              VehicleObservation* seen);
  // The seen state extrapolated over its reaction delay; *yaw_hat = its believed yaw then.
  VehicleObservation predictState(double t_s, const VehicleObservation& obs, double seen_yaw_rad,
                                  double* yaw_hat) const;
  Tolerances tolerances() const;
  Risk assessRisk(const VehicleObservation& predicted, double yaw_hat,
                  const Tolerances& tol) const;
  // Heading error towards the intent from `yaw_rad`, measured the way the held turn goes when
  // that is at most turn_commit_rad longer than the shorter way.
  double turnError(double yaw_rad) const;
  void perceive(const VehicleObservation& obs, double perceived_yaw_rad);
  void removeOccluded();
  void updateOwnTrust(const VehicleObservation& obs);
  // Goal direction from the centre pull (world yaw, |.| <= 0.5 rad).
  double goalHeading(const Eigen::Vector3d& position_W) const;
  // The heading it would choose with no trees: the goal direction, turned fully inwards
  // (0.5 rad) once outside the edge margin.
  double freeSpaceHeading(const Eigen::Vector3d& position_W) const;
  double scoreHeading(const VehicleObservation& obs, double perceived_yaw_rad, double heading_rad,
                      double needed_free_m) const;
  void chooseIntent(const VehicleObservation& obs, double perceived_yaw_rad, bool force);
  bool progressStalled(const VehicleObservation& obs, double tol_scale);

  Decision decideGapChoosing(const VehicleObservation& predicted, double yaw_hat,
                             const Tolerances& tol, const Risk& risk);
  Decision decideAssistive(const VehicleObservation& predicted, double yaw_hat,
                           const Tolerances& tol, const Risk& risk);
  // Shared pieces of the decisions.
  void startCommand(double e, const Tolerances& tol, Decision* d) const;
  void headingCorrection(double e, const Tolerances& tol, Decision* d) const;
  void stallCorrection(const VehicleObservation& predicted, double yaw_hat, Decision* d);
  void steerAwayFromTrunk(const VehicleObservation& predicted, double yaw_hat,
                          const Tolerances& tol, const Risk& risk, Decision* d);
  void holdAltitude(const VehicleObservation& predicted, const Tolerances& tol,
                    Decision* d) const;
  // Turns the decision into a counted input (after the pause since the last one).
  StickCommand act(double t_s, const Decision& d);
  double noisy(double value);

  PilotProfile profile_;
  ForestWorld world_;  // copied: the pilot owns what it was shown
  PilotConfig config_;
  std::uint64_t noise_seed_;
  Prng prng_;
  InputCounter counter_;
  trust::TrustState trust_state_;
  std::vector<VehicleObservation> delay_line_;  // ring buffer
  int delay_head_{0};
  int delay_count_{0};
  std::vector<PerceivedTree> perceived_;
  std::vector<PerceivedTree> remembered_;  // per tree: last perceived position
  std::vector<double> last_seen_s_;        // per tree: when it was last in view
  std::vector<char> hidden_;               // scratch for removeOccluded()
  double last_processed_stamp_s_{-1e300};
  double next_trust_sample_s_{-1e300};
  double intent_heading_rad_{0.0};
  bool has_intent_{false};
  bool risk_active_{false};
  bool evading_{false};                  // assistive: intent is away from a trunk ...
  int evading_tree_{-1};                 // ... this one (ForestWorld index)
  double detour_until_s_{-1e300};        // assistive: holds the stall intent until then
  bool started_{false};
  CorrectionReason last_reason_{CorrectionReason::kNone};
  double last_input_time_s_{-1e300};
  double progress_ref_x_m_{0.0};
  double progress_ref_time_s_{-1e300};
  int stalls_in_a_row_{0};               // consecutive stall windows without progress
  double blocked_heading_rad_{0.0};      // see PilotConfig::blocked_*
  double blocked_until_s_{-1e300};
  std::uint64_t dropped_{0};
  std::uint64_t sample_sequence_{0};
};

}  // namespace trustfly::op
