// Trust-aware weight adjustment (paper sec. 5.3, eqs. 37-38):
//   lambda_t = lambda_t0 + Lambda_t / (1 + exp(-k1 (T - T_H)))   (efficiency grows with trust)
//   lambda_o = lambda_o0 + Lambda_o / (1 + exp( k2 (T - T_L)))   (safety grows as trust falls)
// with T_L = 0.6, T_H = 0.9 and Lambda_o > Lambda_t (safety first), enforced by the loader
// (Lambda_o = Lambda_t = 0, a planner without trust-dependent weights, is allowed too).
// The safety distance Xi_thr of J_o (eq. 29), which the paper leaves "set according to practical
// scenarios", follows trust the way lambda_o does:
//   Xi_thr = Xi_0 + Delta_Xi / (1 + exp(k2 (T - T_L)))
// so low trust keeps the optimised path away from trunks over the clearances a pilot reacts to
// (0.6-1.1 m), not only inside the last half metre. Xi_0 is optimizer.obstacle_threshold_m.
#pragma once

namespace trustfly::planner {

struct TrustWeightConfig {
  double time_weight_base{10.0};       // lambda_t0 [1/s]
  double time_weight_gain{20.0};       // Lambda_t [1/s]
  double time_weight_slope{20.0};      // k1 [1/trust]
  double obstacle_weight_base{1.0e4};  // lambda_o0 [1/m^3 s]
  double obstacle_weight_gain{3.0e4};  // Lambda_o [1/m^3 s], must exceed Lambda_t
  double obstacle_weight_slope{20.0};  // k2 [1/trust]
  double trust_low{0.6};               // T_L
  double trust_high{0.9};              // T_H
  double safety_distance_gain_m{0.0};  // Delta_Xi [m]: Xi_thr rises by up to this at low trust
};

struct TrustWeights {
  double time{0.0};               // lambda_t
  double obstacle{0.0};           // lambda_o
  double safety_distance_m{0.0};  // Xi_thr [m]
};

// eq. (37)-(38) and Xi_thr above, with Xi_0 = base_safety_distance_m. `trust_aware` false is
// the baseline: Delta lambda = 0 and Xi_thr = Xi_0, same code path. Non-finite trust is treated
// as 0 (the most cautious weights). Never throws.
TrustWeights trustAwareWeights(const TrustWeightConfig& config, double trust, bool trust_aware,
                               double base_safety_distance_m = 0.5);

}  // namespace trustfly::planner
