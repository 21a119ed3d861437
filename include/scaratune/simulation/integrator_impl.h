// The bodies of integrator.h (read that header first: it is the manual).
//
// One Radau IIA (5) step, as Advance() takes it, each step a function below
// citing E. Hairer, G. Wanner, "Solving ODEs II", 2nd ed., Sec. IV.8 and the
// RADAU5 code that goes with it ("HW" below; equation numbers (8.x) of that
// section where we could check them, else the paragraph's title):
//   1. ClampStep          h fitted to the interval's end; underflow check.
//   2. RefreshJacobian    J = ∂f/∂x at (t, x) unless it is kept (RADAU5's
//      RefreshLu          reuse rules: J while the last Newton rate was ≤ THET,
//                         the LUs of E1 = (γ/h) I − J and E2 = ((α + iβ)/h) I − J
//                         while h is unchanged; HW "The linear system").
//   3. PredictStages      Newton's starting point from the last accepted step's
//                         collocation polynomial (HW "Starting values").
//   4. SolveStages        simplified Newton (8.4) on the transformed system
//                         W = (T^{-1} ⊗ I) Z, and its stopping criterion (8.10)
//                         (the rate θ and the error predicted after the
//                         remaining iterations).
//   5. EstimateError      the embedded estimate and, if it fails, the second
//                         one that damps stiff components (HW "Step size
//                         selection", RADAU5's ESTRAD).
//   6. StageSensitivities Jet runs only: the forward sensitivities of the
//                         accepted collocation solution (ours, not RADAU5's).
//   7. DenseSegment       the collocation polynomial as this step's segment.
//   8. ControlStepSize    Gustafsson's predictive controller (HW "Step size
//                         selection"; RADAU5's PRED = 1) and the reuse rules
//                         for the next step.
//   9. internal::AppendSegment  events: the step is cut at a root of the event
//                         function (shared with Rk4Integrator).
// A rejected try (Newton failure, error > 1) goes back to 1 from the same
// (t, x) with a smaller h (Retry).
//
// Glossary of RADAU5's names kept here:
//   NIT = kMaxNewton   Newton iterations allowed per try (7).
//   THET = kThet       a step whose Newton rate θ was below it keeps J (0.001).
//   FNEWT = fnewt      the Newton tolerance κ·Tol of (8.10), max(10 eps/rtol,
//                      min(0.03, √rtol)).
//   DYNO = dyno        scaled RMS norm of the Newton increment ΔW^k.
//   THETA = theta      θ_k = ‖ΔW^k‖ / ‖ΔW^{k−1}‖ (from the third iterate on the
//                      geometric mean of the last two), the contraction rate.
//   THQ, THQOLD        the last two ratios behind θ.
//   FACCON = faccon    η = θ/(1 − θ), carried into the next step's first test.
//   DYTH = dyth        η ‖ΔW^k‖ θ^(NIT−1−k) / FNEWT: the error predicted after
//                      the remaining iterations, relative to FNEWT; ≥ 1 fails.
//   QNEWT = qnewt      DYTH clamped to [1e-4, 20]: the step factor after such a
//                      failure, 0.8 QNEWT^(−1/(4 + NIT − 1 − k)).
//   FAC1, ALPHN, BETAN γ/h, α/h, β/h (γ, α ± iβ the eigenvalues of A^{-1}).
//   E1, E2 = e1_, e2_  the real and complex N×N Newton matrices above.
//   HACC, ERRACC       h_old, err_old: Gustafsson's previous step and error.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "scaratune/core/linear_solve.h"
#include "scaratune/core/scalar.h"

// The steps below were one body: forced inline, they compile back into one
// (GCC's unit-growth limits would leave them out of line in a large
// translation unit, ~12 % slower per double step). Cold paths and the
// Newton iteration (SolveStages) stay calls, as they were.
#if defined(__GNUC__)
#define SCARATUNE_STEP_INLINE inline __attribute__((always_inline))
#else
#define SCARATUNE_STEP_INLINE inline
#endif

namespace scaratune {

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

// Illinois (modified regula falsi) for a sign change of g on [a, b] (a < b):
// g(b) != 0 and g(a) zero or of the other sign. Returns a point of the final
// bracket, within 4 eps max(1, |b|) of the sign change, at which g has the sign
// of g(b): for g(a) <= 0 < g(b) (an event, a first crossing) the first point
// found past the root. g(b) == 0 returns b. Shared by the integrators' event
// location and the metrics' crossing times.
template <typename G>
double LocateRoot(const G& g, double a, double ga, double b, double gb) {
  if (gb == 0.0) return b;
  const bool b_positive = gb > 0.0;
  int side = 0;
  for (int it = 0; it < 100 && b - a > 4 * std::numeric_limits<double>::epsilon() * std::max(1.0, std::abs(b)); ++it) {
    double c = (a * gb - b * ga) / (gb - ga);
    // A secant point on the bracket's end (g(a) == 0 exactly) would stall it.
    if (!(c > a && c < b)) c = 0.5 * (a + b);
    const double gc = g(c);
    if (gc != 0.0 && (gc > 0.0) == b_positive) {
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

// A run stopped early at t, for `status` and why.
inline AdvanceResult Stopped(SolverStatus status, double t, std::string message) {
  AdvanceResult result;
  result.status = status;
  result.t = t;
  result.message = std::move(message);
  return result;
}

// The budget of `max_steps` steps is spent.
inline AdvanceResult StepBudgetSpent(double t, long max_steps) {
  return Stopped(SolverStatus::kMaxSteps, t, "step budget of " + std::to_string(max_steps) + " steps spent");
}

// False, with *result set for the step that started at t, if x_new is not
// finite or leaves the divergence bound.
template <typename T, int N>
SCARATUNE_STEP_INLINE bool StateAcceptable(const Eigen::Matrix<T, N, 1>& x_new, double bound, double t, AdvanceResult* result) {
  if (WithinBound<T, N>(x_new, bound)) return true;
  *result = AllFinite(x_new) ? Stopped(SolverStatus::kBoundExceeded, t, "state magnitude exceeded " + std::to_string(bound))
                             : Stopped(SolverStatus::kNonFiniteState, t, "non-finite state");
  return false;
}

// Events: appends the accepted step's segment *seg (which ends at x_new), unless
// the event function rises through zero on it (from *g_old at its start). Then
// the segment is cut at the root (LocateRoot), *x is set there, result->event
// and result->t say so, and it returns true. Else *g_old becomes g at its end.
template <typename T, int N, typename Event>
SCARATUNE_STEP_INLINE bool AppendSegment(Segment<T, N>* seg, const Eigen::Matrix<T, N, 1>& x_new, const Event& event, double* g_old,
                   Eigen::Matrix<T, N, 1>* x, DenseSolution<T, N>* solution, AdvanceResult* result) {
  const double g_new = event(seg->t_end, x_new);
  if (*g_old <= 0.0 && g_new > 0.0) {
    const auto g = [&](double tau) { return event(tau, seg->Evaluate(tau)); };
    const double t_root = LocateRoot(g, seg->t0, *g_old, seg->t_end, g_new);
    seg->t_end = t_root;
    *x = seg->Evaluate(t_root);
    solution->segments.push_back(*seg);
    result->event = true;
    result->t = t_root;
    return true;
  }
  *g_old = g_new;
  solution->segments.push_back(*seg);
  return false;
}

template <typename System, int N, typename = void>
struct HasValueDerivative : std::false_type {};
template <typename System, int N>
struct HasValueDerivative<System, N,
                          std::void_t<decltype(std::declval<const System&>().ValueDerivative(
                              0.0, std::declval<const Eigen::Matrix<double, N, 1>&>(),
                              std::declval<Eigen::Matrix<double, N, 1>*>()))>> : std::true_type {};
template <typename System, int N, typename = void>
struct DerivativeTakesDouble : std::false_type {};
template <typename System, int N>
struct DerivativeTakesDouble<System, N,
                             std::void_t<decltype(std::declval<const System&>().Derivative(
                                 0.0, std::declval<const Eigen::Matrix<double, N, 1>&>(),
                                 std::declval<Eigen::Matrix<double, N, 1>*>()))>> : std::true_type {};
template <typename System, int N, typename = void>
struct HasValueJacobian : std::false_type {};
template <typename System, int N>
struct HasValueJacobian<System, N,
                        std::void_t<decltype(std::declval<const System&>().ValueJacobian(
                            0.0, std::declval<const Eigen::Matrix<double, N, 1>&>(),
                            std::declval<Eigen::Matrix<double, N, N>*>()))>> : std::true_type {};

template <typename System, int N, typename T, typename = void>
struct HasParameterDerivative : std::false_type {};
template <typename System, int N, typename T>
struct HasParameterDerivative<System, N, T,
                              std::void_t<decltype(std::declval<const System&>().ParameterDerivative(
                                  0.0, std::declval<const Eigen::Matrix<double, N, 1>&>(),
                                  std::declval<Eigen::Matrix<T, N, 1>*>()))>> : std::true_type {};

// A system may declare `static constexpr int kPositionStates = m` (N = 2m)
// when x = (q, v) with q' = v exactly, in every mode and for every parameter
// (RADAU5's IWORK(9) = M1 = m, IWORK(10) = M2 = m structure): the Jet run then
// eliminates the position stages from its sensitivity system (3m unknowns
// instead of 3N). 0 = no such structure.
template <typename System, typename = void>
struct PositionStates : std::integral_constant<int, 0> {};
template <typename System>
struct PositionStates<System, std::void_t<decltype(System::kPositionStates)>>
    : std::integral_constant<int, System::kPositionStates> {};

template <typename System, int N>
constexpr bool kHasValues = HasValueDerivative<System, N>::value || DerivativeTakesDouble<System, N>::value;

template <typename System, int N>
void EvaluateValues(const System& system, double t, const Eigen::Matrix<double, N, 1>& x,
                    Eigen::Matrix<double, N, 1>* dx) {
  if constexpr (HasValueDerivative<System, N>::value) {
    system.ValueDerivative(t, x, dx);
  } else {
    system.Derivative(t, x, dx);
  }
}

// f at (t, x) in the Newton iteration's scalar S: on values (S = double) the
// system's ValueDerivative if it has one, else its Derivative in S.
template <typename S, int N, typename System>
SCARATUNE_STEP_INLINE void EvaluateIn(const System& system, double t, const Eigen::Matrix<S, N, 1>& x, Eigen::Matrix<S, N, 1>* dx) {
  if constexpr (std::is_same_v<S, double>) {
    EvaluateValues<System, N>(system, t, x, dx);
  } else {
    system.Derivative(t, x, dx);
  }
}

// x in S: its values if S = double, else x itself.
template <typename S, typename T, int N>
SCARATUNE_STEP_INLINE Eigen::Matrix<S, N, 1> InScalar(const Eigen::Matrix<T, N, 1>& x) {
  Eigen::Matrix<S, N, 1> out;
  for (int i = 0; i < N; ++i) {
    if constexpr (std::is_same_v<S, double>) {
      out(i) = Value(x(i));
    } else {
      out(i) = x(i);
    }
  }
  return out;
}

// J = ∂f/∂x on values at (t, x), where fx = f(t, x): on values (X = double) the
// system's ValueJacobian if it has one, else forward differences of f in X
// (the value parts of X's derivatives), column j with
// δ_j = √eps max(|x_j|, 1e3 scale_j).
template <typename X, int N, typename System>
SCARATUNE_STEP_INLINE void StateJacobian(const System& system, double t, const Eigen::Matrix<X, N, 1>& x, const Eigen::Matrix<X, N, 1>& fx,
                   const Eigen::Matrix<double, N, 1>& scale, Eigen::Matrix<double, N, N>* jac, SolverStats* stats) {
  if constexpr (std::is_same_v<X, double> && HasValueJacobian<System, N>::value) {
    (void)fx;
    (void)scale;
    system.ValueJacobian(t, x, jac);
  } else {
    const double sqrt_eps = std::sqrt(std::numeric_limits<double>::epsilon());
    Eigen::Matrix<X, N, 1> xp = x, fp;
    for (int j = 0; j < N; ++j) {
      const double delta = sqrt_eps * std::max(std::abs(Value(x(j))), scale(j) * 1e3);
      AddToValue(xp(j), delta);
      EvaluateIn<X, N>(system, t, xp, &fp);
      ++stats->rhs_evaluations;
      for (int i = 0; i < N; ++i) (*jac)(i, j) = (Value(fp(i)) - Value(fx(i))) / delta;
      xp(j) = x(j);
    }
  }
  ++stats->jacobian_evaluations;
}

// At a stage point xj (values): f with its derivative parts ∂f/∂p
// (ParameterDerivative, else Derivative at xj lifted to T), and ∂f/∂x on values.
template <typename T, int N, typename System>
void StageTerms(const System& system, double tj, const Eigen::Matrix<double, N, 1>& xj,
                const Eigen::Matrix<double, N, 1>& scale, Eigen::Matrix<T, N, 1>* fj,
                Eigen::Matrix<double, N, N>* jac, SolverStats* stats) {
  if constexpr (HasParameterDerivative<System, N, T>::value) {
    system.ParameterDerivative(tj, xj, fj);
  } else {
    system.Derivative(tj, xj.template cast<T>().eval(), fj);
  }
  Eigen::Matrix<double, N, 1> fv;
  for (int i = 0; i < N; ++i) fv(i) = Value((*fj)(i));
  StateJacobian<double, N>(system, tj, xj, fv, scale, jac, stats);
}

// The error scale atol + rtol |x_i| of the values of x.
template <typename S, int N>
SCARATUNE_STEP_INLINE Eigen::Matrix<double, N, 1> ErrorScale(const Eigen::Matrix<S, N, 1>& x, double atol, double rtol) {
  Eigen::Matrix<double, N, 1> scale;
  for (int i = 0; i < N; ++i) scale(i) = atol + rtol * std::abs(Value(x(i)));
  return scale;
}

}  // namespace internal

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
// A^{-1} = T Λ T^{-1}, Λ = [[γ, 0, 0], [0, α, −β], [0, β, α]] (RADAU5's T and TI).
// With W = (T^{-1} ⊗ I) Z the simplified Newton matrix of the 3N stage system
// splits into (γ/h) I − J (real) and ((α + iβ)/h) I − J (complex).
inline const double kAlpha = (12.0 - std::cbrt(81.0) + std::cbrt(9.0)) / 60.0 /
                             (std::pow((12.0 - std::cbrt(81.0) + std::cbrt(9.0)) / 60.0, 2) +
                              std::pow((std::cbrt(81.0) + std::cbrt(9.0)) * std::sqrt(3.0) / 60.0, 2));
inline const double kBeta = (std::cbrt(81.0) + std::cbrt(9.0)) * std::sqrt(3.0) / 60.0 /
                            (std::pow((12.0 - std::cbrt(81.0) + std::cbrt(9.0)) / 60.0, 2) +
                             std::pow((std::cbrt(81.0) + std::cbrt(9.0)) * std::sqrt(3.0) / 60.0, 2));
inline constexpr double kT[3][3] = {
    {9.1232394870892942792e-02, -0.14125529502095420843, -3.0029194105147424492e-02},
    {0.24171793270710701896, 0.20412935229379993199, 0.38294211275726193779},
    {0.96604818261509293619, 1.0, 0.0}};
inline constexpr double kTI[3][3] = {
    {4.3255798900631553510, 0.33919925181580986954, 0.54177053993587487119},
    {-4.1787185915519047273, -0.32768282076106238708, 0.47662355450055045196},
    {-0.50287263494578687595, 2.5719269498556054292, -0.59603920482822492497}};

// Collocation polynomial u(θ) = Σ_{k=1..3} p_k θ^k with u(c_i) = Z_i:
// p = V^{-1} Z, V_ik = c_i^k. Returns V^{-1}.
Eigen::Matrix3d DenseOutputMatrix();
}  // namespace radau5


// ---------------------------------------------------------------------------
// Radau5Integrator: Advance() and its steps, in the order it takes them.

// The steps of one interval. With values available the Newton iteration runs
// in double; for a Jet T the derivative parts then follow from the linear
// sensitivity equations of the accepted step, so the value parts (and the step
// sequence) are exactly those of a double run.
template <typename T, int N>
template <typename System, typename Event>
AdvanceResult Radau5Integrator<T, N>::Advance(const System& system, double t_a, double t_b, int mode, Vec* x,
                                              DenseSolution<T, N>* solution, SolverStats* stats,
                                              const Event& event) {
  using S = std::conditional_t<internal::kHasValues<System, N>, double, T>;  // scalar of the Newton iteration
  using VecS = Eigen::Matrix<S, N, 1>;
  const auto eval_s = [&system](double tt, const VecS& xx, VecS* dd) { internal::EvaluateIn<S, N>(system, tt, xx, dd); };

  AdvanceResult result;
  StepState<S> s;
  s.t = t_a;
  s.xs = internal::InScalar<S>(*x);
  eval_s(s.t, s.xs, &s.fx);
  ++stats->rhs_evaluations;
  if (!AllFinite(s.fx)) return internal::Stopped(SolverStatus::kNonFiniteState, s.t, "non-finite state derivative");
  s.h = h_next_ > 0.0 ? h_next_ : InitialStepSize(system, t_a, t_b, s, stats);
  s.g_old = event(s.t, *x);

  Eigen::Matrix<T, N, 3> Z;
  Eigen::Matrix<S, N, 3> Zs;
  while (s.t < t_b) {
    if (stats->accepted_steps + stats->rejected_steps >= options_.max_steps) {
      return internal::StepBudgetSpent(s.t, options_.max_steps);
    }
    double h_step = 0.0;
    if (!ClampStep(s.t, t_b, s.h, &h_step, &result)) return result;
    const VecD scale = internal::ErrorScale<S, N>(s.xs, options_.atol, options_.rtol);
    RefreshJacobian(system, scale, &s, stats);
    const bool factored = RefreshLu(h_step, &s, stats);
    PredictStages(s, h_step, &Zs);

    s.newton.fresh_jacobian = s.jac_fresh;
    if (!(factored && SolveStages<S>(eval_s, s.t, s.xs, h_step, scale, &Zs, &s.newton, stats))) {
      ++stats->rejected_steps;
      if (options_.radau_fixed_step > 0.0) {
        return internal::Stopped(SolverStatus::kNewtonFailure, s.t, "Newton iteration failed at the fixed step size");
      }
      Retry((factored ? s.newton.h_factor : 0.5) * h_step, &s);
      s.have_previous = false;
      continue;
    }

    const double error_norm = EstimateError(system, s, Zs, h_step, stats);
    if (error_norm > 1.0 && options_.radau_fixed_step <= 0.0) {
      ++stats->rejected_steps;
      Retry(h_step * std::max(0.2, NewtonSafety(s.newton.iterations) / std::sqrt(std::sqrt(error_norm))), &s);
      continue;
    }

    if (!StageSensitivities(system, s, h_step, *x, Zs, scale, &Z, stats)) {
      return internal::Stopped(SolverStatus::kSingularSensitivity, s.t, "singular sensitivity matrix");
    }
    const Vec x_new = *x + Z.col(2);
    if (!internal::StateAcceptable<T, N>(x_new, options_.divergence_bound, s.t, &result)) return result;
    const bool last = (h_step == t_b - s.t);
    Segment<T, N> seg = DenseSegment(s.t, h_step, last ? t_b : s.t + h_step, mode, *x, Z);
    ++stats->accepted_steps;
    ControlStepSize(error_norm, h_step, &s);
    h_next_ = s.h;

    if (internal::AppendSegment(&seg, x_new, event, &s.g_old, x, solution, &result)) return result;
    for (int k = 0; k < 3; ++k) s.previous_coeff.col(k) = internal::InScalar<S>(Vec(seg.coeff.col(k + 1)));
    s.previous_h = h_step;
    s.have_previous = true;
    s.t = seg.t_end;
    *x = x_new;
    s.xs = internal::InScalar<S>(*x);
    eval_s(s.t, s.xs, &s.fx);
    ++stats->rhs_evaluations;
  }
  result.t = t_b;
  return result;
}

// The first step of a run (Hairer, Nørsett, Wanner, "Solving ODEs I", Sec. II.4,
// for an error estimate of order 3): h0 from |x| / |f|, one explicit Euler
// step to estimate |f'|, h1 from it; the smaller of 100 h0 and h1.
template <typename T, int N>
template <typename S, typename System>
SCARATUNE_STEP_INLINE double Radau5Integrator<T, N>::InitialStepSize(const System& system, double t_a, double t_b, const StepState<S>& s,
                                               SolverStats* stats) const {
  using VecS = Eigen::Matrix<S, N, 1>;
  const VecD scale = internal::ErrorScale<S, N>(s.xs, options_.atol, options_.rtol);
  const double d0 = internal::ScaledRmsNorm<S, N>(s.xs, scale);
  const double d1 = internal::ScaledRmsNorm<S, N>(s.fx, scale);
  double h0 = (d0 < 1e-5 || d1 < 1e-5) ? 1e-6 : 0.01 * d0 / d1;
  h0 = std::min(h0, t_b - t_a);
  const VecS x1 = s.xs + h0 * s.fx;
  VecS f1;
  internal::EvaluateIn<S, N>(system, s.t + h0, x1, &f1);
  ++stats->rhs_evaluations;
  const double d2 = internal::ScaledRmsNorm<S, N>(VecS(f1 - s.fx), scale) / h0;
  double h1 = (d1 <= 1e-15 && d2 <= 1e-15) ? std::max(1e-6, h0 * 1e-3) : std::pow(0.01 / std::max(d1, d2), 0.25);
  if (!std::isfinite(h1)) h1 = 1e-6;
  return std::min(100.0 * h0, h1);
}

// Step 1. The step that the controller proposed (or the fixed step, spread
// evenly over the interval), stretched to the interval's end when within 10 %
// of it and halved when it would leave a sliver of less than h; h below
// 16 eps max(1, |t|) is an underflow (RADAU5 stops at 10 UROUND |t|).
template <typename T, int N>
SCARATUNE_STEP_INLINE bool Radau5Integrator<T, N>::ClampStep(double t, double t_b, double h, double* h_step, AdvanceResult* result) const {
  const double remaining = t_b - t;
  *h_step = options_.radau_fixed_step > 0.0 ? options_.radau_fixed_step : h;
  if (options_.radau_fixed_step > 0.0) {
    const long n = std::max(1L, static_cast<long>(std::ceil(remaining / *h_step - 1e-9)));
    *h_step = remaining / n;
  }
  if (*h_step * 1.1 >= remaining) {
    *h_step = remaining;
  } else if (*h_step * 2.0 > remaining) {
    *h_step = 0.5 * remaining;
  }
  if (*h_step < 16.0 * std::numeric_limits<double>::epsilon() * std::max(1.0, std::abs(t))) {
    *result = internal::Stopped(SolverStatus::kStepSizeUnderflow, t,
                                "step size underflow (h = " + std::to_string(*h_step) + " s)");
    return false;
  }
  return true;
}

// Step 2a. J at the step's start unless it is kept: RADAU5 keeps J after an
// accepted step whose Newton rate θ was ≤ THET and drops it after a rejected
// try with a J from an earlier step (ControlStepSize, Retry).
template <typename T, int N>
template <typename S, typename System>
SCARATUNE_STEP_INLINE void Radau5Integrator<T, N>::RefreshJacobian(const System& system, const VecD& scale, StepState<S>* s,
                                             SolverStats* stats) const {
  if (s->jac_valid) return;
  internal::StateJacobian<S, N>(system, s->t, s->xs, s->fx, scale, &s->jac, stats);
  s->jac_valid = s->jac_fresh = true;
  s->lu_valid = false;
}

// Step 2b. The simplified Newton matrix I − h A ⊗ J of (8.4), transformed by
// the eigenvectors T of A^{-1} (HW "The linear system"): E1 = (γ/h) I − J and
// E2 = ((α + iβ)/h) I − J, factored unless J and h are those of the last
// factorization. False if either is singular.
template <typename T, int N>
template <typename S>
SCARATUNE_STEP_INLINE bool Radau5Integrator<T, N>::RefreshLu(double h_step, StepState<S>* s, SolverStats* stats) {
  if (s->lu_valid && h_step == s->h_lu) return true;
  ++stats->lu_decompositions;
  MatD e1 = -s->jac;
  e1.diagonal().array() += radau5::kGamma / h_step;
  const bool factored = e1_.Factor(e1) && e2_.FactorShifted(s->jac, radau5::kAlpha / h_step, radau5::kBeta / h_step);
  s->lu_valid = factored;
  s->h_lu = h_step;
  return factored;
}

// Step 3. Newton's starting point (HW "Starting values for the Newton
// iteration"): the last accepted step's collocation polynomial u extrapolated
// to this step's stage times, Z_i = u(1 + c_i h / h_prev) − u(1) (Horner in θ);
// zero on the first step and after a Newton failure.
template <typename T, int N>
template <typename S>
SCARATUNE_STEP_INLINE void Radau5Integrator<T, N>::PredictStages(const StepState<S>& s, double h_step, Eigen::Matrix<S, N, 3>* Z) const {
  using VecS = Eigen::Matrix<S, N, 1>;
  if (!s.have_previous) {
    Z->setZero();
    return;
  }
  for (int i = 0; i < 3; ++i) {
    const double theta = 1.0 + radau5::kC[i] * h_step / s.previous_h;
    VecS u = VecS::Zero();
    VecS u1 = VecS::Zero();
    for (int k = 2; k >= 0; --k) {
      u = (u + s.previous_coeff.col(k)) * theta;
      u1 += s.previous_coeff.col(k);
    }
    Z->col(i) = u - u1;
  }
}

// Step 4. Simplified Newton (8.4) on the stage system (8.2a) in the variables
// W = (T^{-1} ⊗ I) Z, where it splits into one real system (E1) and one
// complex one (E2) per iteration. Stops (true) by the criterion (8.10),
// η ‖ΔW‖ ≤ FNEWT; fails (false, with the step factor in newton->h_factor) on a
// non-finite f, divergence, a predicted miss (the rate test) or after NIT
// iterations.
template <typename T, int N>
template <typename S, typename Eval>
bool Radau5Integrator<T, N>::SolveStages(const Eval& eval, double t, const Eigen::Matrix<S, N, 1>& x, double h,
                                         const VecD& scale, Eigen::Matrix<S, N, 3>* Z, Newton* newton,
                                         SolverStats* stats) const {
  using VecS = Eigen::Matrix<S, N, 1>;
  const double eps = std::numeric_limits<double>::epsilon();
  const double fnewt = std::max(10.0 * eps / options_.rtol, std::min(0.03, std::sqrt(options_.rtol)));
  const double fac1 = radau5::kGamma / h, alphn = radau5::kAlpha / h, betan = radau5::kBeta / h;
  Eigen::Matrix<S, N, 3> W;
  for (int i = 0; i < 3; ++i) {
    W.col(i) = radau5::kTI[i][0] * Z->col(0) + radau5::kTI[i][1] * Z->col(1) + radau5::kTI[i][2] * Z->col(2);
  }
  newton->faccon = std::pow(std::max(newton->faccon, eps), 0.8);
  newton->theta = kThet;
  newton->h_factor = 0.5;
  double dyno_old = 0.0, thq_old = 0.0;
  VecS stage, F[3], r1, r2, r3;
  for (int it = 1; it <= kMaxNewton; ++it) {
    newton->iterations = it;
    for (int i = 0; i < 3; ++i) {
      stage = x + Z->col(i);
      eval(t + radau5::kC[i] * h, stage, &F[i]);
    }
    stats->rhs_evaluations += 3;
    if (!AllFinite(F[0]) || !AllFinite(F[1]) || !AllFinite(F[2])) return false;
    // Transformed residual: (T^{-1} ⊗ I) F(Z) − (Λ/h ⊗ I) W.
    for (int j = 0; j < N; ++j) {
      const S a1 = radau5::kTI[0][0] * F[0](j) + radau5::kTI[0][1] * F[1](j) + radau5::kTI[0][2] * F[2](j);
      const S a2 = radau5::kTI[1][0] * F[0](j) + radau5::kTI[1][1] * F[1](j) + radau5::kTI[1][2] * F[2](j);
      const S a3 = radau5::kTI[2][0] * F[0](j) + radau5::kTI[2][1] * F[1](j) + radau5::kTI[2][2] * F[2](j);
      r1(j) = a1 - fac1 * W(j, 0);
      r2(j) = a2 - alphn * W(j, 1) + betan * W(j, 2);
      r3(j) = a3 - alphn * W(j, 2) - betan * W(j, 1);
    }
    e1_.SolveInPlace(r1);
    e2_.SolveInPlace(r2, r3);
    double sum = 0.0;
    for (int j = 0; j < N; ++j) {
      const double v1 = Value(r1(j)) / scale(j), v2 = Value(r2(j)) / scale(j), v3 = Value(r3(j)) / scale(j);
      sum += v1 * v1 + v2 * v2 + v3 * v3;
    }
    const double dyno = std::sqrt(sum / (3 * N));
    if (!std::isfinite(dyno)) return false;
    if (it >= 2) {
      // The rate test (HW "Stopping criterion"): θ ≥ 0.99 or DYTH ≥ 1 gives up now (in
      // this body: as a function of its own it made double runs ~10 % slower).
      const double thq = dyno / dyno_old;
      newton->theta = (it == 2) ? thq : std::sqrt(thq * thq_old);
      thq_old = thq;
      if (newton->theta < 0.99) {
        newton->faccon = newton->theta / (1.0 - newton->theta);
        double power = 1.0;  // θ^(NIT − 1 − it)
        for (int k = it; k < kMaxNewton - 1; ++k) power *= newton->theta;
        const double dyth = newton->faccon * dyno * power / fnewt;
        if (dyth >= 1.0) {
          const double qnewt = std::max(1e-4, std::min(20.0, dyth));
          newton->h_factor = 0.8 * std::pow(qnewt, -1.0 / (4.0 + kMaxNewton - 1 - it));
          return false;
        }
      } else {
        newton->h_factor = 0.5;
        return false;
      }
    }
    dyno_old = std::max(dyno, eps);
    W.col(0) += r1;
    W.col(1) += r2;
    W.col(2) += r3;
    for (int i = 0; i < 3; ++i) {
      Z->col(i) = radau5::kT[i][0] * W.col(0) + radau5::kT[i][1] * W.col(1) + radau5::kT[i][2] * W.col(2);
    }
    // A first iteration is accepted on the previous step's rate only with a
    // Jacobian computed at this step's start; with a kept one the rate is
    // measured first (its contraction may have changed since).
    if ((it >= 2 || newton->fresh_jacobian) && newton->faccon * dyno <= fnewt) return true;
  }
  newton->h_factor = 0.5;
  return false;
}

// Step 5 (HW "Step size selection", RADAU5's ESTRAD), on values:
//   err = E1^{-1} (f(t0, x0) + Σ e_i Z_i / h),
// scaled by atol + rtol max(|x0|, |x0 + Z_3|). Above 1, the second estimate
//   err = E1^{-1} (f(t0, x0 + err) + Σ e_i Z_i / h),
// which damps the stiff components, decides (if finite). A non-finite norm is
// infinite.
template <typename T, int N>
template <typename S, typename System>
SCARATUNE_STEP_INLINE double Radau5Integrator<T, N>::EstimateError(const System& system, const StepState<S>& s,
                                             const Eigen::Matrix<S, N, 3>& Z, double h_step,
                                             SolverStats* stats) const {
  using VecS = Eigen::Matrix<S, N, 1>;
  VecD ze, err;
  for (int i = 0; i < N; ++i) {
    double sum = 0.0;
    for (int m = 0; m < 3; ++m) sum += radau5::kE[m] * Value(Z(i, m));
    ze(i) = sum / h_step;
    err(i) = Value(s.fx(i)) + ze(i);
  }
  e1_.SolveInPlace(err);
  VecD err_scale;
  for (int i = 0; i < N; ++i) {
    err_scale(i) = options_.atol + options_.rtol * std::max(std::abs(Value(s.xs(i))), std::abs(Value(s.xs(i) + Z(i, 2))));
  }
  double error_norm = internal::ScaledRmsNorm<double, N>(err, err_scale);
  if (error_norm > 1.0) {
    // The second estimate.
    VecS xe = s.xs;
    for (int i = 0; i < N; ++i) AddToValue(xe(i), err(i));
    VecS fe;
    internal::EvaluateIn<S, N>(system, s.t, xe, &fe);
    ++stats->rhs_evaluations;
    for (int i = 0; i < N; ++i) err(i) = Value(fe(i)) + ze(i);
    if (err.allFinite()) {
      e1_.SolveInPlace(err);
      error_norm = internal::ScaledRmsNorm<double, N>(err, err_scale);
    }
  }
  if (!std::isfinite(error_norm)) error_norm = std::numeric_limits<double>::infinity();
  return error_norm;
}

// RADAU5's safety factor, lower after more Newton iterations:
// 0.9 (2 NIT + 1) / (2 NIT + iterations).
template <typename T, int N>
SCARATUNE_STEP_INLINE double Radau5Integrator<T, N>::NewtonSafety(int iterations) {
  return 0.9 * (2 * kMaxNewton + 1) / (2 * kMaxNewton + iterations);
}

// A rejected try: the same (t, x) again with step h; a J kept from an earlier
// step is dropped (a fresh one stays: the step size, not J, was at fault).
template <typename T, int N>
template <typename S>
SCARATUNE_STEP_INLINE void Radau5Integrator<T, N>::Retry(double h, StepState<S>* s) const {
  s->h = h;
  if (!s->jac_fresh) s->jac_valid = false;
  s->rejected = true;
}

// Step 6. For a Jet T, the derivative parts of the stages: the forward
// sensitivities of the collocation solution. Differentiating the stage
// equations Z_i = h Σ_j a_ij f(t + c_j h, x0 + Z_j) with respect to the
// parameters p at the converged values gives the linear system
//   Z_i' − h Σ_j a_ij J_j Z_j' = h Σ_j a_ij (J_j x0' + f_p,j),
// J_j = ∂f/∂x and f_p,j = ∂f/∂p at stage j, solved directly (all derivative
// components at once): the exact derivative of this step's discrete solution,
// not an iteration towards it. For double (or a Newton iteration in T) Z = Zs.
// False if the system's matrix is singular.
template <typename T, int N>
template <typename S, typename System>
SCARATUNE_STEP_INLINE bool Radau5Integrator<T, N>::StageSensitivities(const System& system, const StepState<S>& s, double h_step,
                                                const Vec& x0, const Eigen::Matrix<S, N, 3>& Zs, const VecD& scale,
                                                Eigen::Matrix<T, N, 3>* Z, SolverStats* stats) {
  if constexpr (std::is_same_v<S, double> && !std::is_same_v<T, double>) {
    stats->rhs_evaluations += 3;
    if constexpr (internal::PositionStates<System>::value > 0) {
      return PositionEliminatedSensitivities(system, s.t, h_step, x0, Zs, scale, Z, stats);
    } else {
      return FullStageSensitivities(system, s.t, h_step, x0, s.xs, Zs, scale, Z, stats);
    }
  } else {
    (void)system;
    (void)s;
    (void)h_step;
    (void)x0;
    (void)scale;
    (void)stats;
    *Z = Zs;
    return true;
  }
}

// Step 6, the generic system: 3N×3N, one LU (sensitivity_lu_).
template <typename T, int N>
template <typename System>
SCARATUNE_STEP_INLINE bool Radau5Integrator<T, N>::FullStageSensitivities(const System& system, double t, double h, const Vec& x0,
                                                    const VecD& x0v, const Eigen::Matrix<double, N, 3>& Zs,
                                                    const VecD& scale, Eigen::Matrix<T, N, 3>* Z,
                                                    SolverStats* stats) {
  constexpr int kN3 = 3 * N;
  Eigen::Matrix<double, kN3, kN3> k_mat;
  Eigen::Matrix<T, kN3, 1> rhs;
  Vec g[3];
  MatD stage_jac[3];
  for (int j = 0; j < 3; ++j) {
    const double tj = t + radau5::kC[j] * h;
    const VecD xj = x0v + Zs.col(j);
    Vec fj;
    internal::StageTerms<T, N>(system, tj, xj, scale, &fj, &stage_jac[j], stats);
    g[j] = stage_jac[j] * x0 + fj;  // derivative parts J_j x0' + f_p,j (values unused)
  }
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      k_mat.template block<N, N>(i * N, j * N) = (-h * radau5::kA[i][j]) * stage_jac[j];
    }
    rhs.template segment<N>(i * N) = h * (radau5::kA[i][0] * g[0] + radau5::kA[i][1] * g[1] + radau5::kA[i][2] * g[2]);
  }
  k_mat.diagonal().array() += 1.0;
  if (!sensitivity_lu_.Factor(k_mat)) return false;
  sensitivity_lu_.SolveInPlace(rhs);
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < N; ++j) {
      (*Z)(j, i) = rhs(i * N + j);
      (*Z)(j, i).a = Zs(j, i);
    }
  }
  return true;
}

// Step 7. The accepted step's segment: x0 and the collocation polynomial
// u(θ) = Σ_k p_k θ^k through the stages, p = V^{-1} Z (DenseOutputMatrix);
// RADAU5's CONTR5 holds the same cubic in Newton form.
template <typename T, int N>
SCARATUNE_STEP_INLINE Segment<T, N> Radau5Integrator<T, N>::DenseSegment(double t, double h_step, double t_end, int mode, const Vec& x0,
                                                   const Eigen::Matrix<T, N, 3>& Z) const {
  static const Eigen::Matrix3d kDense = radau5::DenseOutputMatrix();
  Segment<T, N> seg;
  seg.t0 = t;
  seg.h = h_step;
  seg.t_end = t_end;
  seg.mode = mode;
  seg.coeff.col(0) = x0;
  for (int k = 0; k < 3; ++k) {
    Vec p = Vec::Zero();
    for (int i = 0; i < 3; ++i) p += kDense(k, i) * Z.col(i);
    seg.coeff.col(k + 1) = p;
  }
  return seg;
}

// Step 8. After an accepted step: Gustafsson's predictive controller (HW "Step
// size selection"; RADAU5 with PRED = 1),
//   factor = safety min(1, (h/h_old) (err_old/err)^(1/4)) err^(−1/4) ≤ 8,
// at most 1 right after a rejection. A step shortened to meet the interval's
// end says little about the natural step size, so it does not shrink h. Then
// the reuse rules for the next step: J is dropped if Newton contracted slower
// than THET, and h (with the LUs) kept for a proposed increase of at most 20 %
// while J is kept (RADAU5's QUOT1 = 1, QUOT2 = 1.2).
template <typename T, int N>
template <typename S>
SCARATUNE_STEP_INLINE void Radau5Integrator<T, N>::ControlStepSize(double error_norm, double h_step, StepState<S>* s) const {
  double multiplier = 1.0;
  if (s->h_old > 0.0 && s->err_old > 0.0 && error_norm > 0.0) {
    multiplier = h_step / s->h_old * std::sqrt(std::sqrt(s->err_old / error_norm));
  }
  double factor = error_norm > 0.0 ? std::min(1.0, multiplier) / std::sqrt(std::sqrt(error_norm)) : 8.0;
  factor = std::min(8.0, NewtonSafety(s->newton.iterations) * factor);
  if (s->rejected) factor = std::min(1.0, factor);
  s->h_old = h_step;
  s->err_old = std::max(error_norm, 1e-10);
  s->rejected = false;
  s->h = (h_step < s->h) ? std::max(s->h, h_step * factor) : h_step * factor;

  s->jac_fresh = false;
  if (s->newton.theta > kThet) s->jac_valid = false;
  if (s->jac_valid && s->h >= h_step && s->h <= 1.2 * h_step) s->h = h_step;
}

// Step 6, the position-eliminated system. With x = (q, v), q' = v, the
// stage Jacobians J_j = [[0, I], [Aq_j, Av_j]] and ∂f/∂p = (0, fp_j), the
// position rows of the generic system (StageSensitivities) give
//   Zq_i' = h Σ_j a_ij (v0' + Zv_j'),
// and substituting them into the velocity rows leaves 3m unknowns:
//   Zv_i' − Σ_k (h a_ik Av_k + h² Σ_j a_ij a_jk Aq_j) Zv_k'
//       = h Σ_j a_ij (Aq_j (q0' + h c_j v0') + Av_j v0' + fp_j),
// using Σ_k a_jk = c_j. The derivative parts are held as P×m matrices (one
// column per component), so the algebra is on contiguous columns.
template <typename T, int N>
template <typename System>
bool Radau5Integrator<T, N>::PositionEliminatedSensitivities(const System& system, double t, double h,
                                                             const Vec& x0, const Eigen::Matrix<double, N, 3>& Zs,
                                                             const VecD& scale, Eigen::Matrix<T, N, 3>* Z,
                                                             SolverStats* stats) const {
  constexpr int m = internal::PositionStates<System>::value;
  static_assert(2 * m == N, "kPositionStates must be half the state size");
  constexpr int P = T::DIMENSION;
  constexpr int K = 3 * m;
  using Dm = Eigen::Matrix<double, P, m>;
  using Mm = Eigen::Matrix<double, m, m>;
  Dm dq0, dv0;
  VecD x0v;
  for (int i = 0; i < m; ++i) {
    dq0.col(i) = x0(i).v;
    dv0.col(i) = x0(m + i).v;
  }
  for (int i = 0; i < N; ++i) x0v(i) = Value(x0(i));
  Mm Aq[3], Av[3];
  Dm w[3];  // Aq_j (q0' + h c_j v0') + Av_j v0' + fp_j
  for (int j = 0; j < 3; ++j) {
    const double tj = t + radau5::kC[j] * h;
    const VecD xj = x0v + Zs.col(j);
    Vec fj;
    MatD jac;
    internal::StageTerms<T, N>(system, tj, xj, scale, &fj, &jac, stats);
    Aq[j] = jac.template bottomLeftCorner<m, m>();
    Av[j] = jac.template bottomRightCorner<m, m>();
    for (int i = 0; i < m; ++i) w[j].col(i) = fj(m + i).v;
    w[j].noalias() += (dq0 + (h * radau5::kC[j]) * dv0) * Aq[j].transpose();
    w[j].noalias() += dv0 * Av[j].transpose();
  }
  Eigen::Matrix<double, K, K> k_mat;
  Eigen::Matrix<double, P, K> zv;  // right-hand side, then Zv_1'..Zv_3'
  for (int i = 0; i < 3; ++i) {
    Dm r = (h * radau5::kA[i][0]) * w[0];
    r += (h * radau5::kA[i][1]) * w[1];
    r += (h * radau5::kA[i][2]) * w[2];
    zv.template middleCols<m>(i * m) = r;
    for (int k = 0; k < 3; ++k) {
      Mm b = (-h * radau5::kA[i][k]) * Av[k];
      for (int j = 0; j < 3; ++j) b -= (h * h * radau5::kA[i][j] * radau5::kA[j][k]) * Aq[j];
      if (i == k) b.diagonal().array() += 1.0;
      k_mat.template block<m, m>(i * m, k * m) = b;
    }
  }
  FixedLU<K> lu;
  if (!lu.Factor(k_mat)) return false;
  lu.template SolveRowsInPlace<P>(zv);
  for (int i = 0; i < 3; ++i) {
    Dm zq = (h * (radau5::kA[i][0] + radau5::kA[i][1] + radau5::kA[i][2])) * dv0;
    for (int j = 0; j < 3; ++j) zq += (h * radau5::kA[i][j]) * zv.template middleCols<m>(j * m);
    for (int r = 0; r < m; ++r) {
      (*Z)(r, i).a = Zs(r, i);
      (*Z)(r, i).v = zq.col(r);
      (*Z)(m + r, i).a = Zs(m + r, i);
      (*Z)(m + r, i).v = zv.col(i * m + r);
    }
  }
  return true;
}

// ---------------------------------------------------------------------------
// Rk4Integrator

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
    if (stats->accepted_steps >= options_.max_steps) return internal::StepBudgetSpent(t_a + s * h, options_.max_steps);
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
    if (!internal::StateAcceptable<T, N>(x_new, options_.divergence_bound, t, &result)) return result;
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
    if (internal::AppendSegment(&seg, x_new, event, &g_old, x, solution, &result)) return result;
    *x = x_new;
    k1 = f_new;
  }
  result.t = t_b;
  return result;
}

}  // namespace scaratune
