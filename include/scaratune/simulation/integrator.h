// Integrators for x' = f(t, x) on one smooth interval at a time, templated on
// the scalar type T (double or ceres::Jet) and the state size N. They know
// nothing of robots: the caller splits the horizon at every known
// discontinuity and calls Advance() once per interval.
//
//  - Radau5Integrator: Radau IIA of order 5 (3-stage collocation at
//    c = (4−√6)/10, (4+√6)/10, 1; stage order 3), L-stable and stiffly
//    accurate, as E. Hairer, G. Wanner, "Solving ODEs II", 2nd ed., Sec. IV.8
//    (RADAU5): simplified Newton on the stage system transformed by the
//    eigenvectors of A^{-1}, so that it needs one real and one complex N×N LU
//    instead of a 3N×3N one; the Jacobian is kept while the Newton iteration
//    contracts fast (rate ≤ 0.001) and the LUs while h is unchanged (h is kept
//    for a proposed increase of at most 20 %); embedded error estimate and
//    Gustafsson step control. Dense output: the collocation polynomial (cubic)
//    of each step. The Jacobian is the system's ValueJacobian if it has one
//    (ClosedLoop: forward mode), else forward differences.
//  - Rk4Integrator: classical fixed-step Runge–Kutta 4 (Butcher tableau
//    c = (0, ½, ½, 1), b = (1/6, 1/3, 1/3, 1/6)); dense output by cubic
//    Hermite interpolation. An independent cross-check, not a production path.
//
// With T = Jet the step sequence and Newton matrix are steered by values: the
// stage equations are solved on values in double (so the values and the step
// sequence are exactly those of the double run); the derivative parts are the
// forward sensitivities of that discrete solution: after each accepted step
// the linear stage equations for them (with ∂f/∂x exact at every stage) are
// solved directly, so the Jet run's derivatives are those of the double run's
// collocation solution for its step sequence. For a second-order system
// (PositionStates) the position stages are eliminated first, so that system
// has 3N/2 unknowns instead of 3N.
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

namespace scaratune {

enum class IntegratorType { kAdaptive, kRk4 };
const char* ToString(IntegratorType type);
bool FromString(const std::string& name, IntegratorType* type);

// How a run ended; each failure has its own cause (ToString names it).
enum class SolverStatus {
  kOk,
  kNonFiniteState,       // NaN or inf in the state or its derivative
  kBoundExceeded,        // |x_i| > divergence_bound
  kStepSizeUnderflow,    // the step controller asked for h below round-off
  kNewtonFailure,        // the stage equations did not converge at radau_fixed_step
  kSingularSensitivity,  // the Jet run's sensitivity matrix is singular
  kMaxSteps,             // step budget spent
  kInternalError,        // an exception inside the run (a bug, not the dynamics)
};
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

  // The one rule for these options: Simulate checks it on entry and the spec
  // reader reports it at the field's pointer. On false, *error says the rule
  // and *field (if given) names the member ("rtol", "rk4_step", ...).
  bool IsValid(std::string* error, std::string* field = nullptr) const;
};

struct SolverStats {
  long accepted_steps = 0;
  long rejected_steps = 0;
  long rhs_evaluations = 0;
  long jacobian_evaluations = 0;
  long lu_decompositions = 0;
};

// The counters by name, in the order of summary.json's "solver" object and of
// the MPI wire format (whose version counts them: record_codec.cc).
struct SolverStatsField {
  const char* name;
  long SolverStats::*member;
};
inline constexpr SolverStatsField kSolverStatsFields[] = {
    {"accepted_steps", &SolverStats::accepted_steps},
    {"rejected_steps", &SolverStats::rejected_steps},
    {"rhs_evaluations", &SolverStats::rhs_evaluations},
    {"jacobian_evaluations", &SolverStats::jacobian_evaluations},
    {"lu_decompositions", &SolverStats::lu_decompositions},
};
static_assert(sizeof(SolverStats) == sizeof(kSolverStatsFields) / sizeof(SolverStatsField) * sizeof(long),
              "every counter of SolverStats needs its row in kSolverStatsFields");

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

// How the integrators reach the value part of a system. A system may provide
//   void ValueDerivative(double t, const Eigen::Matrix<double, N, 1>& x,
//                        Eigen::Matrix<double, N, 1>* dx) const;   // f on values
//   void ValueJacobian(double t, const Eigen::Matrix<double, N, 1>& x,
//                      Eigen::Matrix<double, N, N>* jac) const;    // ∂f/∂x on values
//   void ParameterDerivative(double t, const Eigen::Matrix<double, N, 1>& x,
//                            Eigen::Matrix<T, N, 1>* dx) const;   // f at a state without
//                                                                  // derivative parts: ∂f/∂p
// A system whose Derivative is a template also serves double states directly.
// Without either, Radau runs its Newton iteration in T and differences f for J.
namespace internal {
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

// At a stage point xj (values): f with its derivative parts ∂f/∂p
// (ParameterDerivative, else Derivative at xj lifted to T), and ∂f/∂x on values.
template <typename T, int N, typename System, typename Jacobian>
void StageTerms(const System& system, const Jacobian& value_jacobian, double tj, const Eigen::Matrix<double, N, 1>& xj,
                const Eigen::Matrix<double, N, 1>& scale, Eigen::Matrix<T, N, 1>* fj,
                Eigen::Matrix<double, N, N>* jac) {
  if constexpr (HasParameterDerivative<System, N, T>::value) {
    system.ParameterDerivative(tj, xj, fj);
  } else {
    system.Derivative(tj, xj.template cast<T>().eval(), fj);
  }
  Eigen::Matrix<double, N, 1> fv;
  for (int i = 0; i < N; ++i) fv(i) = Value((*fj)(i));
  value_jacobian(tj, xj, fv, scale, jac);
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

template <typename T, int N>
class Radau5Integrator {
 public:
  using Vec = Eigen::Matrix<T, N, 1>;
  using VecD = Eigen::Matrix<double, N, 1>;
  using MatD = Eigen::Matrix<double, N, N>;

  explicit Radau5Integrator(const IntegratorOptions& options) : options_(options) {}

  // Integrates from (t_a, *x) to t_b, appending segments tagged `mode`.
  // Stops early where `event(t, x)` rises through zero.
  template <typename System, typename Event = NoEvent>
  AdvanceResult Advance(const System& system, double t_a, double t_b, int mode, Vec* x,
                        DenseSolution<T, N>* solution, SolverStats* stats, const Event& event = Event());

 private:
  static constexpr int kMaxNewton = 7;  // RADAU5's NIT
  static constexpr double kThet = 0.001;  // reuse J after a step whose Newton rate was below this

  struct Newton {
    double faccon = 1.0;
    double theta = kThet;
    int iterations = 0;
    double h_factor = 0.5;  // step factor after a failure
    bool fresh_jacobian = true;
  };

  // Simplified Newton on the transformed stage system, in scalar S.
  template <typename S, typename Eval>
  bool SolveStages(const Eval& eval, double t, const Eigen::Matrix<S, N, 1>& x, double h, const VecD& scale,
                   Eigen::Matrix<S, N, 3>* Z, Newton* newton, SolverStats* stats) const;

  // For a Jet T and a system with kPositionStates = m = N/2 (PositionStates):
  // the derivative parts of the accepted step's stages Z from their values Zs
  // at (t, x0) with step h. Returns false if the sensitivity matrix is singular.
  template <typename System, typename Jacobian>
  bool PositionEliminatedSensitivities(const System& system, double t, double h, const Vec& x0,
                                       const Eigen::Matrix<double, N, 3>& Zs, const VecD& scale,
                                       const Jacobian& value_jacobian, Eigen::Matrix<T, N, 3>* Z) const;

  IntegratorOptions options_;
  FixedLU<N> e1_;
  FixedComplexLU<N> e2_;
  FixedLU<3 * N> sensitivity_lu_;  // I − h (A ⊗ I) diag(J_1, J_2, J_3), Jet runs only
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

template <typename T, int N>
template <typename System, typename Event>
AdvanceResult Radau5Integrator<T, N>::Advance(const System& system, double t_a, double t_b, int mode, Vec* x,
                                              DenseSolution<T, N>* solution, SolverStats* stats,
                                              const Event& event) {
  static const Eigen::Matrix3d kDense = radau5::DenseOutputMatrix();
  // With values available the Newton iteration runs in double; for a Jet T the
  // derivative parts then follow from the linear sensitivity equations of the
  // accepted step, so the value parts (and the step sequence) are exactly those
  // of a double run.
  constexpr bool kValues = internal::kHasValues<System, N>;
  constexpr bool kIsDouble = std::is_same<T, double>::value;
  using S = std::conditional_t<kValues, double, T>;  // scalar of the Newton iteration
  using VecS = Eigen::Matrix<S, N, 1>;
  const auto eval_s = [&system](double tt, const VecS& xx, VecS* dd) {
    if constexpr (kValues) {
      internal::EvaluateValues<System, N>(system, tt, xx, dd);
    } else {
      system.Derivative(tt, xx, dd);
    }
  };
  const auto values_of = [](const Vec& v) {
    VecS out;
    for (int i = 0; i < N; ++i) {
      if constexpr (kValues) {
        out(i) = Value(v(i));
      } else {
        out(i) = v(i);
      }
    }
    return out;
  };

  // ∂f/∂x on values at (tt, xv), where fv = f(tt, xv): the system's own, else
  // forward differences.
  const auto value_jacobian = [&system, stats](double tt, const auto& xv, const VecD& fv, const VecD& sc, MatD* jj) {
    if constexpr (internal::HasValueJacobian<System, N>::value) {
      (void)fv;
      (void)sc;
      system.ValueJacobian(tt, xv, jj);
    } else {
      const double sqrt_eps = std::sqrt(std::numeric_limits<double>::epsilon());
      VecD xp = xv, fp;
      for (int j = 0; j < N; ++j) {
        const double delta = sqrt_eps * std::max(std::abs(xv(j)), sc(j) * 1e3);
        xp(j) = xv(j) + delta;
        internal::EvaluateValues<System, N>(system, tt, xp, &fp);
        ++stats->rhs_evaluations;
        for (int i = 0; i < N; ++i) (*jj)(i, j) = (fp(i) - fv(i)) / delta;
        xp(j) = xv(j);
      }
    }
    ++stats->jacobian_evaluations;
  };

  AdvanceResult result;
  double t = t_a;
  const double eps = std::numeric_limits<double>::epsilon();
  VecS xs = values_of(*x);
  VecS fx;
  eval_s(t, xs, &fx);
  ++stats->rhs_evaluations;
  if (!AllFinite(fx)) {
    result.status = SolverStatus::kNonFiniteState;
    result.t = t;
    result.message = "non-finite state derivative";
    return result;
  }

  double h = h_next_;
  if (!(h > 0.0)) {
    // Initial step (Hairer–Wanner I, Sec. II.4), for an error estimate of order 3.
    VecD scale;
    for (int i = 0; i < N; ++i) scale(i) = options_.atol + options_.rtol * std::abs(Value(xs(i)));
    const double d0 = internal::ScaledRmsNorm<S, N>(xs, scale);
    const double d1 = internal::ScaledRmsNorm<S, N>(fx, scale);
    double h0 = (d0 < 1e-5 || d1 < 1e-5) ? 1e-6 : 0.01 * d0 / d1;
    h0 = std::min(h0, t_b - t_a);
    const VecS x1 = xs + h0 * fx;
    VecS f1;
    eval_s(t + h0, x1, &f1);
    ++stats->rhs_evaluations;
    const double d2 = internal::ScaledRmsNorm<S, N>(VecS(f1 - fx), scale) / h0;
    double h1 = (d1 <= 1e-15 && d2 <= 1e-15) ? std::max(1e-6, h0 * 1e-3)
                                             : std::pow(0.01 / std::max(d1, d2), 0.25);
    if (!std::isfinite(h1)) h1 = 1e-6;
    h = std::min(100.0 * h0, h1);
  }

  double g_old = event(t, *x);
  double h_old = -1.0;
  double err_old = -1.0;
  bool have_previous = false;
  Eigen::Matrix<S, N, 3> previous_coeff;  // p_1..p_3 of the last accepted step (values if kValues)
  double previous_h = 0.0;
  bool rejected = false;

  // Jacobian and LU reuse (Hairer–Wanner IV.8): J is kept while the Newton
  // iteration contracts fast (rate ≤ kThet); the LUs while h is unchanged.
  MatD jac;
  bool jac_valid = false;  // jac may be used for this step
  bool jac_fresh = false;  // jac was computed at the current (t, x)
  bool lu_valid = false;
  double h_lu = 0.0;
  Newton newton;

  Eigen::Matrix<T, N, 3> Z;
  Eigen::Matrix<S, N, 3> Zs;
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
      result.status = SolverStatus::kStepSizeUnderflow;
      result.t = t;
      result.message = "step size underflow (h = " + std::to_string(h_step) + " s)";
      return result;
    }

    VecD scale;
    for (int i = 0; i < N; ++i) scale(i) = options_.atol + options_.rtol * std::abs(Value(xs(i)));
    if (!jac_valid) {
      VecD xv, fv;
      for (int i = 0; i < N; ++i) {
        xv(i) = Value(xs(i));
        fv(i) = Value(fx(i));
      }
      if constexpr (kValues) {
        value_jacobian(t, xv, fv, scale, &jac);
      } else {
        internal::ValueJacobian<T, N>(system, t, *x, fx, scale, &jac, stats);
      }
      jac_valid = jac_fresh = true;
      lu_valid = false;
    }
    bool factored = lu_valid && h_step == h_lu;
    if (!factored) {
      ++stats->lu_decompositions;
      MatD e1 = -jac;
      e1.diagonal().array() += radau5::kGamma / h_step;
      factored = e1_.Factor(e1) && e2_.FactorShifted(jac, radau5::kAlpha / h_step, radau5::kBeta / h_step);
      lu_valid = factored;
      h_lu = h_step;
    }

    if (have_previous) {
      // Start Newton from the previous collocation polynomial, extrapolated.
      for (int i = 0; i < 3; ++i) {
        const double theta = 1.0 + radau5::kC[i] * h_step / previous_h;
        VecS u = VecS::Zero();
        VecS u1 = VecS::Zero();
        for (int k = 2; k >= 0; --k) {
          u = (u + previous_coeff.col(k)) * theta;
          u1 += previous_coeff.col(k);
        }
        Zs.col(i) = u - u1;
      }
    } else {
      Zs.setZero();
    }

    newton.fresh_jacobian = jac_fresh;
    const bool converged = factored && SolveStages<S>(eval_s, t, xs, h_step, scale, &Zs, &newton, stats);
    if (!converged) {
      ++stats->rejected_steps;
      if (options_.radau_fixed_step > 0.0) {
        result.status = SolverStatus::kNewtonFailure;
        result.t = t;
        result.message = "Newton iteration failed at the fixed step size";
        return result;
      }
      h = (factored ? newton.h_factor : 0.5) * h_step;
      if (!jac_fresh) jac_valid = false;
      rejected = true;
      have_previous = false;
      continue;
    }

    // Error estimate on values: (γ/h I − J)^{-1} (f(t0, x0) + Σ e_i Z_i / h).
    VecD ze, err;
    for (int i = 0; i < N; ++i) {
      double sum = 0.0;
      for (int m = 0; m < 3; ++m) sum += radau5::kE[m] * Value(Zs(i, m));
      ze(i) = sum / h_step;
      err(i) = Value(fx(i)) + ze(i);
    }
    e1_.SolveInPlace(err);
    VecD err_scale;
    for (int i = 0; i < N; ++i) {
      err_scale(i) = options_.atol + options_.rtol * std::max(std::abs(Value(xs(i))), std::abs(Value(xs(i) + Zs(i, 2))));
    }
    double error_norm = internal::ScaledRmsNorm<double, N>(err, err_scale);
    if (error_norm > 1.0) {
      // Hairer's second estimate, which damps the stiff components.
      VecS xe = xs;
      for (int i = 0; i < N; ++i) AddToValue(xe(i), err(i));
      VecS fe;
      eval_s(t, xe, &fe);
      ++stats->rhs_evaluations;
      for (int i = 0; i < N; ++i) err(i) = Value(fe(i)) + ze(i);
      if (err.allFinite()) {
        e1_.SolveInPlace(err);
        error_norm = internal::ScaledRmsNorm<double, N>(err, err_scale);
      }
    }
    if (!std::isfinite(error_norm)) error_norm = std::numeric_limits<double>::infinity();
    const double safety = 0.9 * (2 * kMaxNewton + 1) / (2 * kMaxNewton + newton.iterations);
    if (error_norm > 1.0 && options_.radau_fixed_step <= 0.0) {
      ++stats->rejected_steps;
      h = h_step * std::max(0.2, safety / std::sqrt(std::sqrt(error_norm)));
      if (!jac_fresh) jac_valid = false;
      rejected = true;
      continue;
    }

    // Accepted. For a Jet T, the derivative parts of the stages: the forward
    // sensitivities of the collocation solution. Differentiating the stage
    // equations Z_i = h Σ_j a_ij f(t + c_j h, x0 + Z_j) with respect to the
    // parameters p at the converged values gives the linear system
    //   Z_i' − h Σ_j a_ij J_j Z_j' = h Σ_j a_ij (J_j x0' + f_p,j),
    // J_j = ∂f/∂x and f_p,j = ∂f/∂p at stage j, solved directly (3N×3N LU, all
    // derivative components at once): the exact derivative of this step's
    // discrete solution, not an iteration towards it.
    if constexpr (kValues && !kIsDouble && internal::PositionStates<System>::value > 0) {
      stats->rhs_evaluations += 3;
      if (!PositionEliminatedSensitivities(system, t, h_step, *x, Zs, scale, value_jacobian, &Z)) {
        result.status = SolverStatus::kSingularSensitivity;
        result.t = t;
        result.message = "singular sensitivity matrix";
        return result;
      }
    } else if constexpr (kValues && !kIsDouble) {
      constexpr int kN3 = 3 * N;
      Eigen::Matrix<double, kN3, kN3> k_mat;
      Eigen::Matrix<T, kN3, 1> rhs;
      Vec g[3];
      MatD stage_jac[3];
      for (int j = 0; j < 3; ++j) {
        const double tj = t + radau5::kC[j] * h_step;
        const VecD xj = xs + Zs.col(j);
        Vec fj;
        internal::StageTerms<T, N>(system, value_jacobian, tj, xj, scale, &fj, &stage_jac[j]);
        g[j] = stage_jac[j] * (*x) + fj;  // derivative parts J_j x0' + f_p,j (values unused)
      }
      stats->rhs_evaluations += 3;
      for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
          k_mat.template block<N, N>(i * N, j * N) = (-h_step * radau5::kA[i][j]) * stage_jac[j];
        }
        rhs.template segment<N>(i * N) =
            h_step * (radau5::kA[i][0] * g[0] + radau5::kA[i][1] * g[1] + radau5::kA[i][2] * g[2]);
      }
      k_mat.diagonal().array() += 1.0;
      if (!sensitivity_lu_.Factor(k_mat)) {
        result.status = SolverStatus::kSingularSensitivity;
        result.t = t;
        result.message = "singular sensitivity matrix";
        return result;
      }
      sensitivity_lu_.SolveInPlace(rhs);
      for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < N; ++j) {
          Z(j, i) = rhs(i * N + j);
          Z(j, i).a = Zs(j, i);
        }
      }
    } else {
      Z = Zs;
    }

    const Vec x_new = *x + Z.col(2);
    if (!internal::WithinBound<T, N>(x_new, options_.divergence_bound)) {
      result.status = AllFinite(x_new) ? SolverStatus::kBoundExceeded : SolverStatus::kNonFiniteState;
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
      multiplier = h_step / h_old * std::sqrt(std::sqrt(err_old / error_norm));
    }
    double factor = error_norm > 0.0 ? std::min(1.0, multiplier) / std::sqrt(std::sqrt(error_norm)) : 8.0;
    factor = std::min(8.0, safety * factor);
    if (rejected) factor = std::min(1.0, factor);
    h_old = h_step;
    err_old = std::max(error_norm, 1e-10);
    rejected = false;
    // A step shortened to meet t_b says little about the natural step size.
    h = (h_step < h) ? std::max(h, h_step * factor) : h_step * factor;
    jac_fresh = false;
    if (newton.theta > kThet) jac_valid = false;
    // Keep h (and the LUs) for a small increase while J is kept.
    if (jac_valid && h >= h_step && h <= 1.2 * h_step) h = h_step;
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

    for (int k = 0; k < 3; ++k) previous_coeff.col(k) = values_of(Vec(seg.coeff.col(k + 1)));
    previous_h = h_step;
    have_previous = true;
    t = seg.t_end;
    *x = x_new;
    xs = values_of(*x);
    eval_s(t, xs, &fx);
    ++stats->rhs_evaluations;
  }
  result.t = t_b;
  return result;
}

// The position-eliminated sensitivity system. With x = (q, v), q' = v, the
// stage Jacobians J_j = [[0, I], [Aq_j, Av_j]] and ∂f/∂p = (0, fp_j), the
// position rows of the generic system (see Advance) give
//   Zq_i' = h Σ_j a_ij (v0' + Zv_j'),
// and substituting them into the velocity rows leaves 3m unknowns:
//   Zv_i' − Σ_k (h a_ik Av_k + h² Σ_j a_ij a_jk Aq_j) Zv_k'
//       = h Σ_j a_ij (Aq_j (q0' + h c_j v0') + Av_j v0' + fp_j),
// using Σ_k a_jk = c_j. The derivative parts are held as P×m matrices (one
// column per component), so the algebra is on contiguous columns.
template <typename T, int N>
template <typename System, typename Jacobian>
bool Radau5Integrator<T, N>::PositionEliminatedSensitivities(const System& system, double t, double h,
                                                             const Vec& x0, const Eigen::Matrix<double, N, 3>& Zs,
                                                             const VecD& scale, const Jacobian& value_jacobian,
                                                             Eigen::Matrix<T, N, 3>* Z) const {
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
    internal::StageTerms<T, N>(system, value_jacobian, tj, xj, scale, &fj, &jac);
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
      result.status = AllFinite(x_new) ? SolverStatus::kBoundExceeded : SolverStatus::kNonFiniteState;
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
