// Metric definitions (metrics.h) against analytic values.
//
// Device: backstepping with an exact model (plant model = controller model,
// inertia_scale 1, no friction) gives, per joint, exactly linear error dynamics
//   de1/dt = −k1 e1 + e2,  de2/dt = −k2 e2   (+ M(q)^{-1} tau_dist in de2/dt)
// with e1 = q − qd, x2d = −k1 e1 + dqd, e2 = dq − x2d, whose solution is
//   e2(t) = e2(0) exp(−k2 t)
//   e1(t) = e1(0) exp(−k1 t) + e2(0) (exp(−k1 t) − exp(−k2 t)) / (k2 − k1).
// From rest, e2(0) = k1 e1(0), so e1(t) = e1(0) g(t) with
//   g(t) = (k2 exp(−k1 t) − k1 exp(−k2 t)) / (k2 − k1),  g(0) = 1, g decreasing to 0.
// Every expected value below is computed from these formulas only.
#include "scaratune/metrics/metrics.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>
#include <string>

#include "scaratune/outputs/report.h"
#include "scaratune/simulation/simulator.h"
#include "scaratune/study/spec.h"

namespace scaratune {
namespace metrics_test {

// ---------------------------------------------------------------------------
// Analytic helpers.

struct Gains {
  double k1, k2;
};

// g(t) above.
double G0(const Gains& k, double t) {
  return (k.k2 * std::exp(-k.k1 * t) - k.k1 * std::exp(-k.k2 * t)) / (k.k2 - k.k1);
}
// dg/dt.
double G0Rate(const Gains& k, double t) {
  return k.k1 * k.k2 * (std::exp(-k.k2 * t) - std::exp(-k.k1 * t)) / (k.k2 - k.k1);
}
// Closed-form integrals of exponentials.
double IntExp(double a, double x) { return -std::expm1(-a * x) / a; }  // ∫_0^x exp(−a t) dt
double IntTExp(double a, double x) {                                   // ∫_0^x t exp(−a t) dt
  return (-std::expm1(-a * x) - a * x * std::exp(-a * x)) / (a * a);
}
// ∫_0^x g.
double IntG(const Gains& k, double x) { return (k.k2 * IntExp(k.k1, x) - k.k1 * IntExp(k.k2, x)) / (k.k2 - k.k1); }
// ∫_0^x g².
double IntG2(const Gains& k, double x) {
  const double d = k.k2 - k.k1;
  return (k.k2 * k.k2 * IntExp(2 * k.k1, x) - 2 * k.k1 * k.k2 * IntExp(k.k1 + k.k2, x) +
          k.k1 * k.k1 * IntExp(2 * k.k2, x)) /
         (d * d);
}
// ∫_0^x t g.
double IntTG(const Gains& k, double x) { return (k.k2 * IntTExp(k.k1, x) - k.k1 * IntTExp(k.k2, x)) / (k.k2 - k.k1); }

// Root of f on [a, b] by bisection (f(a), f(b) of opposite signs), to the last bit.
double Bisect(const std::function<double(double)>& f, double a, double b) {
  double fa = f(a);
  const double fb = f(b);
  EXPECT_TRUE((fa <= 0.0 && fb >= 0.0) || (fa >= 0.0 && fb <= 0.0)) << "no bracket on [" << a << ", " << b << "]";
  for (int i = 0; i < 200; ++i) {
    const double m = 0.5 * (a + b);
    if (m <= a || m >= b) break;
    const double fm = f(m);
    if ((fm <= 0.0) == (fa <= 0.0)) {
      a = m;
      fa = fm;
    } else {
      b = m;
    }
  }
  return 0.5 * (a + b);
}

// Inertia matrix of paper Eq. (1), transcribed from the paper as model-and-laws.md gives it (not from model.h).
void PaperInertia(double q2, double M[2][2]) {
  M[0][0] = 0.006012 * std::cos(q2) - 0.00507 * std::sin(q2) + 0.065;
  M[0][1] = M[1][0] = 0.003006 * std::cos(q2) - 0.002535 * std::sin(q2) + 0.02934;
  M[1][1] = 0.02934;
}

// ---------------------------------------------------------------------------
// Simulation helpers.

ControllerParams<double> Backstepping(Gains j1, Gains j2) {
  ControllerParams<double> c;
  c.type = ControllerType::kBackstepping;
  c.backstepping.k1 << j1.k1, j2.k1;
  c.backstepping.k2 << j1.k2, j2.k2;
  return c;
}

SimulationOptions TightOptions(double duration) {
  SimulationOptions o;
  o.duration = duration;
  o.integrator.rtol = 1e-10;
  o.integrator.atol = 1e-12;
  return o;
}

ScenarioOptions StepScenario(std::array<double, 2> target, std::array<double, 4> x0) {
  ScenarioOptions s;
  s.name = "step";
  s.reference.type = ReferenceType::kStep;
  s.reference.target = target;
  s.initial_state = x0;
  return s;  // plant: paper model, inertia_scale 1, no friction (defaults)
}

struct Outcome {
  SimulationResult<double> result;
  RunMetrics metrics;
};

Outcome RunExact(const ScenarioOptions& scenario, const ControllerParams<double>& controller,
                 const SimulationOptions& sim, const MetricsOptions& mopt = MetricsOptions()) {
  Outcome out;
  // Exact model: the controller believes in the plant's own model.
  out.result = Simulate<double>(scenario.plant.model, controller, scenario, sim);
  EXPECT_EQ(out.result.status, SolverStatus::kOk) << out.result.message;
  const ClosedLoop<double> loop(scenario.plant.model, controller, scenario);
  out.metrics = ComputeMetrics(loop, out.result, mopt);
  return out;
}

// |actual − expected| ≤ rel·|expected|.
void ExpectRel(double actual, double expected, double rel, const std::string& what) {
  EXPECT_NEAR(actual, expected, rel * std::abs(expected)) << what;
}

// ---------------------------------------------------------------------------

// Step from rest, two joints with different gains and a negative step on
// joint 2 from a non-zero start: every step metric against the formulas.
TEST(MetricsAnalytic, StepFromRestMatchesLinearErrorDynamics) {
  const Gains k[2] = {{5.0, 40.0}, {4.0, 30.0}};
  const double T = 1.5;
  const std::array<double, 2> q0 = {0.0, 0.3};
  const std::array<double, 2> target = {1.0, -0.2};
  const Outcome o = RunExact(StepScenario(target, {q0[0], q0[1], 0.0, 0.0}), Backstepping(k[0], k[1]), TightOptions(T));
  ASSERT_FALSE(o.metrics.has_disturbance);

  for (int j = 0; j < 2; ++j) {
    SCOPED_TRACE("joint " + std::to_string(j + 1));
    const JointMetrics& m = o.metrics.joints[j];
    const double S = target[j] - q0[j];
    const double A = std::abs(S);
    // progress (q − q0)/S = 1 − g(t): 10 % at g = 0.9, 90 % at g = 0.1.
    const double t10 = Bisect([&](double t) { return G0(k[j], t) - 0.9; }, 0.0, T);
    const double t90 = Bisect([&](double t) { return G0(k[j], t) - 0.1; }, 0.0, T);
    // g is monotone, so the last exit from the 2 % band is its only crossing.
    const double ts = Bisect([&](double t) { return G0(k[j], t) - 0.02; }, 0.0, T);

    // 1e-6 relative: the dense output at rtol 1e-10 is accurate to ~1e-9, far
    // inside this; the metrics' own root finding and quadrature are tighter still.
    ASSERT_TRUE(m.rise_time.has_value());
    ExpectRel(*m.rise_time, t90 - t10, 1e-6, "rise_time");
    ASSERT_TRUE(m.settling_time.has_value());
    ExpectRel(*m.settling_time, ts, 1e-6, "settling_time");
    ASSERT_TRUE(m.overshoot.has_value());
    // Monotone approach: sign(S)(q − target) = −|S| g < 0 throughout, so exactly 0.
    EXPECT_EQ(*m.overshoot, 0.0);
    ExpectRel(m.iae, A * IntG(k[j], T), 1e-6, "iae");
    ExpectRel(m.ise, S * S * IntG2(k[j], T), 1e-6, "ise");
    ExpectRel(m.itae, A * IntTG(k[j], T), 1e-6, "itae");
    // |e(0)| = |S| exactly (the initial state is exact).
    EXPECT_DOUBLE_EQ(m.max_abs_error, A);
    // sse = |S| g(T) is ~1e-3 rad; 1e-9 rad absolute covers the global error of
    // q at rtol 1e-10 / atol 1e-12 with |q| ≤ 1.
    EXPECT_NEAR(m.steady_state_error, A * G0(k[j], T), 1e-9) << "steady_state_error";
    EXPECT_FALSE(m.peak_deviation.has_value());
    EXPECT_FALSE(m.recovery_time.has_value());
    EXPECT_FALSE(m.iae_after.has_value());
  }
  EXPECT_GT(o.metrics.control_energy, 0.0);
}

// A larger settling band moves the settling time to the analytic crossing of the new band.
TEST(MetricsAnalytic, SettlingTimeFollowsBand) {
  const Gains k{5.0, 40.0};
  const double T = 1.5;
  MetricsOptions mopt;
  mopt.settling_band = 0.1;
  const Outcome o = RunExact(StepScenario({1.0, 0.0}, {0, 0, 0, 0}), Backstepping(k, k), TightOptions(T), mopt);
  const double ts = Bisect([&](double t) { return G0(k, t) - 0.1; }, 0.0, T);
  ASSERT_TRUE(o.metrics.joints[0].settling_time.has_value());
  // 1e-6 relative: as in StepFromRestMatchesLinearErrorDynamics.
  ExpectRel(*o.metrics.joints[0].settling_time, ts, 1e-6, "settling_time, band 0.1");
}

// Initial velocity so that e1 changes sign: with k1 = 5, k2 = 40, S = 1 and
// dq1(0) = 75, e2(0) = dq(0) + k1 e1(0) = 70 and
//   e1(t) = exp(−5t) − 2 exp(−40t),
// which peaks where exp(35 t) = 16, at e1 = 0.875·16^(−1/7) (overshoot 58.9 %).
TEST(MetricsAnalytic, OvershootOfSignChangingError) {
  const Gains k{5.0, 40.0};
  const double T = 1.5;
  const Outcome o = RunExact(StepScenario({1.0, 0.0}, {0.0, 0.0, 75.0, 0.0}), Backstepping(k, k), TightOptions(T));
  const JointMetrics& m = o.metrics.joints[0];
  const auto e1 = [](double t) { return std::exp(-5.0 * t) - 2.0 * std::exp(-40.0 * t); };
  const double t_peak = std::log(16.0) / 35.0;
  const double e_peak = 0.875 * std::pow(16.0, -1.0 / 7.0);
  ASSERT_NEAR(e1(t_peak), e_peak, 1e-15);  // the two closed forms agree (rounding only)

  ASSERT_TRUE(m.overshoot.has_value());
  // 1e-6 relative: dense-output accuracy ~1e-9 at rtol 1e-10; the code's maximum search is to ~1e-12.
  ExpectRel(*m.overshoot, 100.0 * e_peak, 1e-6, "overshoot");
  // |e1| is largest at t = 0 (1 > 0.589).
  EXPECT_DOUBLE_EQ(m.max_abs_error, 1.0);
  // progress = 1 + e1: 10 % at e1 = −0.9, 90 % at e1 = −0.1, both before the peak (e1 increasing there).
  const double t10 = Bisect([&](double t) { return e1(t) + 0.9; }, 0.0, t_peak);
  const double t90 = Bisect([&](double t) { return e1(t) + 0.1; }, 0.0, t_peak);
  ASSERT_TRUE(m.rise_time.has_value());
  ExpectRel(*m.rise_time, t90 - t10, 1e-6, "rise_time");  // 1e-6: as above
  // Last exit from |e1| ≤ 0.02 is on the decaying positive tail (e1 decreasing after the peak).
  const double ts = Bisect([&](double t) { return e1(t) - 0.02; }, t_peak, T);
  ASSERT_TRUE(m.settling_time.has_value());
  ExpectRel(*m.settling_time, ts, 1e-6, "settling_time");  // 1e-6: as above
  // ∫|e1|: e1 < 0 before its zero at ln(2)/35, > 0 after.
  const double t0 = std::log(2.0) / 35.0;
  const auto F = [](double t) { return IntExp(5.0, t) - 2.0 * IntExp(40.0, t); };  // ∫_0^t e1
  const double iae = -F(t0) + (F(T) - F(t0));
  // 1e-6 relative: quadrature split at the sign change is exact to ~1e-12; dense output ~1e-9.
  ExpectRel(m.iae, iae, 1e-6, "iae (with a sign change)");

  // Joint 2 stays at rest at its target (S = 0): step metrics are null, errors vanish.
  const JointMetrics& m2 = o.metrics.joints[1];
  EXPECT_FALSE(m2.rise_time.has_value());
  EXPECT_FALSE(m2.settling_time.has_value());
  EXPECT_FALSE(m2.overshoot.has_value());
  // Analytically e ≡ 0 for joint 2 (q2 = 0 makes C dq vanish); only rounding remains.
  EXPECT_LT(m2.max_abs_error, 1e-12);
  EXPECT_LT(m2.iae, 1e-12);
}

// The same shape for a negative step (S = −0.5 from q2(0) = 0.3): e1(0) = 0.5 and
// dq2(0) = −37.5 give e2(0) = −35, so e1(t) = −0.5 (exp(−5t) − 2 exp(−40t)) and
// sign(S)(q − target) = −e1 peaks at 0.5 · 0.875·16^(−1/7): the same 58.9 %.
TEST(MetricsAnalytic, OvershootOfNegativeStep) {
  const Gains k{5.0, 40.0};
  const Outcome o = RunExact(StepScenario({0.0, -0.2}, {0.0, 0.3, 0.0, -37.5}), Backstepping(k, k), TightOptions(1.5));
  const JointMetrics& m = o.metrics.joints[1];
  ASSERT_TRUE(m.overshoot.has_value());
  // 1e-6 relative: as in OvershootOfSignChangingError.
  ExpectRel(*m.overshoot, 100.0 * 0.875 * std::pow(16.0, -1.0 / 7.0), 1e-6, "overshoot, negative step");
  EXPECT_DOUBLE_EQ(m.max_abs_error, 0.5);
}

// A horizon too short for the 90 % point and for the band: both metrics are null,
// while the overshoot (0: monotone approach) is still defined.
TEST(MetricsAnalytic, RiseAndSettlingNullWhenNotReached) {
  const Gains k{5.0, 40.0};
  const double T = 0.3;
  ASSERT_GT(G0(k, T), 0.1);  // progress 1 − g(T) < 90 % at the horizon
  const Outcome o = RunExact(StepScenario({1.0, 0.0}, {0, 0, 0, 0}), Backstepping(k, k), TightOptions(T));
  const JointMetrics& m = o.metrics.joints[0];
  EXPECT_FALSE(m.rise_time.has_value());
  EXPECT_FALSE(m.settling_time.has_value());
  ASSERT_TRUE(m.overshoot.has_value());
  EXPECT_EQ(*m.overshoot, 0.0);
  const nlohmann::json j = ToJson(m);
  EXPECT_TRUE(j.at("rise_time").is_null());
  EXPECT_TRUE(j.at("settling_time").is_null());
}

// Peak torque of a step from rest. With q2 ≡ 0 (joint 2 at rest at its target)
// C(q, dq) dq = 0 for the paper model (every entry carries sin q2), so
// tau = M(0) [ddq1, 0]ᵀ with ddq1 = d²e1/dt² = −S k1 k2 (k1 e^{−k1 t} − k2 e^{−k2 t})/(k2 − k1).
// |k1 e^{−k1 t} − k2 e^{−k2 t}| starts at k2 − k1 and its later positive lobe
// stays below k1, so for k2 − k1 > k1 the peak is at t = 0:
// |tau_j|max = |M_j1(0)| k1 k2 |S|.
TEST(MetricsAnalytic, PeakTorqueOfStepIsInitialTorque) {
  const Gains k{5.0, 40.0};
  ASSERT_GT(k.k2 - k.k1, k.k1);  // the condition for the t = 0 peak
  const double S = 0.8;
  const Outcome o = RunExact(StepScenario({S, 0.0}, {0, 0, 0, 0}), Backstepping(k, k), TightOptions(1.0));
  double M[2][2];
  PaperInertia(0.0, M);
  // 1e-9 relative: the peak is attained at t = 0, where the state is exact; only rounding differs.
  ExpectRel(o.metrics.joints[0].peak_torque, M[0][0] * k.k1 * k.k2 * S, 1e-9, "peak_torque 1");
  ExpectRel(o.metrics.joints[1].peak_torque, M[1][0] * k.k1 * k.k2 * S, 1e-9, "peak_torque 2");
  // S_2 = 0: no step metrics for joint 2.
  EXPECT_FALSE(o.metrics.joints[1].rise_time.has_value());
  EXPECT_FALSE(o.metrics.joints[1].settling_time.has_value());
  EXPECT_FALSE(o.metrics.joints[1].overshoot.has_value());
}

// Constant torque: with a tiny torque limit both joints saturate for the
// whole run, so |tau_j| = limit_j and control_energy = (l1² + l2²) T.
TEST(MetricsAnalytic, ControlEnergyOfSaturatedTorque) {
  const Gains k{5.0, 40.0};
  const double T = 1.0;
  const std::array<double, 2> limit = {1e-3, 2e-3};
  ScenarioOptions s = StepScenario({1.0, 1.0}, {0, 0, 0, 0});
  s.actuator.torque_limit = limit;
  const ControllerParams<double> c = Backstepping(k, k);
  const Outcome o = RunExact(s, c, TightOptions(T));

  // Check the assumption on the computed trajectory: the unsaturated law stays beyond the limit.
  const DenseSolution<double, 4>& sol = o.result.solution;
  for (int i = 0; i <= 2000; ++i) {
    const double t = T * i / 2000.0;
    const Eigen::Vector4d x = sol.Evaluate(t);
    ControllerInput<double> in;
    in.q = x.head<2>();
    in.dq = x.tail<2>();
    in.ref = EvaluateReference(s.reference, t);
    const Eigen::Vector2d raw = ControllerTorque(s.plant.model, c, t, c.t1, in);
    ASSERT_GT(std::abs(raw(0)), limit[0]) << "joint 1 leaves saturation at t = " << t;
    ASSERT_GT(std::abs(raw(1)), limit[1]) << "joint 2 leaves saturation at t = " << t;
  }
  // Clamp returns the limit itself.
  EXPECT_EQ(o.metrics.joints[0].peak_torque, limit[0]);
  EXPECT_EQ(o.metrics.joints[1].peak_torque, limit[1]);
  // 1e-12 relative: Gauss quadrature of a constant is exact up to summation rounding over the steps.
  ExpectRel(o.metrics.control_energy, (limit[0] * limit[0] + limit[1] * limit[1]) * T, 1e-12, "control_energy");
  // At the limit all the time, never changing sign (the raw law stays beyond the limit, checked above).
  for (int j = 0; j < 2; ++j) {
    EXPECT_NEAR(o.metrics.joints[j].saturation_fraction, 1.0, 1e-12) << "joint " << j + 1;
    EXPECT_EQ(o.metrics.joints[j].torque_reversals, 0.0) << "joint " << j + 1;
  }
}

// Bang-bang by hand: tau = clamp(A sin(2π f t), ±L) over T = (n + 1/4)/f.
// Every quarter period spends asin(L'/A)/(2π f) below L', so the share at
// the limit is 1 − (2/π) asin(L'/A), L' the threshold; the zeros inside (0, T) are
// k/(2f), k = 1..2n, so 2n sign changes.
TEST(MetricsTorqueActivity, ClampedSineMatchesTheHandCount) {
  const double A = 10.0, L = 3.0, f = 25.0;
  const int n = 12;
  const double T = (n + 0.25) / f;
  const auto tau = [&](double t) { return std::clamp(A * std::sin(2.0 * M_PI * f * t), -L, L); };
  internal::TorqueActivity activity(L);
  const double h = 1.0 / (7.3 * f);  // steps not aligned with the period
  for (double a = 0.0; a < T; a += h) activity.AddStep(tau, a, std::min(a + h, T));
  // "At the limit" is |tau| ≥ L (1 − 1e-9) (metrics.h), which moves the share by ~2e-10 here.
  EXPECT_NEAR(activity.time_at_limit() / T, 1.0 - 2.0 / M_PI * std::asin(L * (1.0 - 1e-9) / A), 1e-12);
  EXPECT_EQ(activity.sign_changes(), 2 * n);
  // Without a limit nothing counts as saturated; the sign changes stay.
  internal::TorqueActivity unlimited(std::nullopt);
  for (double a = 0.0; a < T; a += h) unlimited.AddStep(tau, a, std::min(a + h, T));
  EXPECT_EQ(unlimited.time_at_limit(), 0.0);
  EXPECT_EQ(unlimited.sign_changes(), 2 * n);
}

// The band of torque_reversals, by hand on [0, 2] with a cosine of peak ~1 (zeros at
// 0.25, 0.75, 1.25, 1.75: four crossings of ±δ for any δ < 1):
//  - 1 + cos(2πt) − 0.002 dips to −0.002 at t = 0.5 and 1.5: four sign changes,
//    no reversal for δ = 0.01;
//  - cos(2πt) + 0.004 sin(2π·500 t) chatters across zero around each zero of the
//    cosine (slope 2π there against the ripple's 0.004·2π·500 = 4π): more sign
//    changes than four; four reversals for δ = 0.01 (the ripple's swing, 0.008,
//    is less than the band's width 2δ);
//  - a ripple of amplitude 0.5 around zero, sin(2π·25 t + 0.3)/2: each of its 100
//    zeros in (0, 2), at t = (k − 0.3/π)/50, is a reversal for δ = 0.01 as for δ = 0.
TEST(MetricsTorqueActivity, ReversalsCountCrossingsOfTheBandNotGrazesOfZero) {
  const double T = 2.0, h = 1.0 / 731.0;  // steps not aligned with any period
  const auto count = [&](const std::function<double(double)>& tau, double band) {
    internal::TorqueActivity activity(std::nullopt, band);
    for (double a = 0.0; a < T; a += h) activity.AddStep(tau, a, std::min(a + h, T));
    return activity.sign_changes();
  };
  const auto dip = [](double t) { return 1.0 + std::cos(2.0 * M_PI * t) - 0.002; };
  const auto chatter = [](double t) { return std::cos(2.0 * M_PI * t) + 0.004 * std::sin(2.0 * M_PI * 500.0 * t); };
  const auto ripple = [](double t) { return 0.5 * std::sin(2.0 * M_PI * 25.0 * t + 0.3); };
  EXPECT_EQ(count(dip, 0.0), 4);
  EXPECT_EQ(count(dip, 0.01), 0);
  EXPECT_GT(count(chatter, 0.0), 4);
  EXPECT_EQ(count(chatter, 0.01), 4);
  EXPECT_EQ(count(ripple, 0.0), 100);
  EXPECT_EQ(count(ripple, 0.01), 100);
}

// The band is a fraction of the run's own peak torque (metrics block, default 0.01):
// a lightly damped PCH step whose torque settles to zero through ever smaller
// oscillations counts, with the band 0, the sign changes of every one of them, and
// with the default band only those of more than 1 % of the peak.
TEST(MetricsTorqueActivity, BandIsAFractionOfThePeakTorque) {
  ScenarioOptions s = StepScenario({1.0, 1.0}, {0, 0, 0, 0});
  ControllerParams<double> c;
  c.type = ControllerType::kPch;
  c.pch.KP = {2.0, 2.0};
  c.pch.KD = {0.05, 0.05};
  MetricsOptions zero, fraction;
  zero.torque_reversal_band = 0.0;
  ASSERT_EQ(fraction.torque_reversal_band, 0.01) << "the documented default";
  const Outcome o = RunExact(s, c, TightOptions(10.0));
  const ClosedLoop<double> loop(s.plant.model, c, s);
  const RunMetrics every = ComputeMetrics(loop, o.result, zero);
  const RunMetrics banded = ComputeMetrics(loop, o.result, fraction);
  EXPECT_EQ(banded.joints[0].torque_reversals, o.metrics.joints[0].torque_reversals) << "the default";
  for (int j = 0; j < 2; ++j) {
    SCOPED_TRACE("joint " + std::to_string(j + 1));
    EXPECT_GT(every.joints[j].torque_reversals, banded.joints[j].torque_reversals);
    EXPECT_GT(banded.joints[j].torque_reversals, 0.0);
    // By hand on the sampled torque: the same count from the dense solution.
    long expected = 0;
    int side = 0;
    const double delta = 0.01 * banded.joints[j].peak_torque;
    for (const Segment<double, 4>& seg : o.result.solution.segments) {
      for (int i = 0; i <= internal::TorqueActivity::kSamples; ++i) {
        const double t = i == internal::TorqueActivity::kSamples
                             ? seg.t_end
                             : seg.t0 + (seg.t_end - seg.t0) * i / internal::TorqueActivity::kSamples;
        const double tau = loop.AppliedTorque(t, seg.Evaluate(t), o.result.modes[seg.mode])(j);
        const int now = tau > delta ? 1 : tau < -delta ? -1 : 0;
        if (now != 0 && side != 0 && now != side) ++expected;
        if (now != 0) side = now;
      }
    }
    EXPECT_EQ(banded.joints[j].torque_reversals, static_cast<double>(expected) / 10.0);
  }
}

// Smooth case, closed loop: exact backstepping on the cosine of joint 1
// (q2 ≡ 0, so C(q, dq) dq = 0), started on the reference, tracks it exactly;
// tau = M(:, 1)(0) · ω² cos(ω t), both joints. With ω = π: no sign change
// before t = 0.5 (0 reversals on a 0.4 s horizon), two on [0, 2] (1 per
// second); no torque limit, so no saturation.
TEST(MetricsTorqueActivity, ExactCosineTrackingReversesAtTheZerosOfTheAcceleration) {
  const Gains k{50.0, 400.0};
  ScenarioOptions s;
  s.name = "track";
  s.reference.type = ReferenceType::kCosine;
  s.reference.offset = {1.0, 0.0};
  s.reference.amplitude = {1.0, 0.0};
  s.reference.omega = M_PI;
  for (const auto& [T, reversals] : {std::pair<double, double>{0.4, 0.0}, {2.0, 1.0}}) {
    SCOPED_TRACE("T = " + std::to_string(T));
    const Outcome o = RunExact(s, Backstepping(k, k), TightOptions(T));
    for (int j = 0; j < 2; ++j) {
      EXPECT_EQ(o.metrics.joints[j].saturation_fraction, 0.0) << "joint " << j + 1;
      EXPECT_EQ(o.metrics.joints[j].torque_reversals, reversals) << "joint " << j + 1;
    }
  }
}

// Cosine reference, exact model, start off the reference: the error obeys the
// same linear dynamics (e1(0) = q(0) − qd(0), dqd(0) = 0 so e2(0) = k1 e1(0)),
// so iae = |e1(0)| ∫g; step metrics are null for a non-step reference.
TEST(MetricsAnalytic, CosineReferenceErrorAndNullStepMetrics) {
  const Gains k{5.0, 40.0};
  const double T = 1.5;
  ScenarioOptions s;
  s.name = "track";
  s.reference.type = ReferenceType::kCosine;  // qd = (1, 0.5) − (1, 0.5) cos(π t): qd(0) = 0
  s.initial_state = {0.1, -0.05, 0.0, 0.0};
  const Outcome o = RunExact(s, Backstepping(k, k), TightOptions(T));
  const double e0[2] = {0.1, -0.05};
  for (int j = 0; j < 2; ++j) {
    SCOPED_TRACE("joint " + std::to_string(j + 1));
    const JointMetrics& m = o.metrics.joints[j];
    EXPECT_FALSE(m.rise_time.has_value());
    EXPECT_FALSE(m.settling_time.has_value());
    EXPECT_FALSE(m.overshoot.has_value());
    // 1e-6 relative: dense output at rtol 1e-10 (|q| ≤ 2 here).
    ExpectRel(m.iae, std::abs(e0[j]) * IntG(k, T), 1e-6, "iae");
    ExpectRel(m.ise, e0[j] * e0[j] * IntG2(k, T), 1e-6, "ise");
    ExpectRel(m.itae, std::abs(e0[j]) * IntTG(k, T), 1e-6, "itae");
    EXPECT_DOUBLE_EQ(m.max_abs_error, std::abs(e0[j]));
  }
}

// One step [t0, t0 + h] of a dense solution whose joint-1 angle is target + e(θ),
// e(θ) = Σ e_k θ^k (integrator.h, Segment); joint 2 and the velocities zero.
Segment<double, 4> HandMadeStep(double t0, double h, std::array<double, 4> e, double target) {
  Segment<double, 4> seg;
  seg.t0 = t0;
  seg.h = h;
  seg.t_end = t0 + h;
  seg.coeff.setZero();
  for (int k = 0; k < 4; ++k) seg.coeff(0, k) = e[k];
  seg.coeff(0, 0) += target;
  return seg;
}

// A step response's error on one step of the dense output is a cubic in θ;
// ComputeMetrics takes its roots and extrema from the cubic. One hand-made
// step with e(θ) = c (θ − 0.30)(θ − 0.32)(θ − 2) on [t0, t0 + h]: its two
// roots in the step are 0.02·h apart (an eighth of a step between samples
// would hold both), and |e| peaks between them. Expected values: the
// expanded polynomial integrated term by term, and max |e| from the roots of
// e' by the quadratic formula.
TEST(MetricsStepCubic, RootsAndExtremaComeFromTheCubic) {
  const double t0 = 0.4, h = 0.5, c = 3.0, target = 0.7;
  // e(θ) = c (θ³ − 2.62 θ² + (0.096 + 1.24) θ − 0.192).
  const double a[4] = {-0.192 * c, 1.336 * c, -2.62 * c, c};
  ScenarioOptions scenario = StepScenario({target, 0.0}, {0, 0, 0, 0});
  SimulationResult<double> run;
  run.solution.segments = {HandMadeStep(t0, h, {a[0], a[1], a[2], a[3]}, target)};
  run.modes.resize(1);
  const ClosedLoop<double> loop(ModelType::kPaper, Backstepping({5.0, 40.0}, {5.0, 40.0}), scenario);
  MetricSet wanted;
  for (const char* name : {"iae", "itae", "ise", "max_abs_error", "overshoot"}) ASSERT_TRUE(wanted.Add(name));
  const JointMetrics m = ComputeMetrics(loop, run, MetricsOptions(), wanted).joints[0];

  // ∫ θ^k over [u, v], and the error's ∫ e dt and ∫ e t dt there (t = t0 + hθ).
  const auto moment = [](int k, double u, double v) { return (std::pow(v, k + 1) - std::pow(u, k + 1)) / (k + 1); };
  const auto e_dt = [&](double u, double v) {
    double sum = 0.0;
    for (int k = 0; k < 4; ++k) sum += a[k] * moment(k, u, v);
    return h * sum;
  };
  const auto e_t_dt = [&](double u, double v) {
    double sum = 0.0;
    for (int k = 0; k < 4; ++k) sum += a[k] * (t0 * moment(k, u, v) + h * moment(k + 1, u, v));
    return h * sum;
  };
  const double iae = std::abs(e_dt(0.0, 0.30)) + std::abs(e_dt(0.30, 0.32)) + std::abs(e_dt(0.32, 1.0));
  const double itae = std::abs(e_t_dt(0.0, 0.30)) + std::abs(e_t_dt(0.30, 0.32)) + std::abs(e_t_dt(0.32, 1.0));
  double ise = 0.0;  // e² has coefficients Σ a_i a_k at θ^(i+k)
  for (int i = 0; i < 4; ++i) {
    for (int k = 0; k < 4; ++k) ise += a[i] * a[k] * moment(i + k, 0.0, 1.0);
  }
  ise *= h;
  const auto e = [&](double th) { return a[0] + th * (a[1] + th * (a[2] + th * a[3])); };
  // e' = 3c θ² − 5.24c θ + 1.336c.
  const double disc = std::sqrt(5.24 * 5.24 - 12.0 * 1.336);
  const double crit[2] = {(5.24 - disc) / 6.0, (5.24 + disc) / 6.0};
  ASSERT_GT(crit[0], 0.30);  // the local maximum between the close roots
  ASSERT_LT(crit[0], 0.32);
  ASSERT_GT(crit[1], 1.0);  // the other critical point lies beyond the step
  const double max_abs = std::max({std::abs(e(0.0)), std::abs(e(1.0)), std::abs(e(crit[0]))});
  ASSERT_EQ(max_abs, std::abs(e(1.0)));  // |e(1)| = 1.428 > |e(0)| = 0.576
  const double peak = std::max({e(0.0), e(1.0), e(crit[0])});  // overshoot: max of (q − target), S > 0
  ASSERT_EQ(peak, e(crit[0]));

  // 1e-12 relative: closed forms on both sides, rounding only.
  ExpectRel(m.iae, iae, 1e-12, "iae");
  ExpectRel(m.itae, itae, 1e-12, "itae");
  ExpectRel(m.ise, ise, 1e-12, "ise");
  ExpectRel(m.max_abs_error, max_abs, 1e-12, "max_abs_error");
  ASSERT_TRUE(m.overshoot.has_value());
  ExpectRel(*m.overshoot, 100.0 * peak / target, 1e-12, "overshoot");
  // Without the split the middle piece's area would count with the wrong sign.
  EXPECT_GT(iae - std::abs(e_dt(0.0, 1.0)), 1e-6);
}

// Settling and recovery on two hand-made steps of a unit step response:
// e = 3 (θ − 0.2)(θ − 0.5)(θ − 0.8) on [0, 0.5] is outside the 2 % band at
// both ends and at both extrema (±0.031), then e = 0.24 (1 − θ)³ on [0.5, 1]
// (continuous at t = 0.5) decays through it once, at 0.24 (1 − θ)³ = 0.02. Recovery after a disturbance at
// t_d = 0.6 (inside the second step) is the same crossing of the 1e-3 band.
TEST(MetricsStepCubic, SettlingAndRecoveryAreTheLastCrossingOfTheBand) {
  ScenarioOptions scenario = StepScenario({1.0, 0.0}, {0, 0, 0, 0});
  Disturbance d;
  d.joint = 0;
  d.start = 0.6;
  d.torque = 1e-3;
  scenario.disturbances.push_back(d);
  SimulationResult<double> run;
  // 3 (θ − 0.2)(θ − 0.5)(θ − 0.8) = 3 θ³ − 4.5 θ² + 1.98 θ − 0.24; 0.24 (1 − θ)³.
  run.solution.segments = {HandMadeStep(0.0, 0.5, {-0.24, 1.98, -4.5, 3.0}, 1.0),
                           HandMadeStep(0.5, 0.5, {0.24, -0.72, 0.72, -0.24}, 1.0)};
  run.modes.resize(1);
  const ClosedLoop<double> loop(ModelType::kPaper, Backstepping({5.0, 40.0}, {5.0, 40.0}), scenario);
  MetricSet wanted;
  for (const char* name : {"settling_time", "recovery_time"}) ASSERT_TRUE(wanted.Add(name));
  const MetricsOptions options;  // settling band 2 % of |S| = 1, disturbance band 1e-3 rad
  const JointMetrics m = ComputeMetrics(loop, run, options, wanted).joints[0];
  const double settle = 0.5 + 0.5 * (1.0 - std::cbrt(options.settling_band / 0.24));
  const double exit = 0.5 + 0.5 * (1.0 - std::cbrt(options.disturbance_band / 0.24));
  ASSERT_TRUE(m.settling_time.has_value());
  EXPECT_NEAR(*m.settling_time, settle, 1e-14);
  ASSERT_TRUE(m.recovery_time.has_value());
  EXPECT_NEAR(*m.recovery_time, exit - d.start, 1e-14);
}

// ---------------------------------------------------------------------------
// Disturbances. At rest at the target q = 0 the closed loop stays exactly at
// rest until a torque d enters joint 1 at t_d. To first order in the (tiny)
// displacement of q2, M(q)^{-1} ≈ M(0)^{-1}, so de2/dt = −k2 e2 + w_j with
// w = M(0)^{-1} [d, 0]ᵀ, and for τ = t − t_d:
//   e_j = w_j/(k1 k2) · (1 − g(τ))               while the torque acts,
//   e_j = w_j/(k1 k2) · (g(τ − Δ) − g(τ))        after a pulse of length Δ.
// Accuracy of these formulas: |q2| ≤ 1.6e-5 rad, and w_j(q2) = (M(q2)^{-1} [d, 0]ᵀ)_j
// changes with q2 by d ln|w_1|/dq2 ≈ −0.015 and d ln|w_2|/dq2 ≈ −0.093 per rad at
// q2 = 0 (from the coefficients of M), so the first-order model is off by
// ≤ 0.093 · 1.6e-5 ≈ 1.5e-6 relative.

constexpr double kDist = 1e-4;  // N·m
constexpr double kTd = 0.5, kTe = 0.7, kHorizon = 2.0;
constexpr double kLinearRel = 1e-5;  // ~7x the 1.5e-6 first-order modelling error estimated above

std::array<double, 2> DisturbanceGain() {  // w / d
  double M[2][2];
  PaperInertia(0.0, M);
  const double det = M[0][0] * M[1][1] - M[0][1] * M[1][0];
  return {M[1][1] / det, -M[1][0] / det};
}

ScenarioOptions RestWithDisturbance(std::optional<double> end) {
  ScenarioOptions s = StepScenario({0.0, 0.0}, {0, 0, 0, 0});
  Disturbance d;
  d.joint = 0;
  d.start = kTd;
  d.end = end;
  d.torque = kDist;
  s.disturbances.push_back(d);
  return s;
}

SimulationOptions DisturbanceOptions() {
  SimulationOptions o = TightOptions(kHorizon);
  o.integrator.atol = 1e-16;  // the state is ~1e-5 rad: keep its relative accuracy ~1e-9
  return o;
}

TEST(MetricsDisturbance, PulseRecoversWithAnalyticMetrics) {
  const Gains k{5.0, 40.0};
  MetricsOptions mopt;
  mopt.disturbance_band = 1e-6;  // rad
  const Outcome o = RunExact(RestWithDisturbance(kTe), Backstepping(k, k), DisturbanceOptions(), mopt);
  ASSERT_TRUE(o.metrics.has_disturbance);
  const double Delta = kTe - kTd, Tr = kHorizon - kTd;
  const auto h = [&](double tau) { return tau <= Delta ? 1.0 - G0(k, tau) : G0(k, tau - Delta) - G0(k, tau); };
  // The peak of h is after the pulse, where h' = g'(τ − Δ) − g'(τ) changes sign.
  const double tau_peak = Bisect([&](double tau) { return G0Rate(k, tau - Delta) - G0Rate(k, tau); }, Delta, Tr);
  const double h_peak = h(tau_peak);
  const double h_integral = Delta - IntG(k, Tr) + IntG(k, Tr - Delta);  // ∫_0^Tr h
  const std::array<double, 2> wd = DisturbanceGain();
  // Premise of the first-order model: q2 (equal to its error, target 0) stays within 1.6e-5 rad.
  ASSERT_LE(o.metrics.joints[1].max_abs_error, 1.6e-5);
  for (int j = 0; j < 2; ++j) {
    SCOPED_TRACE("joint " + std::to_string(j + 1));
    const JointMetrics& m = o.metrics.joints[j];
    const double scale = std::abs(wd[j] * kDist) / (k.k1 * k.k2);
    ASSERT_GT(scale * h_peak, 2.0 * mopt.disturbance_band);  // the band is really left
    ASSERT_TRUE(m.peak_deviation && m.recovery_time && m.iae_after);
    ExpectRel(*m.peak_deviation, scale * h_peak, kLinearRel, "peak_deviation");
    ExpectRel(*m.iae_after, scale * h_integral, kLinearRel, "iae_after");
    // Re-entry into the band on the decaying tail (h decreasing after its peak).
    const double level = mopt.disturbance_band / scale;
    ASSERT_LT(h(Tr), level);
    const double tau_rec = Bisect([&](double tau) { return h(tau) - level; }, tau_peak, Tr);
    // On the tail e ∝ exp(−k1 τ): a relative error ε of h moves the crossing by ε/k1 s.
    EXPECT_NEAR(*m.recovery_time, tau_rec, kLinearRel / k.k1) << "recovery_time";
    // e ≡ 0 exactly before t_d, so the whole-run integral equals the one after t_d.
    EXPECT_DOUBLE_EQ(m.iae, *m.iae_after);
    EXPECT_DOUBLE_EQ(m.max_abs_error, *m.peak_deviation);
    // S = 0: no step metrics.
    EXPECT_FALSE(m.rise_time.has_value());
  }
  // JSON: the disturbance keys appear, with numbers.
  const nlohmann::json j = ToJson(o.metrics.joints[0]);
  EXPECT_TRUE(j.at("peak_deviation").is_number());
  EXPECT_TRUE(j.at("recovery_time").is_number());
  EXPECT_TRUE(j.at("iae_after").is_number());
}

TEST(MetricsDisturbance, PersistentDisturbanceNeverRecovers) {
  const Gains k{5.0, 40.0};
  MetricsOptions mopt;
  mopt.disturbance_band = 1e-6;  // rad, below the final offset w/(k1 k2)(1 − g) ≈ 1.4e-5 rad
  const Outcome o = RunExact(RestWithDisturbance(std::nullopt), Backstepping(k, k), DisturbanceOptions(), mopt);
  const double Tr = kHorizon - kTd;
  const std::array<double, 2> wd = DisturbanceGain();
  // Premise of the first-order model: q2 (equal to its error, target 0) stays within 1.6e-5 rad.
  ASSERT_LE(o.metrics.joints[1].max_abs_error, 1.6e-5);
  for (int j = 0; j < 2; ++j) {
    SCOPED_TRACE("joint " + std::to_string(j + 1));
    const JointMetrics& m = o.metrics.joints[j];
    const double scale = std::abs(wd[j] * kDist) / (k.k1 * k.k2);
    ASSERT_GT(scale * (1.0 - G0(k, Tr)), 5.0 * mopt.disturbance_band);  // ends well outside the band
    EXPECT_FALSE(m.recovery_time.has_value());
    ASSERT_TRUE(m.peak_deviation && m.iae_after);
    // 1 − g increases monotonically: the peak is at the horizon.
    ExpectRel(*m.peak_deviation, scale * (1.0 - G0(k, Tr)), kLinearRel, "peak_deviation");
    ExpectRel(*m.iae_after, scale * (Tr - IntG(k, Tr)), kLinearRel, "iae_after");
    ExpectRel(m.steady_state_error, scale * (1.0 - G0(k, Tr)), kLinearRel, "steady_state_error");
  }
  const nlohmann::json j = ToJson(o.metrics.joints[0]);
  ASSERT_TRUE(j.contains("recovery_time"));
  EXPECT_TRUE(j.at("recovery_time").is_null());
  EXPECT_TRUE(j.at("iae_after").is_number());
}

// If |e| never leaves a (wide) band after t_d, it "holds to the end" from t_d: recovery 0.
TEST(MetricsDisturbance, NeverLeavingTheBandMeansZeroRecovery) {
  const Gains k{5.0, 40.0};
  MetricsOptions mopt;
  mopt.disturbance_band = 1.0;  // rad, far above any deviation (~1e-5 rad)
  const Outcome o = RunExact(RestWithDisturbance(kTe), Backstepping(k, k), DisturbanceOptions(), mopt);
  for (int j = 0; j < 2; ++j) {
    ASSERT_TRUE(o.metrics.joints[j].recovery_time.has_value());
    EXPECT_EQ(*o.metrics.joints[j].recovery_time, 0.0);
  }
}

TEST(MetricsDisturbance, AbsentWithoutDisturbance) {
  const Gains k{5.0, 40.0};
  const Outcome o = RunExact(StepScenario({1.0, 0.5}, {0, 0, 0, 0}), Backstepping(k, k), TightOptions(0.5));
  EXPECT_FALSE(o.metrics.has_disturbance);
  for (int j = 0; j < 2; ++j) {
    const JointMetrics& m = o.metrics.joints[j];
    EXPECT_FALSE(m.peak_deviation.has_value());
    EXPECT_FALSE(m.recovery_time.has_value());
    EXPECT_FALSE(m.iae_after.has_value());
    const nlohmann::json js = ToJson(m);
    EXPECT_FALSE(js.contains("peak_deviation"));
    EXPECT_FALSE(js.contains("recovery_time"));
    EXPECT_FALSE(js.contains("iae_after"));
  }
}

// ---------------------------------------------------------------------------
// Metrics are computed on the dense solution: the CSV grid (output_step) must
// not change any of them. Run through the whole study pipeline (spec → runs →
// metrics) with the paper's hybrid controller, a disturbance and a tracking scenario.

nlohmann::json StudyWithOutputStep(double output_step) {
  nlohmann::json doc = nlohmann::json::parse(R"({
    "name": "grid",
    "simulation": {"duration": 0.8, "rtol": 1e-7, "atol": 1e-10},
    "scenarios": [
      {"name": "step", "reference": {"type": "step", "target": [1, 1]},
       "disturbances": [{"joint": 1, "start": 0.5, "end": 0.6, "torque": 0.2}]},
      {"name": "track", "reference": {"type": "cosine"}}
    ],
    "controllers": [
      {"type": "hybrid"},
      {"type": "backstepping", "name": "bs_soft", "k1": [20, 20], "k2": [400, 400]}
    ]})");
  doc["simulation"]["output_step"] = output_step;
  return doc;
}

TEST(MetricsInvariance, OutputStepDoesNotChangeMetrics) {
  const Study fine = ParseStudy(StudyWithOutputStep(1e-4), "fine.json");
  const Study coarse = ParseStudy(StudyWithOutputStep(1e-2), "coarse.json");
  ASSERT_EQ(fine.simulation.output_step, 1e-4);
  ASSERT_EQ(coarse.simulation.output_step, 1e-2);
  const std::vector<RunRecord> a = SimulateStudy(fine, 2);
  const std::vector<RunRecord> b = SimulateStudy(coarse, 2);
  ASSERT_EQ(a.size(), 4u);
  ASSERT_EQ(b.size(), a.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    SCOPED_TRACE("run " + std::to_string(i));
    ASSERT_EQ(a[i].result.status, SolverStatus::kOk) << a[i].result.message;
    ASSERT_TRUE(a[i].metrics && b[i].metrics);
    for (int j = 0; j < 2; ++j) {
      for (const char* name : JointMetricNames()) {
        const std::optional<double> va = MetricValue(*a[i].metrics, name, j);
        const std::optional<double> vb = MetricValue(*b[i].metrics, name, j);
        ASSERT_EQ(va.has_value(), vb.has_value()) << name;
        // Bitwise: the same dense solution, the same quadrature; nothing depends on the grid.
        if (va) EXPECT_EQ(*va, *vb) << name << " joint " << j + 1;
      }
    }
    EXPECT_EQ(a[i].metrics->control_energy, b[i].metrics->control_energy);
    EXPECT_GT(a[i].metrics->control_energy, 0.0);
  }
  // The disturbed step scenario has its disturbance metrics.
  EXPECT_TRUE(a[0].metrics->joints[0].iae_after.has_value());
}

// ---------------------------------------------------------------------------
// Small API contracts.

TEST(MetricsApi, MetricValueNamesEveryField) {
  RunMetrics m;
  for (int j = 0; j < 2; ++j) {
    JointMetrics& jm = m.joints[j];
    const double b = 100.0 * (j + 1);
    jm.rise_time = b + 1;
    jm.settling_time = b + 2;
    jm.overshoot = b + 3;
    jm.steady_state_error = b + 4;
    jm.max_abs_error = b + 5;
    jm.iae = b + 6;
    jm.ise = b + 7;
    jm.itae = b + 8;
    jm.peak_torque = b + 9;
    jm.saturation_fraction = b + 10;
    jm.torque_reversals = b + 11;
    jm.peak_deviation = b + 12;
    jm.recovery_time = b + 13;
    jm.iae_after = b + 14;
  }
  m.control_energy = 7.5;
  const auto& names = JointMetricNames();
  for (int j = 0; j < 2; ++j) {
    for (std::size_t i = 0; i < 14; ++i) {  // the 14 set above (a metric added since comes after them)
      const std::optional<double> v = MetricValue(m, names[i], j);
      ASSERT_TRUE(v.has_value()) << names[i];
      EXPECT_EQ(*v, 100.0 * (j + 1) + static_cast<double>(i + 1)) << names[i];
    }
  }
  EXPECT_EQ(MetricValue(m, "control_energy", 0), 7.5);
  EXPECT_FALSE(MetricValue(m, "no_such_metric", 0).has_value());
}

TEST(MetricsApi, OptionsValidation) {
  std::string error;
  EXPECT_TRUE(MetricsOptions().IsValid(&error));
  MetricsOptions m;
  m.settling_band = 0.0;
  EXPECT_FALSE(m.IsValid(&error));
  m.settling_band = 1.0;
  EXPECT_FALSE(m.IsValid(&error));
  m = MetricsOptions();
  m.disturbance_band = 0.0;
  EXPECT_FALSE(m.IsValid(&error));
  m.disturbance_band = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(m.IsValid(&error));
  m = MetricsOptions();
  m.torque_reversal_band = 0.0;  // every sign change
  EXPECT_TRUE(m.IsValid(&error)) << error;
  for (double bad : {-1e-3, 1.0, std::numeric_limits<double>::quiet_NaN()}) {
    m.torque_reversal_band = bad;
    std::string field;
    EXPECT_FALSE(m.IsValid(&error, &field)) << bad;
    EXPECT_EQ(field, "torque_reversal_band");
  }
}

// Each metric computed alone equals, bit for bit, its value among all of
// them; the ones left out read as absent.
TEST(MetricsApi, EveryMetricAloneEqualsItsValueAmongAll) {
  ScenarioOptions s = StepScenario({1.0, -0.5}, {0, 0, 0, 0});
  s.disturbances.push_back(Disturbance{1, 0.3, 0.4, 2.0});  // joint 2, 0.3-0.4 s, 2 N·m
  const ControllerParams<double> controller;  // hybrid, paper gains
  const SimulationOptions sim = TightOptions(0.6);
  const SimulationResult<double> result = Simulate<double>(s.plant.model, controller, s, sim);
  ASSERT_EQ(result.status, SolverStatus::kOk) << result.message;
  const ClosedLoop<double> loop(s.plant.model, controller, s);
  const RunMetrics all = ComputeMetrics(loop, result, MetricsOptions());
  std::vector<std::string> names(JointMetricNames().begin(), JointMetricNames().end());
  names.push_back("control_energy");
  for (const std::string& name : names) {
    MetricSet one;
    ASSERT_TRUE(one.Add(name));
    const RunMetrics alone = ComputeMetrics(loop, result, MetricsOptions(), one);
    for (int j = 0; j < 2; ++j) {
      const std::optional<double> a = MetricValue(alone, name, j), b = MetricValue(all, name, j);
      ASSERT_EQ(a.has_value(), b.has_value()) << name;
      if (a) EXPECT_EQ(std::memcmp(&*a, &*b, sizeof(double)), 0) << name << " joint " << j << ": " << *a << " vs " << *b;
      for (const std::string& other : names) {
        if (other != name) EXPECT_FALSE(MetricValue(alone, other, j).has_value()) << other << " beside " << name;
      }
    }
  }
  MetricSet none;
  EXPECT_FALSE(none.Add("no_such_metric"));
  EXPECT_TRUE(MetricSet::All().IsAll());
}


// The golden study itself (studies/paper/methods_step.json, whose values the
// README quotes): its backstepping run uses the exact model from rest on a unit
// step, so its metrics are the closed forms above with the study's gains, not
// recordings. Integrals of e to within the study's rtol (relative); crossing
// times to within (atol + rtol)/|de/dt| at the crossing (the solver's error on
// q moved along the slope).
TEST(MetricsOnPaperStudy, BacksteppingStepMatchesTheLinearErrorDynamics) {
  const Study study = LoadStudy(std::string(SCARATUNE_SOURCE_DIR) + "/studies/paper/methods_step.json");
  const int bs = ControllerIndex(study, "bs");
  ASSERT_GE(bs, 0);
  const ControllerParams<double>& c = study.controllers[bs].params;
  const ScenarioOptions& scenario = study.scenarios[0];
  ASSERT_EQ(study.controller_model, scenario.plant.model);  // exact model
  ASSERT_EQ(scenario.plant.inertia_scale, 1.0);
  const double rtol = study.simulation.integrator.rtol, atol = study.simulation.integrator.atol;
  const double T = study.simulation.duration;
  const SimulationResult<double> r = Simulate<double>(study.controller_model, c, scenario, study.simulation);
  ASSERT_EQ(r.status, SolverStatus::kOk) << r.message;
  const RunMetrics m = ComputeMetrics(ClosedLoop<double>(study.controller_model, c, scenario), r, study.metrics);
  for (int j = 0; j < 2; ++j) {
    SCOPED_TRACE("joint " + std::to_string(j + 1));
    const Gains k{c.backstepping.k1(j), c.backstepping.k2(j)};
    const double S = scenario.reference.target[j] - scenario.initial_state[j];
    ASSERT_EQ(S, 1.0);
    const JointMetrics& jm = m.joints[j];
    // IAE = ∫|e| = S (1/k1 + 1/k2) up to the tail beyond T: 0.001005 for the paper's gains.
    ExpectRel(jm.iae, S * IntG(k, T), rtol, "iae");
    if (k.k1 == 1000.0 && k.k2 == 200000.0) EXPECT_NEAR(IntG(k, T), 0.001005, 1e-15);
    ExpectRel(jm.ise, S * S * IntG2(k, T), rtol, "ise");
    ExpectRel(jm.itae, S * IntTG(k, T), rtol, "itae");
    EXPECT_EQ(jm.max_abs_error, std::abs(S));  // at t = 0, g decreasing
    EXPECT_LE(jm.steady_state_error, atol + rtol * std::abs(S) * G0(k, T));
    ASSERT_TRUE(jm.overshoot.has_value());
    EXPECT_LE(*jm.overshoot, 100.0 * (atol + rtol) / std::abs(S));  // g > 0: no overshoot
    const auto crossing = [&](double level) { return Bisect([&](double t) { return G0(k, t) - level; }, 0.0, T); };
    const auto slack = [&](double t) { return (atol + rtol) / std::abs(S * G0Rate(k, t)); };
    const double t_settle = crossing(study.metrics.settling_band);
    ASSERT_TRUE(jm.settling_time.has_value());
    EXPECT_NEAR(*jm.settling_time, t_settle, slack(t_settle));
    const double t10 = crossing(0.9), t90 = crossing(0.1);
    ASSERT_TRUE(jm.rise_time.has_value());
    EXPECT_NEAR(*jm.rise_time, t90 - t10, slack(t10) + slack(t90));
  }
}

// ---------------------------------------------------------------------------
// Gradients of the step-error metrics (ComputeErrorMetrics on Jets)
// against 4th-order central differences of ComputeMetrics on double runs,
// at rtol 1e-10 (issue 16: within 1e-5 relative).

using Jet3 = ceres::Jet<double, 3>;

// Gradients of `doc`'s step metrics with respect to the three gains that
// gain_of(c, i) names (a generic lambda: it is called on double and Jet
// parameters), against 4th-order central differences at relative step 1e-3.
struct GradientCase {
  bool step = true;  // the settling time (and the overshoot, if set) only on steps
  bool overshoot = false;
  bool disturbance = false;
  bool steady_state_error = true;  // false where e(T) is round-off
  double relative_step = 1e-3;     // of the differences
  std::set<std::string> skip = {};  // metrics left out (see the case)
};

template <typename GainOf>
void ExpectGradientsMatchDifferences(const char* doc, const GainOf& gain_of, GradientCase what) {
  const Study study = ParseStudy(nlohmann::json::parse(doc), "gradient_step.json");
  const ScenarioOptions& scenario = study.scenarios[0];
  const ControllerParams<double>& base = study.controllers[0].params;
  ControllerParams<Jet3> c = CastGains<Jet3>(base);
  for (int i = 0; i < 3; ++i) gain_of(c, i).v[i] = 1.0;
  const SimulationResult<Jet3> jet = Simulate<Jet3>(study.controller_model, c, scenario, study.simulation);
  ASSERT_EQ(jet.status, SolverStatus::kOk) << jet.message;
  const std::array<ErrorMetrics<Jet3>, 2> g = ComputeErrorMetrics(jet, scenario, study.metrics);
  const Jet3 energy = ControlEnergy(ClosedLoop<Jet3>(study.controller_model, c, scenario), jet);
  const std::array<Jet3, 2> peak_torque = PeakTorque(ClosedLoop<Jet3>(study.controller_model, c, scenario), jet);

  const auto metrics_at = [&](const ControllerParams<double>& p) {
    const SimulationResult<double> r = Simulate<double>(study.controller_model, p, scenario, study.simulation);
    EXPECT_EQ(r.status, SolverStatus::kOk) << r.message;
    return ComputeMetrics(ClosedLoop<double>(study.controller_model, p, scenario), r, study.metrics);
  };
  const RunMetrics at_base = metrics_at(base);
  struct Named {
    const char* name;
    std::function<double(const JointMetrics&)> of_double;
    std::function<Jet3(const ErrorMetrics<Jet3>&)> of_jet;
  };
  std::vector<Named> metrics = {
      {"ise", [](const JointMetrics& m) { return m.ise; }, [](const auto& m) { return m.ise; }},
      {"iae", [](const JointMetrics& m) { return m.iae; }, [](const auto& m) { return m.iae; }},
      {"itae", [](const JointMetrics& m) { return m.itae; }, [](const auto& m) { return m.itae; }},
      {"max_abs_error", [](const JointMetrics& m) { return m.max_abs_error; },
       [](const auto& m) { return m.max_abs_error; }},
  };
  if (what.steady_state_error) {
    metrics.push_back({"steady_state_error", [](const JointMetrics& m) { return m.steady_state_error; },
                       [](const auto& m) { return m.steady_state_error; }});
  }
  if (what.step) {
    metrics.push_back({"settling_time", [](const JointMetrics& m) { return m.settling_time.value(); },
                       [](const auto& m) { return m.settling_time.value(); }});
    metrics.push_back({"rise_time", [](const JointMetrics& m) { return m.rise_time.value(); },
                       [](const auto& m) { return m.rise_time.value(); }});
  }
  if (what.overshoot) {
    metrics.push_back({"overshoot", [](const JointMetrics& m) { return m.overshoot.value(); },
                       [](const auto& m) { return m.overshoot.value(); }});
  }
  if (what.disturbance) {
    metrics.push_back({"iae_after", [](const JointMetrics& m) { return m.iae_after.value(); },
                       [](const auto& m) { return m.iae_after.value(); }});
    metrics.push_back({"peak_deviation", [](const JointMetrics& m) { return m.peak_deviation.value(); },
                       [](const auto& m) { return m.peak_deviation.value(); }});
    metrics.push_back({"recovery_time", [](const JointMetrics& m) { return m.recovery_time.value(); },
                       [](const auto& m) { return m.recovery_time.value(); }});
  }
  std::array<std::array<RunMetrics, 4>, 3> moved;  // per gain: +2h, +h, −h, −2h
  std::array<double, 3> h{}, gain{};
  for (int i = 0; i < 3; ++i) {
    ControllerParams<double> p = base;
    gain[i] = gain_of(p, i);
    h[i] = what.relative_step * gain[i];
    const double steps[4] = {2.0, 1.0, -1.0, -2.0};
    for (int k = 0; k < 4; ++k) {
      p = base;
      gain_of(p, i) += steps[k] * h[i];
      moved[i][k] = metrics_at(p);
    }
  }
  // Relative to the metric's scale over a unit relative change of the gain, so that a
  // derivative near 0 is judged against the size of the others, not against itself.
  const auto expect_derivatives = [&](const Jet3& value, const std::function<double(const RunMetrics&)>& of) {
    for (int i = 0; i < 3; ++i) {
      const auto f = [&](int k) { return of(moved[i][k]); };
      const double fd = (-f(0) + 8.0 * f(1) - 8.0 * f(2) + f(3)) / (12.0 * h[i]);
      const double scale = std::max(std::abs(fd), std::abs(value.a) / gain[i]);
      EXPECT_NEAR(value.v[i], fd, 1e-5 * scale) << "gain " << i << ": jet " << value.v[i] << ", difference " << fd;
    }
  };
  if (!what.skip.count("control_energy")) {
    SCOPED_TRACE("control_energy");
    EXPECT_NEAR(energy.a, at_base.control_energy, 1e-9 * std::abs(energy.a));
    expect_derivatives(energy, [](const RunMetrics& m) { return m.control_energy; });
  }
  for (int j = 0; j < 2 && !what.skip.count("peak_torque"); ++j) {
    SCOPED_TRACE("peak_torque, joint " + std::to_string(j + 1));
    EXPECT_EQ(peak_torque[j].a, at_base.joints[j].peak_torque);  // the same maximum, located on the same values
    expect_derivatives(peak_torque[j], [j](const RunMetrics& m) { return m.joints[j].peak_torque; });
  }
  for (int j = 0; j < 2; ++j) {
    for (const Named& metric : metrics) {
      if (what.skip.count(metric.name)) continue;
      SCOPED_TRACE(std::string(metric.name) + ", joint " + std::to_string(j + 1));
      const Jet3 value = metric.of_jet(g[j]);
      // The two forms of the same metric: the Jet run's value parts are the double run's.
      EXPECT_NEAR(value.a, metric.of_double(at_base.joints[j]), 1e-9 * std::abs(value.a) + 1e-15);
      expect_derivatives(value, [&](const RunMetrics& m) { return metric.of_double(m.joints[j]); });
    }
  }
}

// Backstepping on a step with the plant's inertia 1.6 times the model's (so
// that both joints overshoot, 0.84 % and 0.74 %, and settle by 0.19 s); k1 of
// both joints and k2 of joint 2, whose dynamics couple.
TEST(MetricsGradient, StepErrorMetricsOfMismatchedBacksteppingMatchDifferences) {
  ExpectGradientsMatchDifferences(R"({
    "name": "gradient_step",
    "simulation": {"duration": 0.6, "output_step": 0.01, "rtol": 1e-10, "atol": 1e-13},
    "scenarios": [{"name": "step", "reference": {"type": "step", "target": [1, 0.5]}, "plant": {"inertia_scale": 1.6}}],
    "controllers": [{"name": "b", "type": "backstepping", "k1": [30, 20], "k2": [60, 40]}]})",
                                      [](auto& c, int i) -> auto& {
                                        return i == 0 ? c.backstepping.k1(0)
                                                      : i == 1 ? c.backstepping.k1(1) : c.backstepping.k2(1);
                                      },
                                  GradientCase{true, true, false});
}

// The same loop with a torque pulse on joint 2 (5 N·m over [0.3, 0.35] s)
// after it has settled: the after-disturbance metrics too.
TEST(MetricsGradient, DisturbanceMetricsOfMismatchedBacksteppingMatchDifferences) {
  ExpectGradientsMatchDifferences(R"({
    "name": "gradient_step",
    "simulation": {"duration": 0.8, "output_step": 0.01, "rtol": 1e-10, "atol": 1e-13},
    "scenarios": [{"name": "step", "reference": {"type": "step", "target": [1, 0.5]}, "plant": {"inertia_scale": 1.6},
                   "disturbances": [{"joint": 2, "start": 0.3, "end": 0.35, "torque": 5}]}],
    "controllers": [{"name": "b", "type": "backstepping", "k1": [30, 20], "k2": [60, 40]}]})",
                                      [](auto& c, int i) -> auto& {
                                        return i == 0 ? c.backstepping.k1(0)
                                                      : i == 1 ? c.backstepping.k1(1) : c.backstepping.k2(1);
                                      },
                                  GradientCase{true, true, true});
}

// The paper's hybrid (its gains, settling in 4 ms) on the same step: T_C, k1
// of joint 1 and KP of joint 2. Its overshoot is 1e-16 % and 5e-7 %, and its
// e(T) 5e-17 rad: round-off of a response that does not overshoot and has
// settled, so they are left out.
TEST(MetricsGradient, StepErrorMetricsOfThePapersHybridMatchDifferences) {
  ExpectGradientsMatchDifferences(R"({
    "name": "gradient_step",
    "simulation": {"duration": 0.05, "output_step": 0.001, "rtol": 1e-10, "atol": 1e-13},
    "scenarios": [{"name": "step", "reference": {"type": "step", "target": [1, 0.5]}}],
    "controllers": [{"name": "h", "type": "hybrid"}]})",
                                      [](auto& c, int i) -> auto& {
                                        return i == 0 ? c.T_C : i == 1 ? c.backstepping.k1(0) : c.pch.KP(1);
                                      },
                                  GradientCase{true, false, false, false});
}

// The mismatched backstepping step through a 20 N·m torque limit behind a
// 1 ms zero-order hold, on a plant with viscous and Coulomb friction the
// controller does not model: the torque is at the limit 16 % (joint 1) and
// 6 % (joint 2) of the 0.8 s, joint 2 overshoots by 154 % (`scaratune
// simulate` of this study); the held torque is a Jet of the gains at each
// sample, and at the limit its parts are the clamp's (zero). Differences at 1e-4 of each gain: at
// 1e-3 they reach samples that enter or leave the limit (kinks of the held
// torque in the gains) and are 0.1–1.5 % off; at 1e-4, 3e-5, 1e-5 and 1e-6
// they agree with the Jets to 1e-5.
TEST(MetricsGradient, SaturatedHeldStepWithFrictionMatchesDifferences) {
  ExpectGradientsMatchDifferences(R"({
    "name": "gradient_saturated",
    "simulation": {"duration": 0.8, "output_step": 0.01, "rtol": 1e-10, "atol": 1e-13, "max_steps": 100000},
    "scenarios": [{"name": "step", "reference": {"type": "step", "target": [1, 0.5]}, "torque_limit": 20,
                   "sample_time": 0.001,
                   "plant": {"inertia_scale": 1.6, "viscous_friction": 0.05, "coulomb_friction": 0.05}}],
    "controllers": [{"name": "b", "type": "backstepping", "k1": [30, 20], "k2": [60, 40]}]})",
                                  [](auto& c, int i) -> auto& {
                                    return i == 0 ? c.backstepping.k1(0)
                                                  : i == 1 ? c.backstepping.k1(1) : c.backstepping.k2(1);
                                  },
                                  GradientCase{true, true, false, true, 1e-4});
}

// The paper's hybrid tracking the cosine (its gains) with the plant's
// inertia 1.3 times the model's and a torque pulse on joint 1: the error
// metrics off a step (roots and maxima located by sampling and refinement,
// not in closed form), the control energy and the peak torques; T_C, k2 of
// joint 1 and KD of joint 2. Two steps of the differences: ∫|e| of joint 1
// has near-tangent zero crossings, and at 1e-3 (1e-4) of each gain the
// 4th-order difference of its IAE, ITAE and IAE after the pulse is 0.7 %
// (0.1 %) from the Jet's derivative, closing in on it as the step shrinks, so
// those are checked at 1e-5; there the difference of joint 2's peak torque
// (0.6 N·m, moved by about 1e-3 of itself per unit relative change of k2 of
// joint 1) is round-off, 2.4e-5 of its scale, so it is checked at 1e-3.
const char* kTrackingCase = R"({
    "name": "gradient_tracking",
    "simulation": {"duration": 1.0, "output_step": 0.01, "rtol": 1e-10, "atol": 1e-13},
    "scenarios": [{"name": "tracking", "reference": {"type": "cosine"}, "plant": {"inertia_scale": 1.3},
                   "disturbances": [{"joint": 1, "start": 0.5, "end": 0.55, "torque": 20}]}],
    "controllers": [{"name": "h", "type": "hybrid", "T_C": 0.05}]})";

TEST(MetricsGradient, TrackingMetricsOfMismatchedHybridMatchDifferences) {
  const auto gain_of = [](auto& c, int i) -> auto& {
    return i == 0 ? c.T_C : i == 1 ? c.backstepping.k2(0) : c.pch.KD(1);
  };
  ExpectGradientsMatchDifferences(kTrackingCase, gain_of,
                                  GradientCase{false, false, true, true, 1e-5, {"peak_torque"}});
  ExpectGradientsMatchDifferences(kTrackingCase, gain_of,
                                  GradientCase{false, false, true, true, 1e-3, {"iae", "itae", "iae_after"}});
}

// The error metrics here are 1e-6 rad, within 1e-4 of the solution's own
// accuracy (rtol 1e-10 of 1 rad): only the recovery time is checked.
const std::set<std::string> kAllButRecovery = {"ise", "iae", "itae", "max_abs_error", "iae_after", "peak_deviation",
                                               "control_energy", "peak_torque"};

// Backstepping tracking the cosine with the plant's inertia 1.3 times the
// model's and a 20 N·m pulse on joint 2 over [0.3, 0.35] s; with a band of
// 1e-6 rad both joints leave it (peaks 3.1e-6 and 6.7e-6 rad) and come back
// (|e(T)| near 1e-8), so the recovery time off a step is a located crossing
// (ė = q̇ − q̇d there); k1 of both joints and k2 of joint 2.
TEST(MetricsGradient, RecoveryTimeOffAStepMatchesDifferences) {
  ExpectGradientsMatchDifferences(R"({
    "name": "gradient_tracking_recovery",
    "simulation": {"duration": 1.0, "output_step": 0.01, "rtol": 1e-10, "atol": 1e-13},
    "metrics": {"disturbance_band": 1e-6},
    "scenarios": [{"name": "tracking", "reference": {"type": "cosine"}, "plant": {"inertia_scale": 1.3},
                   "disturbances": [{"joint": 2, "start": 0.3, "end": 0.35, "torque": 20}]}],
    "controllers": [{"name": "b", "type": "backstepping"}]})",
                                  [](auto& c, int i) -> auto& {
                                    return i == 0 ? c.backstepping.k1(0)
                                                  : i == 1 ? c.backstepping.k1(1) : c.backstepping.k2(1);
                                  },
                                  GradientCase{false, false, true, false, 1e-4, kAllButRecovery});
}

}  // namespace metrics_test
}  // namespace scaratune
