// Test helper: Trajectory pieces from an analytic curve. Each piece is the degree-7 Hermite
// interpolant of position, velocity, acceleration and jerk at both ends, so the trajectory is
// C3 and, for smooth curves and short pieces, equal to the curve to far below a millimetre.
#pragma once

#include "trustfly/common/trajectory.hpp"

#include <Eigen/Dense>

#include <cmath>
#include <functional>
#include <vector>

namespace trustfly::simulator::testing {

// Curve sample: position and its first three derivatives at time t (relative to the start).
using CurveFn = std::function<void(double t, Eigen::Vector3d d[4])>;

inline Trajectory hermiteTrajectory(double start_time_s, double piece_s, int pieces,
                                    const CurveFn& curve) {
  // Rows: derivative k (0..3) of tau^i at tau = h.
  Eigen::Matrix4d M;
  const double h = piece_s;
  for (int k = 0; k < 4; ++k) {
    for (int i = 4; i < 8; ++i) {
      double falling = 1.0;
      for (int j = 0; j < k; ++j) falling *= (i - j);
      M(k, i - 4) = falling * std::pow(h, i - k);
    }
  }
  const Eigen::Matrix4d M_inv = M.inverse();
  std::vector<PolynomialPiece> out;
  for (int n = 0; n < pieces; ++n) {
    Eigen::Vector3d a[4], b[4];
    curve(n * h, a);
    curve((n + 1) * h, b);
    PolynomialPiece piece;
    piece.duration_s = h;
    const double fact[4] = {1.0, 1.0, 2.0, 6.0};
    for (int axis = 0; axis < 3; ++axis) {
      Eigen::Vector4d low;
      for (int k = 0; k < 4; ++k) low(k) = a[k](axis) / fact[k];
      Eigen::Vector4d rhs;
      for (int k = 0; k < 4; ++k) {
        // Derivative k of the low-order part at tau = h.
        double value = 0.0;
        for (int i = k; i < 4; ++i) {
          double falling = 1.0;
          for (int j = 0; j < k; ++j) falling *= (i - j);
          value += falling * low(i) * std::pow(h, i - k);
        }
        rhs(k) = b[k](axis) - value;
      }
      const Eigen::Vector4d high = M_inv * rhs;
      for (int i = 0; i < 4; ++i) piece.coeffs_W(axis, i) = low(i);
      for (int i = 0; i < 4; ++i) piece.coeffs_W(axis, 4 + i) = high(i);
    }
    out.push_back(piece);
  }
  return Trajectory(start_time_s, out);
}

// Smooth start: phase theta(t) whose rate rises from 0 to `rate` over ramp_s with a quintic
// smoothstep (rate, its derivative and second derivative continuous). d[k] = d^k theta / dt^k.
inline void rampedPhase(double t, double rate, double ramp_s, double d[4]) {
  if (t >= ramp_s) {
    // theta(ramp) = rate * ramp / 2 for the symmetric smoothstep.
    d[0] = rate * (0.5 * ramp_s + (t - ramp_s));
    d[1] = rate;
    d[2] = 0.0;
    d[3] = 0.0;
    return;
  }
  const double x = t / ramp_s;
  // s(x) = 10x^3 - 15x^4 + 6x^5 ; integral S(x) = 2.5x^4 - 3x^5 + x^6
  d[0] = rate * ramp_s * (2.5 * std::pow(x, 4) - 3 * std::pow(x, 5) + std::pow(x, 6));
  d[1] = rate * (10 * std::pow(x, 3) - 15 * std::pow(x, 4) + 6 * std::pow(x, 5));
  d[2] = rate / ramp_s * (30 * x * x - 60 * std::pow(x, 3) + 30 * std::pow(x, 4));
  d[3] = rate / (ramp_s * ramp_s) * (60 * x - 180 * x * x + 120 * std::pow(x, 3));
}

// Chain rule (Faa di Bruno to third order) for p(theta(t)), given P_k = d^k p / d theta^k.
inline void compose(const Eigen::Vector3d P[4], const double th[4], Eigen::Vector3d d[4]) {
  d[0] = P[0];
  d[1] = P[1] * th[1];
  d[2] = P[2] * th[1] * th[1] + P[1] * th[2];
  d[3] = P[3] * std::pow(th[1], 3) + 3.0 * P[2] * th[1] * th[2] + P[1] * th[3];
}

}  // namespace trustfly::simulator::testing
