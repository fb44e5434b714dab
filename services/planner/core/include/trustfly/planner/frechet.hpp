// Discrete Frechet distance (paper eq. 23-24; Eiter & Mannila 1994): the minimum over all
// order-preserving complete couplings of the maximum point distance. Dynamic programming over the
// coupling table, O(n m) time; only one row is kept, so memory is O(m).
//
// The row form lets the planner share work along the primitive tree: a candidate path is its
// parent's path plus the child's samples, so a child's table continues from the parent's last row.
#pragma once

#include <Eigen/Core>

#include <cmath>
#include <vector>

namespace trustfly::planner {

// Rows hold SQUARED distances (the recursion commutes with the square root); the distance of
// the prefix read so far is frechetFromRow(row[m - 1]).
inline double frechetFromRow(double last_entry) { return std::sqrt(last_entry); }

// Row 0 of the coupling table of P (rows) against Q = q[0..m): row[j] = max_{l<=j} |p0 - q_l|^2.
void frechetFirstRow(const Eigen::Vector3d& p0, const Eigen::Vector3d* q, int m, double* row);

// Next row for a new point p of P, from the previous row `prev` (size m) into `row` (size m).
// `row` may not alias `prev`.
void frechetNextRow(const Eigen::Vector3d& p, const Eigen::Vector3d* q, int m, const double* prev,
                    double* row);

// delta_dF(P, Q) (eq. 23). `workspace` holds 2 m doubles. Returns +inf when either is empty.
double discreteFrechetDistance(const Eigen::Vector3d* p, int n, const Eigen::Vector3d* q, int m,
                               double* workspace);

// Convenience overload (allocates its workspace; not for hot paths).
double discreteFrechetDistance(const std::vector<Eigen::Vector3d>& p,
                               const std::vector<Eigen::Vector3d>& q);

}  // namespace trustfly::planner
