// Least-squares estimation of the human factors α_h^P, α_h^+, α_h^- of eq. (19) from a log of
// performance and reported trust (paper sec. 4.2: "must be estimated from runtime data ... such
// as the Least Squares Estimation approach").
//
// Model, per update instant k = 1..K (C from eq. (18) with the config's C(0) and α_m):
//   Δ*P(k) = α_h^P P(k) - T(k-1) C(k-1)                 (8) -> branch α* ∈ {α_h^+, 0, α_h^-} (7)
//   T(k)   = (1 - α*) T(k-1) + α* α_h^P P(k) / C(k-1)   (19), (6)
// Given the branch of every k the model is linear in α_h^+ and α_h^- for fixed α_h^P and in
// α_h^P for fixed α*; jointly it is bilinear, so we use a bounded (box [0, 1]) projected
// Gauss-Newton with an active set, analytic Jacobian (forward sensitivities), backtracking line
// search and several starts. Standard errors from σ² (JᵀJ)⁻¹ at the solution, 95 % intervals
// with Student's t.
#pragma once

#include <array>
#include <iosfwd>
#include <string>
#include <vector>

#include "trustfly/trust/replay.hpp"
#include "trustfly/trust/trust_model.hpp"

namespace trustfly::trust {

// One line of the fit log: `k,P,T_reported`.
struct FitLogRow {
  int k = 0;                    // update index; rows are k = 1, 2, ... consecutive; an optional
                                // first row k = 0 gives T(0) (its P is ignored)
  double performance = 0.0;     // P(Δk) in [0, 1], eq. (17), over [t_{k-1}, t_k]
  double trust_reported = 0.0;  // T reported by the operator at t_k (e.g. questionnaire), >= 0
};

// Parses the log (header `k,P,T_reported`; '#' comments and blank lines skipped). Throws
// ReplayError with the line number on malformed input (columns, numbers, non-finite, P outside
// [0, 1], T_reported < 0, k not consecutive).
std::vector<FitLogRow> readFitLogCsv(std::istream& in, const std::string& source);

enum class FitMode {
  kSimulation,  // output error: T(k-1) is the model's own simulated trust from T(0) (default;
                // consistent when the reports are noisy)
  kOneStep,     // equation error: T(k-1) is the *reported* previous trust
};

struct FitOptions {
  FitMode mode = FitMode::kSimulation;
  int max_iterations = 200;
};

// Parameter order everywhere: 0 = α_h^P (performance_factor), 1 = α_h^+ (rate_increase),
// 2 = α_h^- (rate_decrease).
struct HumanFactorFit {
  std::array<double, 3> estimate{};
  std::array<double, 3> standard_error{};  // NaN: not identifiable from this log
  std::array<double, 3> ci95_low{};        // estimate -/+ t_{0.975,dof} SE, clipped to [0, 1]
  std::array<double, 3> ci95_high{};
  std::array<bool, 3> at_bound{};  // estimate on 0 or 1: its interval is only indicative
  double residual_rms = 0.0;       // sqrt(mean (T_model - T_reported)^2) over k >= 1
  int observations = 0;            // K
  int degrees_of_freedom = 0;      // K - number of identifiable free parameters
  int iterations = 0;              // of the best start
  int increases = 0, holds = 0, decreases = 0;  // branch counts at the solution
  double trust_initial = 0.0;                   // T(0) used
};

// Throws std::invalid_argument when the log has no k >= 1 row. `config` supplies T(0) (unless
// the log has a k = 0 row), C(0), α_m and the dead band.
HumanFactorFit fitHumanFactors(const TrustConfig& config, const std::vector<FitLogRow>& log,
                               const FitOptions& options = {});

// Model trust series T(1..K) for given parameters (same conventions), for tests and plots.
std::vector<double> simulateReportedTrust(const TrustConfig& config,
                                          const std::vector<FitLogRow>& log,
                                          const std::array<double, 3>& parameters,
                                          FitMode mode = FitMode::kSimulation);

// `trustfly-trust-fit --log LOG.csv [--config trust.yaml] [--set key=value ...]
//  [--mode simulation|one-step]`; prints estimates, SE, 95 % CI, residual RMS. Exit 0 ok,
// 1 bad data/config, 2 usage. Never throws.
int runFitCli(int argc, char** argv);

}  // namespace trustfly::trust
