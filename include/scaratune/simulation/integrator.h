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
//
// This header is the manual: what an integrator does and what a system must
// provide. The bodies (one Radau step as named steps, each citing Hairer &
// Wanner, with a glossary of RADAU5's names) are in integrator_impl.h,
// included at the end.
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

// How the integrators reach a system. Every system provides
//   template <typename X> void Derivative(double t, const Eigen::Matrix<X, N, 1>& x,
//                                         Eigen::Matrix<X, N, 1>* dx) const;  // f
// (or a Derivative for T only). A system may also provide
//   void ValueDerivative(double t, const Eigen::Matrix<double, N, 1>& x,
//                        Eigen::Matrix<double, N, 1>* dx) const;   // f on values
//   void ValueJacobian(double t, const Eigen::Matrix<double, N, 1>& x,
//                      Eigen::Matrix<double, N, N>* jac) const;    // ∂f/∂x on values
//   void ParameterDerivative(double t, const Eigen::Matrix<double, N, 1>& x,
//                            Eigen::Matrix<T, N, 1>* dx) const;   // f at a state without
//                                                                  // derivative parts: ∂f/∂p
//   static constexpr int kPositionStates = m;  // x = (q, v), q' = v, N = 2m
// A system whose Derivative is a template also serves double states directly.
// Without either, Radau runs its Newton iteration in T and differences f for J.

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

  // What one Advance() carries from step to step, in S, the scalar of the
  // Newton iteration (double when the system gives values, else T).
  template <typename S>
  struct StepState {
    double t = 0.0;
    Eigen::Matrix<S, N, 1> xs, fx;  // x(t) and f(t, x)
    double h = 0.0;                  // the step to try next
    double g_old = 0.0;              // the event function at t
    // Gustafsson's memory: the last accepted step and its error (HACC, ERRACC).
    double h_old = -1.0;
    double err_old = -1.0;
    bool rejected = false;  // the last try was rejected
    // The last accepted step's collocation polynomial p_1..p_3 (the prediction's source).
    bool have_previous = false;
    Eigen::Matrix<S, N, 3> previous_coeff;
    double previous_h = 0.0;
    // J and LU reuse: J may be used for this step / was computed at (t, x).
    MatD jac;
    bool jac_valid = false;
    bool jac_fresh = false;
    bool lu_valid = false;
    double h_lu = 0.0;
    Newton newton;
  };

  // The steps of Advance(), in the order it takes them (bodies and citations
  // in integrator_impl.h). The first step size of a run (h_next_ unset):
  template <typename S, typename System>
  double InitialStepSize(const System& system, double t_a, double t_b, const StepState<S>& s,
                         SolverStats* stats) const;
  // Clamp h to the interval (or the fixed step); false with *result on underflow.
  bool ClampStep(double t, double t_b, double h, double* h_step, AdvanceResult* result) const;
  // J at (t, x) unless kept; the LUs of (γ/h) I − J and ((α + iβ)/h) I − J unless kept.
  template <typename S, typename System>
  void RefreshJacobian(const System& system, const VecD& scale, StepState<S>* s, SolverStats* stats) const;
  template <typename S>
  bool RefreshLu(double h_step, StepState<S>* s, SolverStats* stats);
  // The Newton starting point: the last collocation polynomial, extrapolated.
  template <typename S>
  void PredictStages(const StepState<S>& s, double h_step, Eigen::Matrix<S, N, 3>* Z) const;
  // Simplified Newton on the transformed stage system, in scalar S.
  template <typename S, typename Eval>
  bool SolveStages(const Eval& eval, double t, const Eigen::Matrix<S, N, 1>& x, double h, const VecD& scale,
                   Eigen::Matrix<S, N, 3>* Z, Newton* newton, SolverStats* stats) const;
  // The scaled error norm of the accepted stages Z (second estimate if > 1).
  template <typename S, typename System>
  double EstimateError(const System& system, const StepState<S>& s, const Eigen::Matrix<S, N, 3>& Z,
                       double h_step, SolverStats* stats) const;
  static double NewtonSafety(int iterations);
  // A rejected try: retry from the same (t, x) with step h.
  template <typename S>
  void Retry(double h, StepState<S>* s) const;
  // For a Jet T: the derivative parts of the accepted stages. Z's values are
  // Zs; false if the sensitivity matrix is singular.
  template <typename S, typename System>
  bool StageSensitivities(const System& system, const StepState<S>& s, double h_step, const Vec& x0,
                          const Eigen::Matrix<S, N, 3>& Zs, const VecD& scale, Eigen::Matrix<T, N, 3>* Z,
                          SolverStats* stats);
  template <typename System>
  bool FullStageSensitivities(const System& system, double t, double h, const Vec& x0, const VecD& x0v,
                              const Eigen::Matrix<double, N, 3>& Zs, const VecD& scale, Eigen::Matrix<T, N, 3>* Z,
                              SolverStats* stats);
  // For a Jet T and a system with kPositionStates = m = N/2 (PositionStates):
  // the same from the 3m velocity unknowns.
  template <typename System>
  bool PositionEliminatedSensitivities(const System& system, double t, double h, const Vec& x0,
                                       const Eigen::Matrix<double, N, 3>& Zs, const VecD& scale,
                                       Eigen::Matrix<T, N, 3>* Z, SolverStats* stats) const;
  // The accepted step's segment: x0 and the collocation polynomial.
  Segment<T, N> DenseSegment(double t, double h_step, double t_end, int mode, const Vec& x0,
                             const Eigen::Matrix<T, N, 3>& Z) const;
  // The next step size (Gustafsson) and whether J and the LUs are kept for it.
  template <typename S>
  void ControlStepSize(double error_norm, double h_step, StepState<S>* s) const;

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

}  // namespace scaratune

#include "scaratune/simulation/integrator_impl.h"
