// Scalar traits shared by the templated numerics: the same code runs on
// `double` and on `ceres::Jet<double, N>` (forward-mode derivatives).
#pragma once

#include <cmath>

#include <Eigen/Core>
#include <ceres/jet.h>

namespace scaratune {

template <typename T>
using Vec2 = Eigen::Matrix<T, 2, 1>;
template <typename T>
using Mat2 = Eigen::Matrix<T, 2, 2>;
template <typename T>
using Vec4 = Eigen::Matrix<T, 4, 1>;

// The scalar of an expression mixing a state scalar X with a gain scalar G:
// X itself when both are the same; the Jet when one is double and the other a
// ceres::Jet (ceres defines these Eigen traits), so that derivatives with
// respect to the gains can be formed on a double state without lifting it.
template <typename X, typename G>
using Promoted = typename Eigen::ScalarBinaryOpTraits<X, G>::ReturnType;

// The value part of a scalar: step-size control, error norms and
// comparisons that steer the algorithm are done on values only.
inline double Value(double x) { return x; }
template <typename S, int N>
double Value(const ceres::Jet<S, N>& x) {
  return x.a;
}

inline void AddToValue(double& x, double delta) { x += delta; }
template <typename S, int N>
void AddToValue(ceres::Jet<S, N>& x, double delta) {
  x.a += delta;
}

// Finite in value and in every derivative component.
inline bool IsFiniteScalar(double x) { return std::isfinite(x); }
template <typename S, int N>
bool IsFiniteScalar(const ceres::Jet<S, N>& x) {
  return ceres::isfinite(x);
}

template <typename Derived>
bool AllFinite(const Eigen::MatrixBase<Derived>& m) {
  for (Eigen::Index c = 0; c < m.cols(); ++c) {
    for (Eigen::Index r = 0; r < m.rows(); ++r) {
      if (!IsFiniteScalar(m(r, c))) return false;
    }
  }
  return true;
}

template <typename T>
T Clamp(const T& x, double lo, double hi) {
  if (x < T(lo)) return T(lo);
  if (x > T(hi)) return T(hi);
  return x;
}

}  // namespace scaratune
