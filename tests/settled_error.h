// Backstepping's settled error under a constant load on the exact model,
// written out independently of model.h (robustness_test, robust_cost_test).
#pragma once

#include <cmath>

#include <Eigen/Dense>

namespace scaratune_test {

// M(q) of paper Eq. (1) as printed (docs/explanation/model-and-laws.md).
inline Eigen::Matrix2d PaperM(double q2) {
  Eigen::Matrix2d m;
  m(0, 0) = 0.006012 * std::cos(q2) - 0.00507 * std::sin(q2) + 0.065;
  m(0, 1) = m(1, 0) = 0.003006 * std::cos(q2) - 0.002535 * std::sin(q2) + 0.02934;
  m(1, 1) = 0.02934;
  return m;
}

// At rest under a constant load d on joint 1 the error dynamics of Eq. (21)
// give e = M(qd + e)⁻¹ (d, 0) / (k1 k2) per joint (to first order
// M(qd)⁻¹ d / (k1 k2)); solved by fixed-point iteration.
inline Eigen::Vector2d SettledError(double d, double k1k2, const Eigen::Vector2d& qd) {
  Eigen::Vector2d e = Eigen::Vector2d::Zero();
  for (int it = 0; it < 50; ++it) e = PaperM(qd(1) + e(1)).inverse() * Eigen::Vector2d(d, 0.0) / k1k2;
  return e;
}

}  // namespace scaratune_test
