#include "trustfly/trust/fit.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <optional>
#include <sstream>
#include <stdexcept>

namespace trustfly::trust {

namespace {

std::string trim(const std::string& s) {
  const char* ws = " \t\r\n";
  const size_t b = s.find_first_not_of(ws);
  if (b == std::string::npos) {
    return "";
  }
  return s.substr(b, s.find_last_not_of(ws) - b + 1);
}

std::optional<double> parseNumber(const std::string& cell) {
  if (cell.empty()) {
    return std::nullopt;
  }
  char* end = nullptr;
  const double v = std::strtod(cell.c_str(), &end);
  if (end != cell.c_str() + cell.size()) {
    return std::nullopt;
  }
  return v;
}

using Vec3 = Eigen::Vector3d;

// Residuals r_k = T_model(k) - T_reported(k) and Jacobian dr/dθ for θ = (α_P, α+, α-).
struct Evaluation {
  Eigen::VectorXd residual;
  Eigen::MatrixXd jacobian;
  int increases = 0, holds = 0, decreases = 0;
  double cost() const { return 0.5 * residual.squaredNorm(); }
};

struct Problem {
  const TrustConfig* config;
  std::vector<double> performance;  // P(k), k = 1..K
  std::vector<double> reported;     // T_reported(k), k = 1..K
  double trust_initial;
  FitMode mode;

  int size() const { return static_cast<int>(performance.size()); }

  Evaluation evaluate(const Vec3& theta, std::vector<double>* model = nullptr) const {
    const int n = size();
    Evaluation e;
    e.residual.resize(n);
    e.jacobian.resize(n, 3);
    const double alpha_p = theta[0];
    double capability = config->capability_initial;  // C(0)
    double trust_prev = trust_initial;               // T(0)
    Vec3 sens_prev = Vec3::Zero();                   // dT(k-1)/dθ
    for (int k = 0; k < n; ++k) {
      const double p = performance[static_cast<size_t>(k)];
      if (mode == FitMode::kOneStep && k > 0) {
        trust_prev = reported[static_cast<size_t>(k - 1)];
        sens_prev.setZero();  // a measured regressor does not depend on θ
      }
      const double delta_star = alpha_p * p - trust_prev * capability;  // eq. (8)
      int branch = 0;                                                   // 0: hold, 1: α+, 2: α-
      if (delta_star > config->dead_band) {
        branch = 1;
        ++e.increases;
      } else if (delta_star < -config->dead_band) {
        branch = 2;
        ++e.decreases;
      } else {
        ++e.holds;
      }
      const double a = branch == 0 ? 0.0 : theta[branch];                     // eq. (7)
      const double partial_p = capability > 1e-12 ? p / capability : 0.0;     // eq. (6)
      const double trust = (1.0 - a) * trust_prev + a * alpha_p * partial_p;  // eq. (19)
      Vec3 sens = (1.0 - a) * sens_prev;
      sens[0] += a * partial_p;
      if (branch != 0) {
        sens[branch] += alpha_p * partial_p - trust_prev;
      }
      e.residual[k] = trust - reported[static_cast<size_t>(k)];
      e.jacobian.row(k) = sens.transpose();
      if (model != nullptr) {
        model->push_back(trust);
      }
      capability = (1.0 - config->capability_rate) * capability + config->capability_rate * p;
      trust_prev = trust;
      sens_prev = sens;
    }
    return e;
  }
};

Vec3 clampBox(Vec3 theta) { return theta.cwiseMax(0.0).cwiseMin(1.0); }

struct Solution {
  Vec3 theta;
  double cost;
  int iterations;
};

// Projected Gauss-Newton with an active set on the box [0, 1]^3.
Solution solveFrom(const Problem& problem, Vec3 theta, int max_iterations) {
  theta = clampBox(theta);
  Evaluation e = problem.evaluate(theta);
  double cost = e.cost();
  int iteration = 0;
  for (; iteration < max_iterations; ++iteration) {
    const Vec3 gradient = e.jacobian.transpose() * e.residual;
    // Free variables: not on a bound that the gradient pushes against.
    std::array<bool, 3> free{};
    int n_free = 0;
    for (int i = 0; i < 3; ++i) {
      const bool blocked =
          (theta[i] <= 0.0 && gradient[i] > 0.0) || (theta[i] >= 1.0 && gradient[i] < 0.0);
      free[static_cast<size_t>(i)] = !blocked && e.jacobian.col(i).squaredNorm() > 1e-14;
      n_free += free[static_cast<size_t>(i)] ? 1 : 0;
    }
    if (n_free == 0) {
      break;
    }
    Eigen::Matrix3d h = e.jacobian.transpose() * e.jacobian;
    Vec3 rhs = -gradient;
    for (int i = 0; i < 3; ++i) {
      if (!free[static_cast<size_t>(i)]) {
        h.row(i).setZero();
        h.col(i).setZero();
        h(i, i) = 1.0;
        rhs[i] = 0.0;
      }
    }
    h.diagonal() += Vec3::Constant(1e-12 * (1.0 + h.trace()));  // tiny Levenberg damping
    const Vec3 step = h.ldlt().solve(rhs);
    // Backtracking on the projected path.
    double t = 1.0;
    bool accepted = false;
    Vec3 candidate = theta;
    Evaluation candidate_eval;
    for (int ls = 0; ls < 40; ++ls, t *= 0.5) {
      candidate = clampBox(theta + t * step);
      candidate_eval = problem.evaluate(candidate);
      if (candidate_eval.cost() < cost) {
        accepted = true;
        break;
      }
    }
    if (!accepted) {
      break;
    }
    const double improvement = cost - candidate_eval.cost();
    const double move = (candidate - theta).norm();
    theta = candidate;
    e = std::move(candidate_eval);
    cost = e.cost();
    if (move < 1e-12 || improvement < 1e-16 * (1.0 + cost)) {
      ++iteration;
      break;
    }
  }
  return Solution{theta, cost, iteration};
}

double studentT975(int dof) {
  static const double table[31] = {0,     12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365,
                                   2.306, 2.262,  2.228, 2.201, 2.179, 2.160, 2.145, 2.131,
                                   2.120, 2.110,  2.101, 2.093, 2.086, 2.080, 2.074, 2.069,
                                   2.064, 2.060,  2.056, 2.052, 2.048, 2.045, 2.042};
  if (dof <= 0) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  if (dof <= 30) {
    return table[dof];
  }
  return 1.96 + 2.5 / dof;  // matches the table at 30 within 1e-3, tends to the normal 1.96
}

Problem makeProblem(const TrustConfig& config, const std::vector<FitLogRow>& log, FitMode mode) {
  Problem problem{&config, {}, {}, config.trust_initial, mode};
  for (const FitLogRow& row : log) {
    if (row.k == 0) {
      problem.trust_initial = row.trust_reported;
    } else {
      problem.performance.push_back(row.performance);
      problem.reported.push_back(row.trust_reported);
    }
  }
  if (problem.performance.empty()) {
    throw std::invalid_argument("fit log has no update rows (k >= 1)");
  }
  return problem;
}

}  // namespace

std::vector<FitLogRow> readFitLogCsv(std::istream& in, const std::string& source) {
  std::vector<FitLogRow> rows;
  std::string raw;
  int line_number = 0;
  bool header_seen = false;
  static const char* kColumns[3] = {"k", "P", "T_reported"};
  while (std::getline(in, raw)) {
    ++line_number;
    const std::string line = trim(raw);
    if (line.empty() || line[0] == '#') {
      continue;
    }
    std::vector<std::string> cells;
    std::stringstream ss(line);
    for (std::string cell; std::getline(ss, cell, ',');) {
      cells.push_back(trim(cell));
    }
    if (line.back() == ',') {
      cells.emplace_back();
    }
    if (!header_seen) {
      if (cells.size() != 3 || cells[0] != "k" || cells[1] != "P" || cells[2] != "T_reported") {
        throw ReplayError(source, line_number,
                          "expected the header 'k,P,T_reported', got '" + line + "'");
      }
      header_seen = true;
      continue;
    }
    if (cells.size() != 3) {
      throw ReplayError(source, line_number,
                        "expected 3 columns (k,P,T_reported), got " + std::to_string(cells.size()));
    }
    double v[3];
    for (int c = 0; c < 3; ++c) {
      const auto parsed = parseNumber(cells[static_cast<size_t>(c)]);
      if (!parsed) {
        throw ReplayError(source, line_number,
                          std::string("column ") + kColumns[c] + ": '" +
                              cells[static_cast<size_t>(c)] + "' is not a number");
      }
      if (!std::isfinite(*parsed)) {
        throw ReplayError(source, line_number,
                          std::string("column ") + kColumns[c] + ": value is not finite");
      }
      v[c] = *parsed;
    }
    if (v[0] != std::floor(v[0]) || v[0] < 0 || v[0] > 1e9) {
      throw ReplayError(source, line_number, "column k: '" + cells[0] + "' is not an index >= 0");
    }
    const int k = static_cast<int>(v[0]);
    const int expected = rows.empty() ? (k == 0 ? 0 : 1) : rows.back().k + 1;
    if (k != expected) {
      throw ReplayError(source, line_number,
                        "column k: expected " + std::to_string(expected) + ", got " + cells[0] +
                            " (k must be consecutive from 0 or 1)");
    }
    if (k > 0 && (v[1] < 0.0 || v[1] > 1.0)) {
      throw ReplayError(source, line_number, "column P: value " + cells[1] + " is outside [0, 1]");
    }
    if (v[2] < 0.0) {
      throw ReplayError(source, line_number,
                        "column T_reported: value " + cells[2] + " is negative");
    }
    rows.push_back(FitLogRow{k, v[1], v[2]});
  }
  if (!header_seen) {
    throw ReplayError(source, line_number, "empty input: expected the header 'k,P,T_reported'");
  }
  return rows;
}

std::vector<double> simulateReportedTrust(const TrustConfig& config,
                                          const std::vector<FitLogRow>& log,
                                          const std::array<double, 3>& parameters, FitMode mode) {
  const Problem problem = makeProblem(config, log, mode);
  std::vector<double> model;
  problem.evaluate(Vec3(parameters[0], parameters[1], parameters[2]), &model);
  return model;
}

HumanFactorFit fitHumanFactors(const TrustConfig& config, const std::vector<FitLogRow>& log,
                               const FitOptions& options) {
  const Problem problem = makeProblem(config, log, options.mode);
  // Several starts: the branch selection makes the cost piecewise smooth, so a single start
  // can stop at a kink.
  Solution best{Vec3(config.performance_factor, config.rate_increase, config.rate_decrease),
                std::numeric_limits<double>::infinity(), 0};
  std::vector<Vec3> starts = {
      Vec3(config.performance_factor, config.rate_increase, config.rate_decrease)};
  for (double ap : {0.3, 0.6, 0.9, 1.0}) {
    for (double ai : {0.05, 0.3, 0.7}) {
      for (double ad : {0.05, 0.3, 0.7}) {
        starts.emplace_back(ap, ai, ad);
      }
    }
  }
  for (const Vec3& start : starts) {
    const Solution s = solveFrom(problem, start, options.max_iterations);
    if (s.cost < best.cost) {
      best = s;
    }
  }

  HumanFactorFit fit;
  const Evaluation e = problem.evaluate(best.theta);
  const int n = problem.size();
  fit.observations = n;
  fit.iterations = best.iterations;
  fit.increases = e.increases;
  fit.holds = e.holds;
  fit.decreases = e.decreases;
  fit.trust_initial = problem.trust_initial;
  fit.residual_rms = std::sqrt(e.residual.squaredNorm() / n);

  // Identifiable parameters: a Jacobian column that is (numerically) zero carries no
  // information (e.g. no decreasing step in the log leaves α_h^- unconstrained).
  std::vector<int> identifiable;
  for (int i = 0; i < 3; ++i) {
    fit.estimate[static_cast<size_t>(i)] = best.theta[i];
    fit.at_bound[static_cast<size_t>(i)] = best.theta[i] <= 0.0 || best.theta[i] >= 1.0;
    if (e.jacobian.col(i).squaredNorm() > 1e-12) {
      identifiable.push_back(i);
    }
  }
  const int p = static_cast<int>(identifiable.size());
  fit.degrees_of_freedom = n - p;
  fit.standard_error.fill(std::numeric_limits<double>::quiet_NaN());
  if (p > 0 && fit.degrees_of_freedom > 0) {
    Eigen::MatrixXd j(n, p);
    for (int c = 0; c < p; ++c) {
      j.col(c) = e.jacobian.col(identifiable[static_cast<size_t>(c)]);
    }
    const Eigen::MatrixXd h = j.transpose() * j;
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(h);
    if (eig.info() == Eigen::Success &&
        eig.eigenvalues().minCoeff() > 1e-12 * eig.eigenvalues().maxCoeff()) {
      const double sigma_sq = e.residual.squaredNorm() / fit.degrees_of_freedom;
      const Eigen::MatrixXd cov = sigma_sq * h.inverse();
      for (int c = 0; c < p; ++c) {
        fit.standard_error[static_cast<size_t>(identifiable[static_cast<size_t>(c)])] =
            std::sqrt(std::max(cov(c, c), 0.0));
      }
    }
  }
  const double t = studentT975(fit.degrees_of_freedom);
  for (size_t i = 0; i < 3; ++i) {
    const double se = fit.standard_error[i];
    if (std::isfinite(se) && std::isfinite(t)) {
      fit.ci95_low[i] = std::max(0.0, fit.estimate[i] - t * se);
      fit.ci95_high[i] = std::min(1.0, fit.estimate[i] + t * se);
    } else {
      fit.ci95_low[i] = 0.0;  // nothing known beyond the box
      fit.ci95_high[i] = 1.0;
    }
  }
  return fit;
}

int runFitCli(int argc, char** argv) {
  const char* usage =
      "usage: trustfly-trust-fit --log LOG.csv [--config trust.yaml] [--set key=value ...]\n"
      "                          [--mode simulation|one-step]\n"
      "  LOG.csv: header 'k,P,T_reported', one row per trust update k (optional k = 0 row\n"
      "           gives T(0)); see services/trust/README.md\n";
  std::string log_path, config_path, mode = "simulation";
  std::vector<std::string> overrides;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--help" || arg == "-h") {
      std::cout << usage;
      return 0;
    }
    if (i + 1 >= argc) {
      std::cerr << "trustfly-trust-fit: '" << arg << "' needs a value (or is unknown)\n" << usage;
      return 2;
    }
    if (arg == "--log") {
      log_path = argv[++i];
    } else if (arg == "--config") {
      config_path = argv[++i];
    } else if (arg == "--set") {
      overrides.emplace_back(argv[++i]);
    } else if (arg == "--mode") {
      mode = argv[++i];
    } else {
      std::cerr << "trustfly-trust-fit: unknown argument '" << arg << "'\n" << usage;
      return 2;
    }
  }
  if (log_path.empty() || (mode != "simulation" && mode != "one-step")) {
    std::cerr << "trustfly-trust-fit: --log is required; --mode is simulation or one-step\n"
              << usage;
    return 2;
  }
  try {
    const TrustConfig config = config_path.empty() ? trustConfigWithOverrides(overrides)
                                                   : loadTrustConfigFile(config_path, overrides);
    std::ifstream in(log_path);
    if (!in) {
      std::cerr << "trustfly-trust-fit: cannot open '" << log_path << "'\n";
      return 1;
    }
    const std::vector<FitLogRow> log = readFitLogCsv(in, log_path);
    FitOptions options;
    options.mode = mode == "one-step" ? FitMode::kOneStep : FitMode::kSimulation;
    const HumanFactorFit fit = fitHumanFactors(config, log, options);
    static const char* names[3] = {"alpha_h_P (performance_factor)", "alpha_h_plus (rate_increase)",
                                   "alpha_h_minus (rate_decrease)"};
    std::printf("trust fit: %d updates (%d up, %d hold, %d down), mode %s, T(0) = %.4f\n",
                fit.observations, fit.increases, fit.holds, fit.decreases, mode.c_str(),
                fit.trust_initial);
    std::printf(
        "| parameter | estimate | std. error | 95%% interval | note |\n|---|---|---|---|---|\n");
    for (size_t i = 0; i < 3; ++i) {
      const char* note = !std::isfinite(fit.standard_error[i]) ? "not identifiable"
                         : fit.at_bound[i]                     ? "at bound"
                                                               : "";
      std::printf("| %s | %.6f | %.6f | [%.6f, %.6f] | %s |\n", names[i], fit.estimate[i],
                  fit.standard_error[i], fit.ci95_low[i], fit.ci95_high[i], note);
    }
    std::printf("residual RMS = %.6f (dof %d)\n", fit.residual_rms, fit.degrees_of_freedom);
    return 0;
  } catch (const ReplayError& e) {
    std::cerr << "trustfly-trust-fit: " << e.what() << "\n";
    return 1;
  } catch (const ConfigError& e) {
    std::cerr << "trustfly-trust-fit: config error: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "trustfly-trust-fit: " << e.what() << "\n";
    return 1;
  }
}

}  // namespace trustfly::trust
