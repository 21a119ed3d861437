// Small dense LU with partial pivoting on fixed-size double matrices, whose
// solve accepts right-hand sides of any scalar type (double or ceres::Jet):
// the Newton matrix of an implicit step is built from values only, while the
// residual it is applied to may carry derivatives. No heap allocation.
// FixedLU: real matrices; FixedComplexLU: complex ones (as two real parts).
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
      inv_diag_[k] = inv;
      for (int i = k + 1; i < N; ++i) lu_(i, k) *= inv;
      // Column by column (contiguous in the column-major storage); each entry
      // receives the same updates in the same order as row by row.
      for (int j = k + 1; j < N; ++j) {
        const double u = lu_(k, j);
        if (u != 0.0) {
          for (int i = k + 1; i < N; ++i) lu_(i, j) -= lu_(i, k) * u;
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
      b(i) *= inv_diag_[i];  // the same for double and Jet right-hand sides
    }
  }

  // Solves A x = b for P right-hand sides at once, held as the rows of `b`:
  // column k holds component k of every right-hand side (the derivative parts
  // of a Jet vector side by side), so each update is one contiguous column.
  template <int P>
  void SolveRowsInPlace(Eigen::Matrix<double, P, N>& b) const {
    for (int k = 0; k < N; ++k) {
      if (perm_[k] != k) b.col(k).swap(b.col(perm_[k]));
    }
    for (int i = 1; i < N; ++i) {
      for (int j = 0; j < i; ++j) b.col(i) -= lu_(i, j) * b.col(j);
    }
    for (int i = N - 1; i >= 0; --i) {
      for (int j = i + 1; j < N; ++j) b.col(i) -= lu_(i, j) * b.col(j);
      b.col(i) *= inv_diag_[i];
    }
  }

 private:
  Eigen::Matrix<double, N, N> lu_;
  std::array<double, N> inv_diag_{};
  std::array<int, N> perm_{};
};

// LU with partial pivoting of a complex N×N matrix Re + i·Im held as two real
// matrices, for the complex block of the transformed Radau IIA stage system.
// The solve acts on a complex right-hand side (re, im) whose parts may be of
// any scalar type (double or ceres::Jet). No heap allocation.
template <int N>
class FixedComplexLU {
 public:
  // Factors (shift_re + i·shift_im)·I − a. Returns false if singular or not finite.
  bool FactorShifted(const Eigen::Matrix<double, N, N>& a, double shift_re, double shift_im) {
    re_ = -a;
    im_.setZero();
    for (int k = 0; k < N; ++k) {
      re_(k, k) += shift_re;
      im_(k, k) = shift_im;
    }
    for (int k = 0; k < N; ++k) {
      int pivot = k;
      double best = std::abs(re_(k, k)) + std::abs(im_(k, k));
      for (int i = k + 1; i < N; ++i) {
        const double v = std::abs(re_(i, k)) + std::abs(im_(i, k));
        if (v > best) {
          best = v;
          pivot = i;
        }
      }
      if (!(best > 0.0) || !std::isfinite(best)) return false;
      perm_[k] = pivot;
      if (pivot != k) {
        re_.row(k).swap(re_.row(pivot));
        im_.row(k).swap(im_.row(pivot));
      }
      // 1 / (pr + i pi) = (pr − i pi) / (pr² + pi²)
      const double pr = re_(k, k), pi = im_(k, k);
      const double den = pr * pr + pi * pi;
      inv_re_[k] = pr / den;
      inv_im_[k] = -pi / den;
      for (int i = k + 1; i < N; ++i) {
        const double ar = re_(i, k), ai = im_(i, k);
        const double lr = ar * inv_re_[k] - ai * inv_im_[k];
        const double li = ar * inv_im_[k] + ai * inv_re_[k];
        re_(i, k) = lr;
        im_(i, k) = li;
        for (int j = k + 1; j < N; ++j) {
          const double ur = re_(k, j), ui = im_(k, j);
          re_(i, j) -= lr * ur - li * ui;
          im_(i, j) -= lr * ui + li * ur;
        }
      }
    }
    return true;
  }

  // Solves A (re + i·im) = (re + i·im) in place.
  template <typename T>
  void SolveInPlace(Eigen::Matrix<T, N, 1>& re, Eigen::Matrix<T, N, 1>& im) const {
    for (int k = 0; k < N; ++k) {
      if (perm_[k] != k) {
        std::swap(re(k), re(perm_[k]));
        std::swap(im(k), im(perm_[k]));
      }
    }
    for (int i = 1; i < N; ++i) {
      for (int j = 0; j < i; ++j) {
        const double lr = re_(i, j), li = im_(i, j);
        re(i) -= lr * re(j) - li * im(j);
        im(i) -= lr * im(j) + li * re(j);
      }
    }
    for (int i = N - 1; i >= 0; --i) {
      for (int j = i + 1; j < N; ++j) {
        const double ur = re_(i, j), ui = im_(i, j);
        re(i) -= ur * re(j) - ui * im(j);
        im(i) -= ur * im(j) + ui * re(j);
      }
      const T r = re(i);
      re(i) = inv_re_[i] * r - inv_im_[i] * im(i);
      im(i) = inv_re_[i] * im(i) + inv_im_[i] * r;
    }
  }

 private:
  Eigen::Matrix<double, N, N> re_, im_;
  std::array<double, N> inv_re_{}, inv_im_{};
  std::array<int, N> perm_{};
};

}  // namespace scaratune
