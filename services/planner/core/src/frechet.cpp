#include <trustfly/planner/frechet.hpp>

#include <algorithm>
#include <limits>

namespace trustfly::planner {

// The recursion only takes max and min of distances, which commute with the monotone square
// root: the rows hold squared distances and the root is taken once at the end (no sqrt in the
// O(n m) loop).
void frechetFirstRow(const Eigen::Vector3d& p0, const Eigen::Vector3d* q, int m, double* row) {
  double running = 0.0;
  for (int j = 0; j < m; ++j) {
    running = std::max(running, (p0 - q[j]).squaredNorm());
    row[j] = running;
  }
}

void frechetNextRow(const Eigen::Vector3d& p, const Eigen::Vector3d* q, int m, const double* prev,
                    double* row) {
  if (m <= 0) {
    return;
  }
  // ca(i, j) = max(d(p_i, q_j), min(ca(i-1, j), ca(i-1, j-1), ca(i, j-1))).
  row[0] = std::max(prev[0], (p - q[0]).squaredNorm());
  for (int j = 1; j < m; ++j) {
    const double reach = std::min({prev[j], prev[j - 1], row[j - 1]});
    row[j] = std::max(reach, (p - q[j]).squaredNorm());
  }
}

double discreteFrechetDistance(const Eigen::Vector3d* p, int n, const Eigen::Vector3d* q, int m,
                               double* workspace) {
  if (n <= 0 || m <= 0) {
    return std::numeric_limits<double>::infinity();
  }
  double* a = workspace;
  double* b = workspace + m;
  frechetFirstRow(p[0], q, m, a);
  for (int i = 1; i < n; ++i) {
    frechetNextRow(p[i], q, m, a, b);
    std::swap(a, b);
  }
  return frechetFromRow(a[m - 1]);
}

double discreteFrechetDistance(const std::vector<Eigen::Vector3d>& p,
                               const std::vector<Eigen::Vector3d>& q) {
  std::vector<double> workspace(2 * std::max<size_t>(q.size(), 1));
  return discreteFrechetDistance(p.data(), static_cast<int>(p.size()), q.data(),
                                 static_cast<int>(q.size()), workspace.data());
}

}  // namespace trustfly::planner
