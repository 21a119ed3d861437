// Integrators for x' = f(t, x) on one smooth interval at a time, templated on
// the scalar type T (double or ceres::Jet) and the state size N. They know
// nothing of robots: the caller splits the horizon at every known
// discontinuity and calls Advance() once per interval.
//
//  - Radau5Integrator: Radau IIA of order 5 (3-stage collocation at
//    c = (4−√6)/10, (4+√6)/10, 1; stage order 3), L-stable and stiffly
//    accurate. Simplified Newton on the 3N stage system with a fresh Jacobian
//    each step, embedded error estimate and Gustafsson step control as in
//    E. Hairer, G. Wanner, "Solving ODEs II", 2nd ed., Sec. IV.8 (RADAU5).
//    Dense output: the collocation polynomial (cubic) of each step.
//  - Rk4Integrator: classical fixed-step Runge–Kutta 4 (Butcher tableau
//    c = (0, ½, ½, 1), b = (1/6, 1/3, 1/3, 1/6)); dense output by cubic
//    Hermite interpolation. An independent cross-check, not a production path.
//
// With T = Jet the step sequence and Newton matrix are steered by values; the
// derivative parts follow the same discrete scheme (they are the exact
// derivatives of the computed solution for that step sequence).
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "scaratune/linear_solve.h"
#include "scaratune/scalar.h"

namespace scaratune {

enum class IntegratorType { kAdaptive, kRk4 };
const char* ToString(IntegratorType type);
bool FromString(const std::string& name, IntegratorType* type);

enum class SolverStatus { kOk, kDiverged, kMaxSteps };
const char* ToString(SolverStatus status);

struct IntegratorOptions {
  IntegratorType type = IntegratorType::kAdaptive;
  double rtol = 1e-6;
  double atol = 1e-9;
  double rk4_step = 1e-5;           // s, only for kRk4
  // If > 0, Radau takes steps of exactly this size without error control
  // (for convergence-order tests); 0 = adaptive.
  double radau_fixed_step = 0.0;
  long max_steps = 1000000;         // accepted + rejected, per simulation
  double divergence_bound = 1e10;   // |x_i| above this is a blow-up

  bool IsValid(std::string* error) const;
};

struct SolverStats {
  long accepted_steps = 0;
  long rejected_steps = 0;
  long rhs_evaluations = 0;
  long jacobian_evaluations = 0;
  long lu_decompositions = 0;
};

// One step of the dense solution: x(t0 + θh) = Σ_k coeff.col(k) θ^k for
// t in [t0, t_end] (t_end < t0 + h only when an event truncated the step).
template <typename T, int N>
struct Segment {
  double t0 = 0.0;
  double h = 0.0;
  double t_end = 0.0;
  int mode = 0;  // caller's index of the discrete state active on this step
  Eigen::Matrix<T, N, 4> coeff;

  Eigen::Matrix<T, N, 1> Evaluate(double t) const {
    const double theta = (t - t0) / h;
    return coeff.col(0) + theta * (coeff.col(1) + theta * (coeff.col(2) + theta * coeff.col(3)));
  }
};

template <typename T, int N>
struct DenseSolution {
  std::vector<Segment<T, N>> segments;

  double t_begin() const { return segments.empty() ? 0.0 : segments.front().t0; }
  double t_end() const { return segments.empty() ? 0.0 : segments.back().t_end; }
  // Index of the segment holding t (the later one at a shared boundary).
  std::size_t Find(double t) const {
    auto it = std::upper_bound(segments.begin(), segments.end(), t,
                               [](double v, const Segment<T, N>& s) { return v < s.t0; });
    if (it == segments.begin()) return 0;
    return static_cast<std::size_t>(it - segments.begin()) - 1;
  }
  Eigen::Matrix<T, N, 1> Evaluate(double t) const { return segments[Find(t)].Evaluate(t); }
};

// How an Advance() call ended.
struct AdvanceResult {
  SolverStatus status = SolverStatus::kOk;
  bool event = false;   // stopped early at a root of the event function
  double t = 0.0;       // time reached
  std::string message;  // why it stopped, if not ok
};

// Event function that never fires.
struct NoEvent {
  template <typename X>
  double operator()(double, const X&) const {
    return -1.0;
  }
};

namespace internal {

template <typename T, int N>
double ScaledRmsNorm(const Eigen::Matrix<T, N, 1>& v, const Eigen::Matrix<double, N, 1>& scale) {
  double sum = 0.0;
  for (int i = 0; i < N; ++i) {
    const double r = Value(v(i)) / scale(i);
    sum += r * r;
  }
  return std::sqrt(sum / N);
}

template <typename T, int N>
bool WithinBound(const Eigen::Matrix<T, N, 1>& x, double bound) {
  for (int i = 0; i < N; ++i) {
    if (!IsFiniteScalar(x(i)) || std::abs(Value(x(i))) > bound) return false;
  }
  return true;
}

// Illinois (modified regula falsi) root of g on [a, b], g(a) <= 0 < g(b).
template <typename G>
double LocateRoot(const G& g, double a, double ga, double b, double gb) {
  int side = 0;
  for (int it = 0; it < 100 && b - a > 4 * std::numeric_limits<double>::epsilon() * std::max(1.0, std::abs(b)); ++it) {
    double c = (a * gb - b * ga) / (gb - ga);
    // A secant point on the bracket's end (g(a) == 0 exactly) would stall it.
    if (!(c > a && c < b)) c = 0.5 * (a + b);
    const double gc = g(c);
    if (gc > 0.0) {
      b = c;
      gb = gc;
      if (side == -1) ga *= 0.5;
      side = -1;
    } else {
      a = c;
      ga = gc;
      if (side == 1) gb *= 0.5;
      side = 1;
    }
  }
  return b;
}

// Finite-difference Jacobian of the value part of f (forward differences).
template <typename T, int N, typename System>
void ValueJacobian(const System& system, double t, const Eigen::Matrix<T, N, 1>& x,
                   const Eigen::Matrix<T, N, 1>& fx, const Eigen::Matrix<double, N, 1>& scale,
                   Eigen::Matrix<double, N, N>* jac, SolverStats* stats) {
  const double sqrt_eps = std::sqrt(std::numeric_limits<double>::epsilon());
  Eigen::Matrix<T, N, 1> xp = x;
  Eigen::Matrix<T, N, 1> fp;
  for (int j = 0; j < N; ++j) {
    const double delta = sqrt_eps * std::max(std::abs(Value(x(j))), scale(j) * 1e3);
    AddToValue(xp(j), delta);
    system.Derivative(t, xp, &fp);
    ++stats->rhs_evaluations;
    for (int i = 0; i < N; ++i) (*jac)(i, j) = (Value(fp(i)) - Value(fx(i))) / delta;
    xp(j) = x(j);
  }
  ++stats->jacobian_evaluations;
}

}  // namespace internal

template <typename T, int N>
class Radau5Integrator {
 public:
  using Vec = Eigen::Matrix<T, N, 1>;
  using VecD = Eigen::Matrix<double, N, 1>;

  explicit Radau5Integrator(const IntegratorOptions& options) : options_(options) {}

  // Integrates from (t_a, *x) to t_b, appending segments tagged `mode`.
  // Stops early where `event(t, x)` rises through zero.
  template <typename System, typename Event = NoEvent>
  AdvanceResult Advance(const System& system, double t_a, double t_b, int mode, Vec* x,
                        DenseSolution<T, N>* solution, SolverStats* stats, const Event& event = Event());

 private:
  enum class StepOutcome { kAccepted, kRejected, kFailed };
  template <typename System>
  StepOutcome DoStep(const System& system, double t, const Vec& x, const Vec& fx, double h,
                     Eigen::Matrix<T, N, 3>* Z, double* error_norm, int* newton_iterations,
                     SolverStats* stats);

  IntegratorOptions options_;
  double h_next_ = 0.0;  // carried across intervals
};

template <typename T, int N>
class Rk4Integrator {
 public:
  using Vec = Eigen::Matrix<T, N, 1>;
  explicit Rk4Integrator(const IntegratorOptions& options) : options_(options) {}

  template <typename System, typename Event = NoEvent>
  AdvanceResult Advance(const System& system, double t_a, double t_b, int mode, Vec* x,
                        DenseSolution<T, N>* solution, SolverStats* stats, const Event& event = Event());

 private:
  IntegratorOptions options_;
};

// ---------------------------------------------------------------------------
// Radau IIA (5) coefficients.
namespace radau5 {
inline const double kS6 = std::sqrt(6.0);
inline const double kC[3] = {(4.0 - kS6) / 10.0, (4.0 + kS6) / 10.0, 1.0};
inline const double kA[3][3] = {
    {(88.0 - 7.0 * kS6) / 360.0, (296.0 - 169.0 * kS6) / 1800.0, (-2.0 + 3.0 * kS6) / 225.0},
    {(296.0 + 169.0 * kS6) / 1800.0, (88.0 + 7.0 * kS6) / 360.0, (-2.0 - 3.0 * kS6) / 225.0},
    {(16.0 - kS6) / 36.0, (16.0 + kS6) / 36.0, 1.0 / 9.0}};
// Embedded error estimate (Hairer–Wanner IV.8, RADAU5 "ESTRAD"):
//   err = (γ/h I − J)^{-1} (f(t0, x0) + Σ_i e_i Z_i / h),
// γ the real eigenvalue of A^{-1}.
inline const double kE[3] = {(-13.0 - 7.0 * kS6) / 3.0, (-13.0 + 7.0 * kS6) / 3.0, -1.0 / 3.0};
inline const double kGamma = 3.0 + std::cbrt(9.0) - std::cbrt(3.0);

// Collocation polynomial u(θ) = Σ_{k=1..3} p_k θ^k with u(c_i) = Z_i:
// p = V^{-1} Z, V_ik = c_i^k. Returns V^{-1}.
Eigen::Matrix3d DenseOutputMatrix();
}  // namespace radau5

template <typename T, int N>
template <typename System>
typename Radau5Integrator<T, N>::StepOutcome Radau5Integrator<T, N>::DoStep(
    const System& system, double t, const Vec& x, const Vec& fx, double h, Eigen::Matrix<T, N, 3>* Z,
    double* error_norm, int* newton_iterations, SolverStats* stats) {
  constexpr int kMaxNewton = 6;
  const double eps = std::numeric_limits<double>::epsilon();
  const double newton_tol = std::max(10.0 * eps / options_.rtol, std::min(0.03, std::sqrt(options_.rtol)));

  VecD scale;
  for (int i = 0; i < N; ++i) scale(i) = options_.atol + options_.rtol * std::abs(Value(x(i)));

  Eigen::Matrix<double, N, N> jac;
  internal::ValueJacobian<T, N>(system, t, x, fx, scale, &jac, stats);

  Eigen::Matrix<double, 3 * N, 3 * N> newton_matrix;
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < 3; ++k) {
      newton_matrix.template block<N, N>(i * N, k * N) = -h * radau5::kA[i][k] * jac;
      if (i == k) newton_matrix.template block<N, N>(i * N, k * N).diagonal().array() += 1.0;
    }
  }
  FixedLU<3 * N> newton_lu;
  ++stats->lu_decompositions;
  if (!newton_lu.Factor(newton_matrix)) return StepOutcome::kFailed;

  Eigen::Matrix<T, N, 3> F;
  Eigen::Matrix<T, 3 * N, 1> residual;
  Vec stage;
  Vec stage_rate;
  double norm_old = 0.0;
  bool converged = false;
  for (int k = 0; k < kMaxNewton; ++k) {
    *newton_iterations = k + 1;
    for (int i = 0; i < 3; ++i) {
      stage = x + Z->col(i);
      system.Derivative(t + radau5::kC[i] * h, stage, &stage_rate);
      ++stats->rhs_evaluations;
      F.col(i) = stage_rate;
    }
    if (!AllFinite(F)) break;
    // Newton residual −G(Z) = −Z + h (A ⊗ I) F(Z).
    for (int i = 0; i < 3; ++i) {
      Vec r = -Z->col(i);
      for (int m = 0; m < 3; ++m) r += (h * radau5::kA[i][m]) * F.col(m);
      residual.template segment<N>(i * N) = r;
    }
    newton_lu.SolveInPlace(residual);
    double sum = 0.0;
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < N; ++j) {
        const double r = Value(residual(i * N + j)) / scale(j);
        sum += r * r;
      }
    }
    const double norm = std::sqrt(sum / (3 * N));
    double rate = -1.0;
    if (k > 0) {
      rate = norm / norm_old;
      if (rate >= 1.0 || std::pow(rate, kMaxNewton - k) / (1.0 - rate) * norm > newton_tol) break;
    }
    for (int i = 0; i < 3; ++i) Z->col(i) += residual.template segment<N>(i * N);
    if (norm == 0.0 || (rate >= 0.0 && rate / (1.0 - rate) * norm < newton_tol)) {
      converged = true;
      break;
    }
    norm_old = norm;
  }
  if (!converged) return StepOutcome::kFailed;

  // Error estimate.
  Eigen::Matrix<double, N, N> e_matrix = -jac;
  e_matrix.diagonal().array() += radau5::kGamma / h;
  FixedLU<N> e_lu;
  ++stats->lu_decompositions;
  if (!e_lu.Factor(e_matrix)) return StepOutcome::kFailed;
  Eigen::Matrix<double, N, 1> ze;
  for (int i = 0; i < N; ++i) {
    double s = 0.0;
    for (int m = 0; m < 3; ++m) s += radau5::kE[m] * Value((*Z)(i, m));
    ze(i) = s / h;
  }
  Eigen::Matrix<double, N, 1> err;
  for (int i = 0; i < N; ++i) err(i) = Value(fx(i)) + ze(i);
  e_lu.SolveInPlace(err);
  VecD err_scale;
  for (int i = 0; i < N; ++i) {
    err_scale(i) = options_.atol +
                   options_.rtol * std::max(std::abs(Value(x(i))), std::abs(Value(x(i) + (*Z)(i, 2))));
  }
  double en = internal::ScaledRmsNorm<double, N>(err, err_scale);
  if (en > 1.0) {
    // Hairer's second estimate, which damps the stiff components.
    Eigen::Matrix<T, N, 1> xe = x;
    for (int i = 0; i < N; ++i) AddToValue(xe(i), err(i));
    Vec fe;
    system.Derivative(t, xe, &fe);
    ++stats->rhs_evaluations;
    for (int i = 0; i < N; ++i) err(i) = Value(fe(i)) + ze(i);
    if (err.allFinite()) {
      e_lu.SolveInPlace(err);
      en = internal::ScaledRmsNorm<double, N>(err, err_scale);
    }
  }
  *error_norm = std::isfinite(en) ? en : std::numeric_limits<double>::infinity();
  return *error_norm <= 1.0 ? StepOutcome::kAccepted : StepOutcome::kRejected;
}

template <typename T, int N>
template <typename System, typename Event>
AdvanceResult Radau5Integrator<T, N>::Advance(const System& system, double t_a, double t_b, int mode, Vec* x,
                                              DenseSolution<T, N>* solution, SolverStats* stats,
                                              const Event& event) {
  constexpr int kMaxNewton = 6;
  static const Eigen::Matrix3d kDense = radau5::DenseOutputMatrix();
  AdvanceResult result;
  double t = t_a;
  const double eps = std::numeric_limits<double>::epsilon();
  Vec fx;
  system.Derivative(t, *x, &fx);
  ++stats->rhs_evaluations;
  if (!AllFinite(fx)) {
    result.status = SolverStatus::kDiverged;
    result.t = t;
    result.message = "non-finite state derivative";
    return result;
  }

  double h = h_next_;
  if (!(h > 0.0)) {
    // Initial step (Hairer–Wanner I, Sec. II.4), for an error estimate of order 3.
    VecD scale;
    for (int i = 0; i < N; ++i) scale(i) = options_.atol + options_.rtol * std::abs(Value((*x)(i)));
    const double d0 = internal::ScaledRmsNorm<T, N>(*x, scale);
    const double d1 = internal::ScaledRmsNorm<T, N>(fx, scale);
    double h0 = (d0 < 1e-5 || d1 < 1e-5) ? 1e-6 : 0.01 * d0 / d1;
    h0 = std::min(h0, t_b - t_a);
    Vec x1 = *x + h0 * fx;
    Vec f1;
    system.Derivative(t + h0, x1, &f1);
    ++stats->rhs_evaluations;
    const double d2 = internal::ScaledRmsNorm<T, N>(Vec(f1 - fx), scale) / h0;
    double h1 = (d1 <= 1e-15 && d2 <= 1e-15) ? std::max(1e-6, h0 * 1e-3)
                                             : std::pow(0.01 / std::max(d1, d2), 0.25);
    if (!std::isfinite(h1)) h1 = 1e-6;
    h = std::min(100.0 * h0, h1);
  }

  double g_old = event(t, *x);
  double h_old = -1.0;
  double err_old = -1.0;
  bool have_previous = false;
  Eigen::Matrix<T, N, 3> previous_coeff;  // p_1..p_3 of the last accepted step
  double previous_h = 0.0;
  bool rejected = false;

  Eigen::Matrix<T, N, 3> Z;
  while (t < t_b) {
    if (stats->accepted_steps + stats->rejected_steps >= options_.max_steps) {
      result.status = SolverStatus::kMaxSteps;
      result.t = t;
      result.message = "step budget of " + std::to_string(options_.max_steps) + " steps spent";
      return result;
    }
    const double remaining = t_b - t;
    double h_step = options_.radau_fixed_step > 0.0 ? options_.radau_fixed_step : h;
    if (options_.radau_fixed_step > 0.0) {
      const long n = std::max(1L, static_cast<long>(std::ceil(remaining / h_step - 1e-9)));
      h_step = remaining / n;
    }
    if (h_step * 1.1 >= remaining) {
      h_step = remaining;
    } else if (h_step * 2.0 > remaining) {
      h_step = 0.5 * remaining;
    }
    if (h_step < 16.0 * eps * std::max(1.0, std::abs(t))) {
      result.status = SolverStatus::kDiverged;
      result.t = t;
      result.message = "step size underflow (h = " + std::to_string(h_step) + " s)";
      return result;
    }

    if (have_previous) {
      // Start Newton from the previous collocation polynomial, extrapolated.
      for (int i = 0; i < 3; ++i) {
        const double theta = 1.0 + radau5::kC[i] * h_step / previous_h;
        Vec u = Vec::Zero();
        Vec u1 = Vec::Zero();
        for (int k = 2; k >= 0; --k) {
          u = (u + previous_coeff.col(k)) * theta;
          u1 += previous_coeff.col(k);
        }
        Z.col(i) = u - u1;
      }
    } else {
      Z.setZero();
    }

    double error_norm = 0.0;
    int newton_iterations = kMaxNewton;
    const StepOutcome outcome =
        DoStep(system, t, *x, fx, h_step, &Z, &error_norm, &newton_iterations, stats);
    if (outcome == StepOutcome::kFailed) {
      ++stats->rejected_steps;
      if (options_.radau_fixed_step > 0.0) {
        result.status = SolverStatus::kDiverged;
        result.t = t;
        result.message = "Newton iteration failed at the fixed step size";
        return result;
      }
      h = 0.5 * h_step;
      rejected = true;
      have_previous = false;
      continue;
    }
    const double safety = 0.9 * (2 * kMaxNewton + 1) / (2 * kMaxNewton + newton_iterations);
    if (outcome == StepOutcome::kRejected && options_.radau_fixed_step <= 0.0) {
      ++stats->rejected_steps;
      h = h_step * std::max(0.2, safety * std::pow(error_norm, -0.25));
      rejected = true;
      continue;
    }

    // Accepted.
    const Vec x_new = *x + Z.col(2);
    if (!internal::WithinBound<T, N>(x_new, options_.divergence_bound)) {
      result.status = SolverStatus::kDiverged;
      result.t = t;
      result.message = AllFinite(x_new) ? "state magnitude exceeded " + std::to_string(options_.divergence_bound)
                                        : "non-finite state";
      return result;
    }
    const bool last = (h_step == remaining);
    Segment<T, N> seg;
    seg.t0 = t;
    seg.h = h_step;
    seg.t_end = last ? t_b : t + h_step;
    seg.mode = mode;
    seg.coeff.col(0) = *x;
    for (int k = 0; k < 3; ++k) {
      Vec p = Vec::Zero();
      for (int i = 0; i < 3; ++i) p += kDense(k, i) * Z.col(i);
      seg.coeff.col(k + 1) = p;
    }
    ++stats->accepted_steps;

    // Gustafsson predictive control.
    double multiplier = 1.0;
    if (h_old > 0.0 && err_old > 0.0 && error_norm > 0.0) {
      multiplier = h_step / h_old * std::pow(err_old / error_norm, 0.25);
    }
    double factor = error_norm > 0.0 ? std::min(1.0, multiplier) * std::pow(error_norm, -0.25) : 10.0;
    factor = std::min(10.0, safety * factor);
    if (rejected) factor = std::min(1.0, factor);
    h_old = h_step;
    err_old = std::max(error_norm, 1e-10);
    rejected = false;
    // A step shortened to meet t_b says little about the natural step size.
    h = (h_step < h) ? std::max(h, h_step * factor) : h_step * factor;
    h_next_ = h;

    const double g_new = event(seg.t_end, x_new);
    if (g_old <= 0.0 && g_new > 0.0) {
      const auto g = [&](double tau) { return event(tau, seg.Evaluate(tau)); };
      const double t_root = internal::LocateRoot(g, seg.t0, g_old, seg.t_end, g_new);
      seg.t_end = t_root;
      *x = seg.Evaluate(t_root);
      solution->segments.push_back(seg);
      result.event = true;
      result.t = t_root;
      return result;
    }
    g_old = g_new;
    solution->segments.push_back(seg);

    previous_coeff = seg.coeff.template rightCols<3>();
    previous_h = h_step;
    have_previous = true;
    t = seg.t_end;
    *x = x_new;
    system.Derivative(t, *x, &fx);
    ++stats->rhs_evaluations;
  }
  result.t = t_b;
  return result;
}

template <typename T, int N>
template <typename System, typename Event>
AdvanceResult Rk4Integrator<T, N>::Advance(const System& system, double t_a, double t_b, int mode, Vec* x,
                                           DenseSolution<T, N>* solution, SolverStats* stats,
                                           const Event& event) {
  AdvanceResult result;
  const double length = t_b - t_a;
  const long n = std::max(1L, static_cast<long>(std::ceil(length / options_.rk4_step - 1e-9)));
  const double h = length / n;
  Vec k1, k2, k3, k4;
  system.Derivative(t_a, *x, &k1);
  ++stats->rhs_evaluations;
  double g_old = event(t_a, *x);
  for (long s = 0; s < n; ++s) {
    if (stats->accepted_steps >= options_.max_steps) {
      result.status = SolverStatus::kMaxSteps;
      result.t = t_a + s * h;
      result.message = "step budget of " + std::to_string(options_.max_steps) + " steps spent";
      return result;
    }
    const double t = t_a + s * h;
    const double t_next = (s + 1 == n) ? t_b : t_a + (s + 1) * h;
    system.Derivative(t + 0.5 * h, Vec(*x + 0.5 * h * k1), &k2);
    system.Derivative(t + 0.5 * h, Vec(*x + 0.5 * h * k2), &k3);
    system.Derivative(t_next, Vec(*x + h * k3), &k4);
    const Vec x_new = *x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    Vec f_new;
    system.Derivative(t_next, x_new, &f_new);
    stats->rhs_evaluations += 4;
    ++stats->accepted_steps;
    if (!internal::WithinBound<T, N>(x_new, options_.divergence_bound)) {
      result.status = SolverStatus::kDiverged;
      result.t = t;
      result.message = AllFinite(x_new) ? "state magnitude exceeded " + std::to_string(options_.divergence_bound)
                                        : "non-finite state";
      return result;
    }
    Segment<T, N> seg;
    seg.t0 = t;
    seg.h = h;
    seg.t_end = t_next;
    seg.mode = mode;
    // Cubic Hermite through (x, f) at both ends.
    seg.coeff.col(0) = *x;
    seg.coeff.col(1) = h * k1;
    seg.coeff.col(2) = 3.0 * (x_new - *x) - h * (2.0 * k1 + f_new);
    seg.coeff.col(3) = 2.0 * (*x - x_new) + h * (k1 + f_new);
    const double g_new = event(t_next, x_new);
    if (g_old <= 0.0 && g_new > 0.0) {
      const auto g = [&](double tau) { return event(tau, seg.Evaluate(tau)); };
      const double t_root = internal::LocateRoot(g, t, g_old, t_next, g_new);
      seg.t_end = t_root;
      *x = seg.Evaluate(t_root);
      solution->segments.push_back(seg);
      result.event = true;
      result.t = t_root;
      return result;
    }
    g_old = g_new;
    solution->segments.push_back(seg);
    *x = x_new;
    k1 = f_new;
  }
  result.t = t_b;
  return result;
}

}  // namespace scaratune
