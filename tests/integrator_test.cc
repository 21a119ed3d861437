// Tests of the integrators on problems with known solutions: measured
// convergence orders (RK4: 4; Radau IIA: 5 at step ends, collocation
// polynomial h⁴ inside steps), a stiff Prothero–Robinson problem, tolerance
// proportionality, status reporting, event location and the small LU solver.
#include <cmath>
#include <limits>
#include <random>
#include <set>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <ceres/jet.h>
#include <gtest/gtest.h>

#include "scaratune/core/linear_solve.h"
#include "scaratune/simulation/integrator.h"

namespace scaratune {
namespace integrator_test {

// y' = −2 t y², y(0) = 1: y(t) = 1/(1 + t²). Nonlinear and non-autonomous, so the
// stage times c_i and the nonlinear stage coupling both matter.
struct Riccati {
  template <typename T>
  void Derivative(double t, const Eigen::Matrix<T, 1, 1>& x, Eigen::Matrix<T, 1, 1>* dx) const {
    (*dx)(0) = -2.0 * t * x(0) * x(0);
  }
  static double Exact(double t) { return 1.0 / (1.0 + t * t); }
};

// x' = A x, A = −0.5 I + 2 J, J = [[0, 1], [−1, 0]]: exp(tA) = e^{−t/2}(cos 2t I + sin 2t J).
struct DampedRotation {
  template <typename T>
  void Derivative(double, const Eigen::Matrix<T, 2, 1>& x, Eigen::Matrix<T, 2, 1>* dx) const {
    (*dx)(0) = -0.5 * x(0) + 2.0 * x(1);
    (*dx)(1) = -2.0 * x(0) - 0.5 * x(1);
  }
  static Eigen::Vector2d Exact(double t, const Eigen::Vector2d& x0) {
    const double c = std::cos(2 * t), s = std::sin(2 * t), d = std::exp(-0.5 * t);
    return d * Eigen::Vector2d(c * x0(0) + s * x0(1), -s * x0(0) + c * x0(1));
  }
};

// Prothero–Robinson: y' = λ (y − φ(t)) + φ'(t), φ = sin t + cos 2t; y = φ if y(0) = φ(0).
struct ProtheroRobinson {
  double lambda = -1e6;
  static double Phi(double t) { return std::sin(t) + std::cos(2 * t); }
  static double DPhi(double t) { return std::cos(t) - 2 * std::sin(2 * t); }
  template <typename T>
  void Derivative(double t, const Eigen::Matrix<T, 1, 1>& x, Eigen::Matrix<T, 1, 1>* dx) const {
    (*dx)(0) = lambda * (x(0) - Phi(t)) + DPhi(t);
  }
};

struct Blowup {  // x' = x², x(0) = 1: x = 1/(1 − t), singular at t = 1
  template <typename T>
  void Derivative(double, const Eigen::Matrix<T, 1, 1>& x, Eigen::Matrix<T, 1, 1>* dx) const {
    (*dx)(0) = x(0) * x(0);
  }
};

struct UnitRate {  // x' = 1
  template <typename T>
  void Derivative(double, const Eigen::Matrix<T, 1, 1>&, Eigen::Matrix<T, 1, 1>* dx) const {
    (*dx)(0) = T(1.0);
  }
};

// Least-squares slope of log(error) against log(h).
double FittedSlope(const std::vector<double>& h, const std::vector<double>& err) {
  const int n = static_cast<int>(h.size());
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (int i = 0; i < n; ++i) {
    const double x = std::log(h[i]), y = std::log(err[i]);
    sx += x;
    sy += y;
    sxx += x * x;
    sxy += x * y;
  }
  return (n * sxy - sx * sy) / (n * sxx - sx * sx);
}

struct OrderRun {
  double end_error = 0.0;       // max over step ends of |y_n − y(t_n)|
  double interior_error = 0.0;  // max over steps of |u(t0 + h/2) − exact|
  long steps = 0;
};

template <typename Integrator>
OrderRun RunRiccati(const IntegratorOptions& options) {
  Integrator integ(options);
  DenseSolution<double, 1> sol;
  SolverStats stats;
  Eigen::Matrix<double, 1, 1> x;
  x << 1.0;
  const double t_end = 2.0;
  const AdvanceResult r = integ.Advance(Riccati(), 0.0, t_end, 0, &x, &sol, &stats);
  EXPECT_EQ(r.status, SolverStatus::kOk) << r.message;
  OrderRun out;
  for (const auto& seg : sol.segments) {
    const double te = seg.t_end;
    out.end_error = std::max(out.end_error, std::abs(seg.Evaluate(te)(0) - Riccati::Exact(te)));
    const double tm = seg.t0 + 0.5 * seg.h;
    out.interior_error = std::max(out.interior_error, std::abs(seg.Evaluate(tm)(0) - Riccati::Exact(tm)));
  }
  out.steps = stats.accepted_steps;
  return out;
}

TEST(IntegratorTest, Rk4HasOrderFour) {
  std::vector<double> hs, end_err, mid_err;
  for (double h = 0.1; h > 0.005; h *= 0.5) {
    IntegratorOptions options;
    options.type = IntegratorType::kRk4;
    options.rk4_step = h;
    const OrderRun run = RunRiccati<Rk4Integrator<double, 1>>(options);
    EXPECT_EQ(run.steps, std::lround(2.0 / h));
    hs.push_back(h);
    end_err.push_back(run.end_error);
    mid_err.push_back(run.interior_error);
  }
  for (std::size_t i = 0; i + 1 < hs.size(); ++i) {
    // Halving h divides a 4th-order error by 16; the h⁵ term moves the ratio by a few
    // percent at these steps, so [13, 19] (slopes 3.7–4.25) brackets it.
    const double ratio = end_err[i] / end_err[i + 1];
    EXPECT_GT(ratio, 13.0) << "h = " << hs[i];
    EXPECT_LT(ratio, 19.0) << "h = " << hs[i];
  }
  // Fitted slope over five step sizes: asymptotic order 4 ± 0.2 pre-asymptotic drift.
  EXPECT_NEAR(FittedSlope(hs, end_err), 4.0, 0.2);
  // Cubic Hermite dense output: O(h⁴) interpolation error in the interior as well.
  EXPECT_NEAR(FittedSlope(hs, mid_err), 4.0, 0.3);
}

TEST(IntegratorTest, RadauFixedStepHasOrderFiveAtStepEndsAndCollocationOrderInside) {
  std::vector<double> hs, end_err, mid_err;
  // h = 0.05 … 0.00625: the largest step at which the simplified Newton iteration
  // still meets its tolerance within 6 iterations from a zero start on the first
  // step (at h = 0.1 it does not: Advance reports kNewtonFailure), down to node errors
  // ~1e-14, still ~10× above rounding.
  for (double h = 0.05; h > 0.005; h *= 0.5) {
    IntegratorOptions options;
    options.radau_fixed_step = h;
    // Tight rtol only sets the Newton tolerance (≈ 2e-5 · 1e-10 absolute), so the
    // nonlinear solve stays far below the discretisation error being measured.
    options.rtol = 1e-10;
    options.atol = 1e-12;
    const OrderRun run = RunRiccati<Radau5Integrator<double, 1>>(options);
    EXPECT_EQ(run.steps, std::lround(2.0 / h));
    hs.push_back(h);
    end_err.push_back(run.end_error);
    mid_err.push_back(run.interior_error);
  }
  // Radau IIA, 3 stages: superconvergent order 2s − 1 = 5 at step ends, ± 0.3 for the
  // pre-asymptotic range and rounding at the finest step.
  EXPECT_NEAR(FittedSlope(hs, end_err), 5.0, 0.3);
  // Collocation polynomial (stage order 3): local error O(h⁴) at interior points,
  // dominating the O(h⁵) error carried from the step start: slope 4 ± 0.3.
  EXPECT_NEAR(FittedSlope(hs, mid_err), 4.0, 0.3);
  // And the interior is genuinely less accurate than the nodes at the finest step.
  EXPECT_GT(mid_err.back(), 3.0 * end_err.back());
}

TEST(IntegratorTest, RadauFixedStepOrderFiveOnLinearSystem) {
  const Eigen::Vector2d x0(1.0, 0.5);
  const double t_end = 3.0;
  std::vector<double> hs, err;
  for (double h = 0.3; h > 0.02; h *= 0.5) {
    IntegratorOptions options;
    options.radau_fixed_step = h;
    options.rtol = 1e-12;
    options.atol = 1e-14;
    Radau5Integrator<double, 2> integ(options);
    DenseSolution<double, 2> sol;
    SolverStats stats;
    Eigen::Vector2d x = x0;
    ASSERT_EQ(integ.Advance(DampedRotation(), 0.0, t_end, 0, &x, &sol, &stats).status, SolverStatus::kOk);
    hs.push_back(h);
    err.push_back((x - DampedRotation::Exact(t_end, x0)).norm());
  }
  // Order 5 ± 0.3 as above (the rational stability function R(z) − e^z = O(z⁶)).
  EXPECT_NEAR(FittedSlope(hs, err), 5.0, 0.3);
}

TEST(IntegratorTest, RadauSolvesStiffProtheroRobinsonCheaply) {
  const ProtheroRobinson problem;
  const double t_end = 10.0;
  IntegratorOptions options;
  options.rtol = 1e-6;
  options.atol = 1e-9;
  Radau5Integrator<double, 1> integ(options);
  DenseSolution<double, 1> sol;
  SolverStats stats;
  Eigen::Matrix<double, 1, 1> x;
  x << ProtheroRobinson::Phi(0.0);
  ASSERT_EQ(integ.Advance(problem, 0.0, t_end, 0, &x, &sol, &stats).status, SolverStatus::kOk);
  double worst = 0.0;  // at step ends, in units of the local tolerance
  for (const auto& seg : sol.segments) {
    const double t = seg.t_end;
    const double phi = ProtheroRobinson::Phi(t);
    worst = std::max(worst, std::abs(seg.Evaluate(t)(0) - phi) / (options.atol + options.rtol * std::abs(phi)));
  }
  // Stiffly accurate and L-stable: the error is damped by 1/(h|λ|) and stays at or below
  // the tolerance; 10 tolerance units is a "small multiple" an explicit method at these
  // steps could not meet (it would blow up).
  EXPECT_LT(worst, 10.0);
  // RK4 is stable only for |λ| h < 2.785: ≥ 10·1e6/2.785 ≈ 3.6e6 steps. Demand 1000× fewer.
  const double explicit_steps = t_end * std::abs(problem.lambda) / 2.785;
  EXPECT_LT(stats.accepted_steps + stats.rejected_steps, explicit_steps / 1000.0)
      << stats.accepted_steps << " accepted, " << stats.rejected_steps << " rejected";
}

TEST(IntegratorTest, RadauResolvesStiffTransient) {
  // Start off the slow manifold: y = φ + (y0 − φ0) e^{λt}. After ~20/|λ| the transient
  // is gone and the solution is φ again.
  const ProtheroRobinson problem;
  IntegratorOptions options;
  options.rtol = 1e-6;
  options.atol = 1e-9;
  Radau5Integrator<double, 1> integ(options);
  DenseSolution<double, 1> sol;
  SolverStats stats;
  Eigen::Matrix<double, 1, 1> x;
  x << ProtheroRobinson::Phi(0.0) + 1.0;
  ASSERT_EQ(integ.Advance(problem, 0.0, 2.0, 0, &x, &sol, &stats).status, SolverStatus::kOk);
  const double phi = ProtheroRobinson::Phi(2.0);
  // Same "small multiple of the tolerance" as above.
  EXPECT_LT(std::abs(x(0) - phi), 10.0 * (options.atol + options.rtol * std::abs(phi)));
  // The transient was resolved: within it the solution follows φ + e^{λt}.
  const double t_probe = 2e-6;  // two time constants in
  const double exact = ProtheroRobinson::Phi(t_probe) + std::exp(problem.lambda * t_probe);
  // Within the transient the steps are ~1/|λ|, where the error estimate is not damped
  // by stiffness: the dense output holds to the same 10 tolerance units (≈ 1.1e-5),
  // ~1e4 below the transient's own size e^{−2} ≈ 0.135.
  EXPECT_NEAR(sol.Evaluate(t_probe)(0), exact, 10.0 * (options.atol + options.rtol * std::abs(exact)));
  EXPECT_LT(stats.accepted_steps + stats.rejected_steps, 2000);
}

double GlobalErrorDampedRotation(double rtol, double atol, long* steps) {
  const Eigen::Vector2d x0(1.0, 0.5);
  IntegratorOptions options;
  options.rtol = rtol;
  options.atol = atol;
  Radau5Integrator<double, 2> integ(options);
  DenseSolution<double, 2> sol;
  SolverStats stats;
  Eigen::Vector2d x = x0;
  EXPECT_EQ(integ.Advance(DampedRotation(), 0.0, 5.0, 0, &x, &sol, &stats).status, SolverStatus::kOk);
  double worst = 0.0;
  for (const auto& seg : sol.segments) {
    worst = std::max(worst, (seg.Evaluate(seg.t_end) - DampedRotation::Exact(seg.t_end, x0)).cwiseAbs().maxCoeff());
  }
  *steps = stats.accepted_steps;
  return worst;
}

double GlobalErrorRiccati(double rtol, double atol) {
  IntegratorOptions options;
  options.rtol = rtol;
  options.atol = atol;
  const OrderRun run = RunRiccati<Radau5Integrator<double, 1>>(options);
  return run.end_error;
}

TEST(IntegratorTest, RadauGlobalErrorFollowsTolerance) {
  long steps_loose = 0, steps_tight = 0;
  const double loose = GlobalErrorDampedRotation(1e-6, 1e-9, &steps_loose);
  const double tight = GlobalErrorDampedRotation(1e-9, 1e-12, &steps_tight);
  // On a smooth, non-stiff problem over a few time constants the global error of a
  // well-tuned code is within a small multiple (here 10) of the requested tolerance.
  EXPECT_LT(loose, 10 * 1e-6);
  EXPECT_LT(tight, 10 * 1e-9);
  // Tolerance proportionality: 1000× tighter tolerance, at least 100× smaller error
  // (ideal: h ∝ tol^{1/4} and error ∝ h⁵ give ~5600×).
  EXPECT_LT(tight, loose / 100.0);
  EXPECT_GT(steps_tight, steps_loose);  // the step control did the work
  const double r_loose = GlobalErrorRiccati(1e-6, 1e-9);
  const double r_tight = GlobalErrorRiccati(1e-9, 1e-12);
  EXPECT_LT(r_loose, 10 * 1e-6);
  EXPECT_LT(r_tight, r_loose / 100.0);
}

TEST(IntegratorTest, RadauGlobalErrorScalesAsTolToTheFiveQuarters) {
  // The controller makes the error estimate (O(h⁴)) ≈ tol, so h ∝ tol^{1/4}, and the
  // order-5 global error ∝ h⁵ ∝ tol^{5/4}. Fit the exponent over rtol 1e-5 … 1e-10.
  std::vector<double> tols, err_rot, err_ric;
  for (double rtol = 1e-5; rtol > 5e-11; rtol *= 0.1) {
    long steps = 0;
    tols.push_back(rtol);
    err_rot.push_back(GlobalErrorDampedRotation(rtol, 1e-3 * rtol, &steps));
    err_ric.push_back(GlobalErrorRiccati(rtol, 1e-3 * rtol));
  }
  // ±0.2 around 5/4: the safety factor, the step-ratio limits and the clipping of the
  // last step make the exponent drift; an order-4 method would give 1, order 6 gives 1.5.
  EXPECT_NEAR(FittedSlope(tols, err_rot), 1.25, 0.2);
  EXPECT_NEAR(FittedSlope(tols, err_ric), 1.25, 0.2);
}

TEST(IntegratorTest, BlowUpEndsDivergedNearSingularity) {
  IntegratorOptions options;
  Radau5Integrator<double, 1> integ(options);
  DenseSolution<double, 1> sol;
  SolverStats stats;
  Eigen::Matrix<double, 1, 1> x;
  x << 1.0;
  const AdvanceResult r = integ.Advance(Blowup(), 0.0, 2.0, 0, &x, &sol, &stats);
  EXPECT_EQ(r.status, SolverStatus::kBoundExceeded) << r.message;
  // The solution 1/(1 − t) passes the 1e10 bound at t = 1 − 1e-10; the stopping step
  // starts before that and after the solution is already large (≥ 1e3 ⇔ t ≥ 0.999).
  // Past the 1e10 bound only once the computed solution is ~1e10, i.e. within ~1e-10 of
  // its own singularity, which is shifted from t = 1 by the accumulated error in
  // 1/x (u = 1/x obeys u' = −1; a relative error ~rtol of x is a shift ≲ rtol).
  EXPECT_NEAR(r.t, 1.0, 1e-6);
  EXPECT_TRUE(std::isfinite(x(0)));
  for (const auto& seg : sol.segments) EXPECT_TRUE(seg.coeff.allFinite());
  EXPECT_FALSE(r.message.empty());

  // RK4 at a fixed step crosses the bound (or overflows) as well.
  IntegratorOptions rk;
  rk.type = IntegratorType::kRk4;
  rk.rk4_step = 1e-3;
  Rk4Integrator<double, 1> rk4(rk);
  DenseSolution<double, 1> sol_rk;
  SolverStats stats_rk;
  x << 1.0;
  const AdvanceResult r_rk = rk4.Advance(Blowup(), 0.0, 2.0, 0, &x, &sol_rk, &stats_rk);
  EXPECT_EQ(r_rk.status, SolverStatus::kBoundExceeded) << r_rk.message;
  // With h = 1e-3 the numerical blow-up lags the true one by a few steps.
  EXPECT_GT(r_rk.t, 0.99);
  EXPECT_LT(r_rk.t, 1.05);
}

TEST(IntegratorTest, StepBudgetEndsWithMaxSteps) {
  IntegratorOptions options;
  options.max_steps = 10;
  options.rtol = 1e-10;
  options.atol = 1e-12;
  Radau5Integrator<double, 2> integ(options);
  DenseSolution<double, 2> sol;
  SolverStats stats;
  Eigen::Vector2d x(1.0, 0.0);
  const AdvanceResult r = integ.Advance(DampedRotation(), 0.0, 100.0, 0, &x, &sol, &stats);
  EXPECT_EQ(r.status, SolverStatus::kMaxSteps);
  EXPECT_EQ(stats.accepted_steps + stats.rejected_steps, 10);
  EXPECT_LT(r.t, 100.0);
  EXPECT_EQ(sol.segments.size(), static_cast<std::size_t>(stats.accepted_steps));

  IntegratorOptions rk;
  rk.type = IntegratorType::kRk4;
  rk.rk4_step = 0.01;
  rk.max_steps = 10;
  Rk4Integrator<double, 2> rk4(rk);
  DenseSolution<double, 2> sol_rk;
  SolverStats stats_rk;
  x << 1.0, 0.0;
  const AdvanceResult r_rk = rk4.Advance(DampedRotation(), 0.0, 1.0, 0, &x, &sol_rk, &stats_rk);
  EXPECT_EQ(r_rk.status, SolverStatus::kMaxSteps);
  EXPECT_EQ(stats_rk.accepted_steps, 10);
  EXPECT_NEAR(r_rk.t, 0.1, 1e-15);  // ten steps of 0.01
}

// x' = NaN from t_nan on (x' = 0 before): a right-hand side that stops being finite.
struct NanAfter {
  double t_nan = 0.0;
  template <typename T>
  void Derivative(double t, const Eigen::Matrix<T, 1, 1>&, Eigen::Matrix<T, 1, 1>* dx) const {
    (*dx)(0) = T(t >= t_nan ? std::numeric_limits<double>::quiet_NaN() : 0.0);
  }
};

TEST(IntegratorStatus, NonFiniteDerivativeAtTheStartIsNonFiniteState) {
  IntegratorOptions options;
  Radau5Integrator<double, 1> integ(options);
  DenseSolution<double, 1> sol;
  SolverStats stats;
  Eigen::Matrix<double, 1, 1> x;
  x << 1.0;
  const AdvanceResult r = integ.Advance(NanAfter{0.0}, 0.0, 1.0, 0, &x, &sol, &stats);
  EXPECT_EQ(r.status, SolverStatus::kNonFiniteState) << r.message;
  EXPECT_STREQ(ToString(r.status), "non_finite_state");
  EXPECT_EQ(r.t, 0.0);

  IntegratorOptions rk;
  rk.type = IntegratorType::kRk4;
  rk.rk4_step = 0.01;
  Rk4Integrator<double, 1> rk4(rk);
  DenseSolution<double, 1> sol_rk;
  SolverStats stats_rk;
  x << 1.0;
  const AdvanceResult r_rk = rk4.Advance(NanAfter{0.5}, 0.0, 1.0, 0, &x, &sol_rk, &stats_rk);
  EXPECT_EQ(r_rk.status, SolverStatus::kNonFiniteState) << r_rk.message;
  EXPECT_NEAR(r_rk.t, 0.49, 1e-12);  // the step from 0.49 evaluates f at 0.495 and 0.5
}

// Every stage of a step past t_nan sees NaN: the Newton iteration fails, h is
// halved towards the last finite point and the controller runs out of h.
TEST(IntegratorStatus, StepsThatNeverConvergeEndInStepSizeUnderflow) {
  IntegratorOptions options;
  Radau5Integrator<double, 1> integ(options);
  DenseSolution<double, 1> sol;
  SolverStats stats;
  Eigen::Matrix<double, 1, 1> x;
  x << 1.0;
  const AdvanceResult r = integ.Advance(NanAfter{0.5}, 0.0, 1.0, 0, &x, &sol, &stats);
  EXPECT_EQ(r.status, SolverStatus::kStepSizeUnderflow) << r.message;
  EXPECT_STREQ(ToString(r.status), "step_size_underflow");
  EXPECT_LT(r.t, 0.5);
  EXPECT_NEAR(r.t, 0.5, 1e-12);
}

// Riccati at a fixed step of 0.1: the simplified Newton iteration does not
// meet its tolerance on the first step (see the order test above).
TEST(IntegratorStatus, NewtonFailureAtAFixedStep) {
  IntegratorOptions options;
  options.radau_fixed_step = 0.1;
  options.rtol = 1e-10;
  options.atol = 1e-12;
  Radau5Integrator<double, 1> integ(options);
  DenseSolution<double, 1> sol;
  SolverStats stats;
  Eigen::Matrix<double, 1, 1> x;
  x << 1.0;
  const AdvanceResult r = integ.Advance(Riccati(), 0.0, 2.0, 0, &x, &sol, &stats);
  EXPECT_EQ(r.status, SolverStatus::kNewtonFailure) << r.message;
  EXPECT_STREQ(ToString(r.status), "newton_failure");
}

// x' = λ(t) x with x(0) = 0 (value) and ∂x(0)/∂x0 = 1 (derivative part): the
// value stage equations are solved by Z = 0, but λ is 1/(h a11) at the first
// stage time and 0 elsewhere, so the first row of I − h (A ⊗ I) diag(J_1, J_2, J_3)
// is 1 − h a11 J_1 = 0: the sensitivity matrix is singular.
struct StageSingular {
  double h = 0.1;
  double j1 = 0.0;
  double Lambda(double t) const { return std::abs(t - radau5::kC[0] * h) < 1e-6 ? j1 : 0.0; }
  template <typename T>
  void Derivative(double t, const Eigen::Matrix<T, 1, 1>& x, Eigen::Matrix<T, 1, 1>* dx) const {
    (*dx)(0) = Lambda(t) * x(0);
  }
  void ValueJacobian(double t, const Eigen::Matrix<double, 1, 1>&, Eigen::Matrix<double, 1, 1>* jac) const {
    (*jac)(0) = Lambda(t);
  }
};

TEST(IntegratorStatus, SingularSensitivityMatrixInAJetRun) {
  using J = ceres::Jet<double, 1>;
  StageSingular system;
  // The J_1 whose product with −h a11 the integrator rounds to exactly −1.
  double j1 = 1.0 / (system.h * radau5::kA[0][0]);
  for (int k = 0; k < 8 && (-system.h * radau5::kA[0][0]) * j1 + 1.0 != 0.0; ++k) {
    j1 = std::nextafter(j1, (-system.h * radau5::kA[0][0]) * j1 + 1.0 > 0.0 ? 1e300 : 0.0);
  }
  ASSERT_EQ((-system.h * radau5::kA[0][0]) * j1 + 1.0, 0.0);
  system.j1 = j1;
  IntegratorOptions options;
  options.radau_fixed_step = system.h;
  Radau5Integrator<J, 1> integ(options);
  DenseSolution<J, 1> sol;
  SolverStats stats;
  Eigen::Matrix<J, 1, 1> x;
  x(0) = J(0.0, 0);
  const AdvanceResult r = integ.Advance(system, 0.0, 1.0, 0, &x, &sol, &stats);
  EXPECT_EQ(r.status, SolverStatus::kSingularSensitivity) << r.message;
  EXPECT_STREQ(ToString(r.status), "singular_sensitivity");
  EXPECT_EQ(r.t, 0.0);

  // The same step in double has no sensitivities to solve for and succeeds.
  Radau5Integrator<double, 1> integ_d(options);
  DenseSolution<double, 1> sol_d;
  SolverStats stats_d;
  Eigen::Matrix<double, 1, 1> xd;
  xd << 0.0;
  EXPECT_EQ(integ_d.Advance(system, 0.0, 1.0, 0, &xd, &sol_d, &stats_d).status, SolverStatus::kOk);
}

TEST(IntegratorStatus, EveryStatusHasItsOwnName) {
  const SolverStatus all[] = {SolverStatus::kOk,
                              SolverStatus::kNonFiniteState,
                              SolverStatus::kBoundExceeded,
                              SolverStatus::kStepSizeUnderflow,
                              SolverStatus::kNewtonFailure,
                              SolverStatus::kSingularSensitivity,
                              SolverStatus::kMaxSteps,
                              SolverStatus::kInternalError};
  std::set<std::string> names;
  for (SolverStatus s : all) {
    const std::string name = ToString(s);
    EXPECT_NE(name, "unknown");
    names.insert(name);
  }
  EXPECT_EQ(names.size(), std::size(all));
}

TEST(IntegratorTest, EventLocatesKnownRoot) {
  const auto event = [](double, const Eigen::Matrix<double, 1, 1>& x) { return x(0) - 0.3; };
  {
    IntegratorOptions options;
    Radau5Integrator<double, 1> integ(options);
    DenseSolution<double, 1> sol;
    SolverStats stats;
    Eigen::Matrix<double, 1, 1> x;
    x << 0.0;
    const AdvanceResult r = integ.Advance(UnitRate(), 0.0, 1.0, 0, &x, &sol, &stats, event);
    ASSERT_EQ(r.status, SolverStatus::kOk);
    EXPECT_TRUE(r.event);
    // x = t is reproduced exactly by the collocation polynomial; the root is found to
    // ~eps·t by regula falsi.
    EXPECT_NEAR(r.t, 0.3, 1e-12);
    EXPECT_NEAR(x(0), 0.3, 1e-12);
    EXPECT_NEAR(sol.t_end(), r.t, 0.0);  // the last segment is truncated at the root
  }
  {
    IntegratorOptions options;
    options.type = IntegratorType::kRk4;
    options.rk4_step = 0.07;  // the root falls inside a step
    Rk4Integrator<double, 1> integ(options);
    DenseSolution<double, 1> sol;
    SolverStats stats;
    Eigen::Matrix<double, 1, 1> x;
    x << 0.0;
    const AdvanceResult r = integ.Advance(UnitRate(), 0.0, 1.0, 0, &x, &sol, &stats, event);
    ASSERT_EQ(r.status, SolverStatus::kOk);
    EXPECT_TRUE(r.event);
    EXPECT_NEAR(r.t, 0.3, 1e-12);  // Hermite cubic is exact for x = t
    EXPECT_NEAR(x(0), 0.3, 1e-12);
  }
}

TEST(IntegratorTest, EventOnNonlinearSolutionAndRestart) {
  // x = e^{−t/2}(cos 2t, −sin 2t) from (1, 0): x1 changes sign at 2t = π/2, t = π/4.
  // Event −x1 rises through zero there.
  const auto event = [](double, const Eigen::Vector2d& x) { return -x(0); };
  IntegratorOptions options;
  options.rtol = 1e-10;
  options.atol = 1e-12;
  Radau5Integrator<double, 2> integ(options);
  DenseSolution<double, 2> sol;
  SolverStats stats;
  Eigen::Vector2d x(1.0, 0.0);
  AdvanceResult r = integ.Advance(DampedRotation(), 0.0, 1.5, 0, &x, &sol, &stats, event);
  ASSERT_EQ(r.status, SolverStatus::kOk);
  ASSERT_TRUE(r.event);
  // Root error = dense-output error (~rtol) divided by |dx1/dt| ≈ 2e^{−π/8} ≈ 1.35.
  EXPECT_NEAR(r.t, M_PI / 4, 1e-9);
  // Restarting at the root does not fire again at once; the next root of −x1 rising
  // is at 2t = 5π/2 (t ≈ 3.93), beyond 3.
  r = integ.Advance(DampedRotation(), r.t, 3.0, 1, &x, &sol, &stats, event);
  ASSERT_EQ(r.status, SolverStatus::kOk);
  EXPECT_FALSE(r.event);
  EXPECT_EQ(r.t, 3.0);
  // The solution is still accurate after the restart (tolerance as above ×10).
  EXPECT_LT((x - DampedRotation::Exact(3.0, Eigen::Vector2d(1.0, 0.0))).norm(), 1e-8);
  EXPECT_EQ(sol.segments.back().mode, 1);
}

// Van der Pol, μ = 5: x1' = x2, x2' = μ (1 − x1²) x2 − x1. Mildly stiff and
// nonlinear, so J changes along the orbit and is refreshed often. As a
// template it serves double states; VanDerPolJetOnly has the same Derivative
// for Jets only, so Radau runs its Newton iteration in T and differences f in
// T for J (integrator_impl.h, StateJacobian).
struct VanDerPol {
  template <typename X>
  void Derivative(double, const Eigen::Matrix<X, 2, 1>& x, Eigen::Matrix<X, 2, 1>* dx) const {
    (*dx)(0) = x(1);
    (*dx)(1) = 5.0 * (1.0 - x(0) * x(0)) * x(1) - x(0);
  }
};
struct VanDerPolJetOnly {
  using J = ceres::Jet<double, 2>;
  void Derivative(double t, const Eigen::Matrix<J, 2, 1>& x, Eigen::Matrix<J, 2, 1>* dx) const {
    VanDerPol().Derivative(t, x, dx);
  }
};

TEST(IntegratorTest, JetOnlySystemTakesTheDoubleRunsStepsAndValues) {
  // Value parts never depend on derivative parts, and the Jacobian is the
  // same forward difference on values either way: the Jet-only run must take
  // the double run's steps and values bit for bit.
  using J = VanDerPolJetOnly::J;
  static_assert(!internal::kHasValues<VanDerPolJetOnly, 2>);
  static_assert(internal::kHasValues<VanDerPol, 2>);
  IntegratorOptions options;
  Radau5Integrator<double, 2> integ_d(options);
  DenseSolution<double, 2> sol_d;
  SolverStats stats_d;
  Eigen::Vector2d xd(2.0, 0.0);
  ASSERT_EQ(integ_d.Advance(VanDerPol(), 0.0, 10.0, 0, &xd, &sol_d, &stats_d).status, SolverStatus::kOk);
  Radau5Integrator<J, 2> integ(options);
  DenseSolution<J, 2> sol;
  SolverStats stats;
  Eigen::Matrix<J, 2, 1> x(J(2.0, 0), J(0.0, 1));
  ASSERT_EQ(integ.Advance(VanDerPolJetOnly(), 0.0, 10.0, 0, &x, &sol, &stats).status, SolverStatus::kOk);
  EXPECT_GT(stats_d.jacobian_evaluations, 20);  // J was refreshed along the way, not once
  EXPECT_GT(stats_d.rejected_steps, 0);         // and the rejection path ran
  EXPECT_EQ(stats.accepted_steps, stats_d.accepted_steps);
  EXPECT_EQ(stats.rejected_steps, stats_d.rejected_steps);
  EXPECT_EQ(stats.jacobian_evaluations, stats_d.jacobian_evaluations);
  EXPECT_EQ(stats.rhs_evaluations, stats_d.rhs_evaluations);
  ASSERT_EQ(sol.segments.size(), sol_d.segments.size());
  for (std::size_t k = 0; k < sol.segments.size(); ++k) {
    ASSERT_EQ(sol.segments[k].h, sol_d.segments[k].h) << "step " << k;
    for (int c = 0; c < 4; ++c) {
      for (int i = 0; i < 2; ++i) ASSERT_EQ(sol.segments[k].coeff(i, c).a, sol_d.segments[k].coeff(i, c)) << k;
    }
  }
}

TEST(IntegratorTest, JetStateDerivativeFollowsInitialCondition) {
  // For x' = A x, ∂x(t)/∂x0 = exp(tA): the Jet parts carried through Radau must match.
  using J = ceres::Jet<double, 2>;
  IntegratorOptions options;
  options.rtol = 1e-10;
  options.atol = 1e-12;
  Radau5Integrator<J, 2> integ(options);
  DenseSolution<J, 2> sol;
  SolverStats stats;
  Eigen::Matrix<J, 2, 1> x(J(1.0, 0), J(0.5, 1));
  ASSERT_EQ(integ.Advance(DampedRotation(), 0.0, 2.0, 0, &x, &sol, &stats).status, SolverStatus::kOk);
  const Eigen::Vector2d e0 = DampedRotation::Exact(2.0, Eigen::Vector2d(1, 0));
  const Eigen::Vector2d e1 = DampedRotation::Exact(2.0, Eigen::Vector2d(0, 1));
  for (int i = 0; i < 2; ++i) {
    // Global error of the value ~rtol; the derivative parts obey the same linear scheme.
    EXPECT_NEAR(x(i).v(0), e0(i), 1e-8);
    EXPECT_NEAR(x(i).v(1), e1(i), 1e-8);
  }
}

// q'' = −p0 sin q − p1 q' + cos t: nonlinear, non-autonomous and forced. Jet
// parts 0, 1 seed the initial state, 2, 3 the parameters p0, p1. Declared with
// and without its second-order structure (integrator.h, PositionStates), the
// two are one system: the position-eliminated sensitivity solve and the full
// 3N one must give the same derivative parts.
struct ForcedPendulum {
  using J = ceres::Jet<double, 4>;
  J p0 = J(4.0, 2), p1 = J(0.3, 3);
  void ValueDerivative(double t, const Eigen::Vector2d& x, Eigen::Vector2d* dx) const {
    (*dx)(0) = x(1);
    (*dx)(1) = -p0.a * std::sin(x(0)) - p1.a * x(1) + std::cos(t);
  }
  void ValueJacobian(double, const Eigen::Vector2d& x, Eigen::Matrix2d* jac) const {
    *jac << 0.0, 1.0, -p0.a * std::cos(x(0)), -p1.a;
  }
  void ParameterDerivative(double t, const Eigen::Vector2d& x, Eigen::Matrix<J, 2, 1>* dx) const {
    (*dx)(0) = J(x(1));
    (*dx)(1) = -p0 * std::sin(x(0)) - p1 * x(1) + J(std::cos(t));
  }
};
struct ForcedPendulumDeclared : ForcedPendulum {
  static constexpr int kPositionStates = 1;
};

TEST(IntegratorTest, PositionEliminatedSensitivitiesEqualTheFullStageSolve) {
  using J = ForcedPendulum::J;
  static_assert(internal::PositionStates<ForcedPendulumDeclared>::value == 1);
  static_assert(internal::PositionStates<ForcedPendulum>::value == 0);
  IntegratorOptions options;
  options.rtol = 1e-10;
  options.atol = 1e-12;
  const auto run = [&options](const auto& system, DenseSolution<J, 2>* sol) {
    Radau5Integrator<J, 2> integ(options);
    SolverStats stats;
    Eigen::Matrix<J, 2, 1> x(J(1.0, 0), J(0.0, 1));
    EXPECT_EQ(integ.Advance(system, 0.0, 5.0, 0, &x, sol, &stats).status, SolverStatus::kOk);
    return x;
  };
  DenseSolution<J, 2> full, eliminated;
  const Eigen::Matrix<J, 2, 1> x_full = run(ForcedPendulum(), &full);
  const Eigen::Matrix<J, 2, 1> x_elim = run(ForcedPendulumDeclared(), &eliminated);
  ASSERT_EQ(full.segments.size(), eliminated.segments.size());
  ASSERT_GT(full.segments.size(), 20u);
  double largest = 0.0, worst = 0.0;
  for (std::size_t s = 0; s < full.segments.size(); ++s) {
    for (int k = 0; k < 4; ++k) {
      for (int i = 0; i < 2; ++i) {
        const J& a = full.segments[s].coeff(i, k);
        const J& b = eliminated.segments[s].coeff(i, k);
        ASSERT_EQ(a.a, b.a);  // the values come from the same double Newton iteration
        largest = std::max(largest, a.v.cwiseAbs().maxCoeff());
        worst = std::max(worst, (a.v - b.v).cwiseAbs().maxCoeff());
      }
    }
  }
  // Two exact solves of one linear system per step differ by rounding only.
  EXPECT_GT(largest, 0.1);
  EXPECT_LT(worst, 1e-12 * largest) << "largest derivative part " << largest;
  // And both are the sensitivities of the solution: a central difference in p0.
  const auto q_end = [&options](double p0) {
    ForcedPendulumDeclared system;
    system.p0 = J(p0, 2);
    Radau5Integrator<J, 2> integ(options);
    DenseSolution<J, 2> sol;
    SolverStats stats;
    Eigen::Matrix<J, 2, 1> x(J(1.0, 0), J(0.0, 1));
    integ.Advance(system, 0.0, 5.0, 0, &x, &sol, &stats);
    return x(0).a;
  };
  const double dp = 1e-4;
  const double fd = (q_end(4.0 + dp) - q_end(4.0 - dp)) / (2 * dp);
  EXPECT_NEAR(x_elim(0).v(2), fd, 1e-6 * std::abs(fd) + 1e-8);
  EXPECT_NEAR(x_full(0).v(2), fd, 1e-6 * std::abs(fd) + 1e-8);
}

// ---------------------------------------------------------------------------
// FixedLU

template <int N>
void CheckRandomSolves(std::mt19937* rng) {
  std::normal_distribution<double> normal;
  for (int trial = 0; trial < 200; ++trial) {
    Eigen::Matrix<double, N, N> a;
    Eigen::Matrix<double, N, 1> b;
    for (int i = 0; i < N; ++i) {
      b(i) = normal(*rng);
      for (int j = 0; j < N; ++j) a(i, j) = normal(*rng);
    }
    FixedLU<N> lu;
    ASSERT_TRUE(lu.Factor(a));
    Eigen::Matrix<double, N, 1> x = b;
    lu.SolveInPlace(x);
    const Eigen::Matrix<double, N, 1> ref = a.partialPivLu().solve(b);
    const Eigen::JacobiSVD<Eigen::Matrix<double, N, N>> svd(a);
    const double cond = svd.singularValues()(0) / svd.singularValues()(N - 1);
    // Backward-stable LU: relative forward error ≲ N·eps·cond; allow 10× that.
    const double tol = 10.0 * N * 2.2e-16 * cond;
    EXPECT_LT((x - ref).norm(), tol * ref.norm()) << "N = " << N << ", cond = " << cond;
    EXPECT_LT((a * x - b).norm(), 10.0 * N * 2.2e-16 * a.norm() * x.norm());

    // Jet right-hand side: the value and each derivative part are solved alike.
    using J = ceres::Jet<double, 2>;
    Eigen::Matrix<double, N, 1> b1, b2;
    for (int i = 0; i < N; ++i) {
      b1(i) = normal(*rng);
      b2(i) = normal(*rng);
    }
    Eigen::Matrix<J, N, 1> bj;
    for (int i = 0; i < N; ++i) {
      bj(i) = J(b(i));
      bj(i).v << b1(i), b2(i);
    }
    lu.SolveInPlace(bj);
    const Eigen::Matrix<double, N, 1> ref1 = a.partialPivLu().solve(b1);
    const Eigen::Matrix<double, N, 1> ref2 = a.partialPivLu().solve(b2);
    Eigen::Matrix<double, N, 1> xa, x1, x2;
    for (int i = 0; i < N; ++i) {
      xa(i) = bj(i).a;
      x1(i) = bj(i).v(0);
      x2(i) = bj(i).v(1);
    }
    // The value part is the double solve, up to Jet division by a pivot being done as
    // a multiplication by its reciprocal (1 ulp per component, amplified by cond).
    EXPECT_LT((xa - x).norm(), tol * x.norm());
    EXPECT_LT((x1 - ref1).norm(), tol * ref1.norm());
    EXPECT_LT((x2 - ref2).norm(), tol * ref2.norm());

    // Three right-hand sides as the rows of one matrix.
    Eigen::Matrix<double, 3, N> rows;
    rows.row(0) = b.transpose();
    rows.row(1) = b1.transpose();
    rows.row(2) = b2.transpose();
    lu.template SolveRowsInPlace<3>(rows);
    EXPECT_LT((rows.row(0).transpose() - ref).norm(), tol * ref.norm());
    EXPECT_LT((rows.row(1).transpose() - ref1).norm(), tol * ref1.norm());
    EXPECT_LT((rows.row(2).transpose() - ref2).norm(), tol * ref2.norm());
  }
}

TEST(LinearSolveTest, FixedLuMatchesEigenOnRandomSystems) {
  std::mt19937 rng(7);
  CheckRandomSolves<1>(&rng);
  CheckRandomSolves<3>(&rng);
  CheckRandomSolves<6>(&rng);
  CheckRandomSolves<12>(&rng);
}

TEST(LinearSolveTest, FixedLuPivotsAndRejectsSingular) {
  // A zero leading entry needs a row swap.
  Eigen::Matrix3d a;
  a << 0, 2, 1, 1, 1, 0, 3, 0, 1;
  FixedLU<3> lu;
  ASSERT_TRUE(lu.Factor(a));
  Eigen::Vector3d x(1, 2, 3);
  lu.SolveInPlace(x);
  EXPECT_LT((a * x - Eigen::Vector3d(1, 2, 3)).norm(), 1e-14);  // entries O(1): rounding
  // Singular: third row = first + second.
  Eigen::Matrix3d s;
  s << 1, 2, 3, 4, 5, 6, 5, 7, 9;
  Eigen::Matrix3d z = Eigen::Matrix3d::Identity();
  z(1, 1) = 0.0;
  EXPECT_FALSE(lu.Factor(z));
  // The exactly-singular integer matrix may leave a rounding-level pivot; the zero
  // column cannot.
  Eigen::Matrix3d zc = s;
  zc.col(1).setZero();
  EXPECT_FALSE(lu.Factor(zc));
  Eigen::Matrix3d nan = Eigen::Matrix3d::Identity();
  nan(0, 0) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(lu.Factor(nan));
  Eigen::Matrix3d inf = Eigen::Matrix3d::Identity();
  inf(2, 0) = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(lu.Factor(inf));
}

}  // namespace integrator_test
}  // namespace scaratune
