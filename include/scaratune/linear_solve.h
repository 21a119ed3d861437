// Small dense LU with partial pivoting on fixed-size double matrices, whose
// solve accepts right-hand sides of any scalar type (double or ceres::Jet):
// the Newton matrix of an implicit step is built from values only, while the
// residual it is applied to may carry derivatives. No heap allocation.
#pragma once

#include <array>
#include <cmath>

#include <Eigen/Core>

namespace scaratune {

template <int N>
class FixedLU {
 public:
  // Returns false if the matrix is singular to working precision or not finite.
  bool Factor(const Eigen::Matrix<double, N, N>& a) {
    lu_ = a;
    for (int k = 0; k < N; ++k) {
      int pivot = k;
      double best = std::abs(lu_(k, k));
      for (int i = k + 1; i < N; ++i) {
        const double v = std::abs(lu_(i, k));
        if (v > best) {
          best = v;
          pivot = i;
        }
      }
      if (!(best > 0.0) || !std::isfinite(best)) return false;
      perm_[k] = pivot;
      if (pivot != k) lu_.row(k).swap(lu_.row(pivot));
      const double inv = 1.0 / lu_(k, k);
      for (int i = k + 1; i < N; ++i) {
        const double l = lu_(i, k) * inv;
        lu_(i, k) = l;
        if (l != 0.0) {
          for (int j = k + 1; j < N; ++j) lu_(i, j) -= l * lu_(k, j);
        }
      }
    }
    return true;
  }

  // Solves A x = b in place.
  template <typename T>
  void SolveInPlace(Eigen::Matrix<T, N, 1>& b) const {
    for (int k = 0; k < N; ++k) {
      if (perm_[k] != k) std::swap(b(k), b(perm_[k]));
    }
    for (int i = 1; i < N; ++i) {
      for (int j = 0; j < i; ++j) b(i) -= lu_(i, j) * b(j);
    }
    for (int i = N - 1; i >= 0; --i) {
      for (int j = i + 1; j < N; ++j) b(i) -= lu_(i, j) * b(j);
      b(i) /= lu_(i, i);
    }
  }

 private:
  Eigen::Matrix<double, N, N> lu_;
  std::array<int, N> perm_{};
};

}  // namespace scaratune
