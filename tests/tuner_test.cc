// Tuner backends (tuner.h) against optima known in closed form, plus
// determinism, the Jet derivatives of the Ceres residuals (residuals.h),
// failing candidates and the reported termination reasons.
//
// The analytic problem. Backstepping (paper Eq. (21)) on a plant equal to the
// controller's model (inertia_scale 1, no friction) gives, per joint,
//   ddq = −k2 e2 + dx2d   ⇒   e1' = −k1 e1 + e2,  e2' = −k2 e2.
// A step of size S on one joint from rest: e1(0) = −S, e2(0) = dq − x2d =
// k1 e1(0) = −k1 S, so e2 = −k1 S e^{−k2 t} and
//   e1(t) = A e^{−k1 t} + B e^{−k2 t},  A = −S(1 + c), B = c S, c = k1/(k2 − k1).
// The other joint has e1 = e2 = 0 at t = 0 and its error dynamics keep it at
// rest exactly. The torque is tau = M(q) v + C(q, dq) dq with v the joint
// acceleration command; with the other joint at rest v = (0, u) or (u, 0),
//   u = −k2 e2 + dx2d_j = −(k1 + k2) e2 + k1² e1      (dx2d_j = −k1 dq_j, dq_j = e2 − k1 e1).
//  - Step on joint 2 (q1 ≡ 0, dq1 ≡ 0): tau_2 = M22 u + C21 dq1 = M22 u with
//    M22 = 0.02934 constant (paper Eq. (1)); tau_1 = M12(q2) u + C12 dq2 ≠ 0.
//    u(0) = (k1 + k2) k1 S − k1² S = k1 k2 S, so tau_2(0) = M22 k1 k2 S. With
//    u = α e^{−k2 t} + β e^{−k1 t}, β = −k1² S (1 + c) < 0 and α + β = k1 k2 S:
//    u(t) ≤ u(0) since α(1 − e^{−k2 t}) ≥ |β|(1 − e^{−k1 t}) (α > |β|, k2 > k1), and u ≥ β;
//    |β| = k1² k2 S/(k2 − k1) < k1 k2 S when k2 > 2 k1, so the peak of |tau_2|
//    is at t = 0 (checked numerically below).
//  - Step on joint 1 (q2 ≡ 0, dq2 ≡ 0): C dq = 0 (every entry of C(q, dq) dq
//    carries sin q2 = 0 or dq2 = 0) and tau = (M11(0), M21(0)) u exactly, so
//    both torques are known; this is the problem used for Ceres, whose
//    residuals include the torques of both joints.
#include <gtest/gtest.h>

#include <ceres/ceres.h>
#include <ceres/jet.h>
#include <nlopt.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "scaratune/evaluation/cost.h"
#include "scaratune/evaluation/journal.h"
#include "scaratune/evaluation/residuals.h"
#include "scaratune/evaluation/runs.h"
#include "scaratune/search/nlopt_backend.h"
#include "scaratune/search/pareto.h"
#include "scaratune/search/tuner.h"
#include "scaratune/study/spec.h"
#include "test_util.h"

namespace tuner_test {

using scaratune_test::GoldenMin;

using nlohmann::json;
using namespace scaratune;

constexpr double kM22 = 0.02934;             // paper Eq. (1)
constexpr double kM11At0 = 0.006012 + 0.065;  // M11(q2 = 0), paper Eq. (1)
constexpr double kM21At0 = 0.003006 + 0.02934;  // M21(q2 = 0), paper Eq. (1)
constexpr double kDuration = 1.0;             // s, horizon of the analytic studies
constexpr double kK2 = 2000.0;                // 1/s
constexpr double kLower = 5.0, kUpper = 100.0;  // bounds of the tuned k1 (log scale)

// f(t) = Σ a_i exp(−λ_i t).
struct ExpSum {
  std::vector<std::pair<double, double>> terms;  // (a_i, λ_i)

  double operator()(double t) const {
    double s = 0.0;
    for (const auto& [a, l] : terms) s += a * std::exp(-l * t);
    return s;
  }
  // ∫_0^T f(t)² dt.
  double SquareIntegral(double T) const {
    double s = 0.0;
    for (const auto& [a, la] : terms) {
      for (const auto& [b, lb] : terms) s += a * b * -std::expm1(-(la + lb) * T) / (la + lb);
    }
    return s;
  }
};

struct StepResponse {
  ExpSum e;  // e1 = q_j − qd_j of the stepping joint
  ExpSum u;  // its acceleration command; torque = M(:, j) u
};

StepResponse Response(double k1, double k2, double S) {
  const double c = k1 / (k2 - k1);
  const double A = -S * (1.0 + c), B = c * S;
  StepResponse r;
  r.e.terms = {{A, k1}, {B, k2}};
  r.u.terms = {{k1 * (k1 + k2) * S + k1 * k1 * B, k2}, {k1 * k1 * A, k1}};
  return r;
}

// Second derivative by central differences with a relative step.
double SecondDerivative(const std::function<double(double)>& f, double x) {
  const double h = 1e-4 * x;
  return (f(x + h) - 2.0 * f(x) + f(x - h)) / (h * h);
}

// One backstepping controller with an exact model, a step of size 1 on `joint`
// (1-based), rtol 1e-10. `tuning` is added as given.
json ExactStudy(int joint, double k1_initial, const json& tuning) {
  json d = {
      {"name", "exact_backstepping"},
      {"simulation", {{"duration", kDuration}, {"output_step", 0.01}, {"rtol", 1e-10}, {"atol", 1e-13}}},
      {"scenarios", json::array({{{"name", "step"},
                                  {"reference", {{"type", "step"}, {"target", joint == 2 ? json::array({0, 1})
                                                                                         : json::array({1, 0})}}}}})},
      {"controllers", json::array({{{"name", "bs"},
                                    {"type", "backstepping"},
                                    {"k1", {k1_initial, k1_initial}},
                                    {"k2", {kK2, kK2}}}})}};
  if (!tuning.is_null()) d["tuning"] = tuning;
  return d;
}

json K1Parameter(int joint) {
  return json::array({{{"path", "/controllers/0/k1/" + std::to_string(joint - 1)},
                       {"lower", kLower},
                       {"upper", kUpper},
                       {"scale", "log"}}});
}

// The NLopt problem: ise(joint 2) + w · peak_torque(joint 2), k1 of joint 2 tuned.
constexpr double kPeakWeight = 2e-5;  // puts k1* near 20

double NloptClosedFormCost(double k1) {
  const StepResponse r = Response(k1, kK2, 1.0);
  return r.e.SquareIntegral(kDuration) + kPeakWeight * kM22 * k1 * kK2 * 1.0;
}

json NloptTuning(const json& optimizer) {
  return {{"parameters", K1Parameter(2)},
          {"objective", json::array({{{"metric", "ise"}, {"joint", 2}},
                                     {{"metric", "peak_torque"}, {"joint", 2}, {"weight", kPeakWeight}}})},
          {"optimizer", optimizer}};
}

// The simulated cost agrees with the closed form to this relative size: the
// solution is computed to rtol = 1e-10 and the ISE is a Gauss–Legendre
// integral of that smooth solution on every step (metrics.h).
constexpr double kCostRelAccuracy = 1e-10;

// Checks an NLopt result against the closed-form optimum.
void ExpectClosedFormOptimum(const TuningResult& r) {
  const double k_star = GoldenMin(NloptClosedFormCost, kLower, kUpper);
  const double J_star = NloptClosedFormCost(k_star);
  const double J2 = SecondDerivative(NloptClosedFormCost, k_star);
  ASSERT_GT(J2, 0.0);
  ASSERT_EQ(r.best.values.size(), 1u);
  const double k = r.best.values[0];
  // The optimizer minimised the simulated cost, which is within δ of the closed
  // form everywhere, so J(k) − J(k*) ≤ 2δ and |k − k*| ≤ sqrt(4δ/J'').
  const double delta = kCostRelAccuracy * J_star;
  EXPECT_NEAR(r.best.result.cost, NloptClosedFormCost(k), delta) << "simulated cost at the optimum";
  EXPECT_NEAR(k, k_star, std::sqrt(4.0 * delta / J2)) << "k1* = " << k_star;
  EXPECT_TRUE(r.best.result.feasible);
  EXPECT_FALSE(r.best.result.failed);
  std::printf("  closed-form k1* = %.10g, tuner k1 = %.10g (%ld evaluations, %s)\n", k_star, k, r.summary.evaluations,
              r.summary.termination_reason.c_str());
}

Study Parse(const json& doc) { return ParseStudy(doc, "tuner_test.json"); }

// ---------------------------------------------------------------------------
// The analytic problem itself

TEST(TunerAnalytic, SimulationMatchesTheClosedFormResponse) {
  for (double k1 : {8.0, 20.64, 60.0}) {
    SCOPED_TRACE(k1);
    const StepResponse cf = Response(k1, kK2, 1.0);
    // The peak of |tau_2| is at t = 0 (k2 > 2 k1): sample the closed form.
    double peak = 0.0;
    for (int i = 0; i <= 200000; ++i) peak = std::max(peak, std::abs(cf.u(i * kDuration / 200000)));
    EXPECT_EQ(peak, std::abs(cf.u(0.0)));  // no later sample exceeds |u(0)|
    EXPECT_NEAR(cf.u(0.0), k1 * kK2, 1e-12 * k1 * kK2);  // u(0) = k1 k2 S: rounding of a sum of two terms

    const Study study = Parse(ExactStudy(2, k1, json()));
    const std::vector<RunRecord> runs = SimulateStudy(study, 1);
    ASSERT_EQ(runs[0].result.status, SolverStatus::kOk);
    const RunMetrics& m = *runs[0].metrics;
    const double ise = cf.e.SquareIntegral(kDuration);
    EXPECT_NEAR(m.joints[1].ise, ise, kCostRelAccuracy * ise);  // rtol 1e-10 solution, see kCostRelAccuracy
    // The peak is taken at t = 0, where the state is exact: rounding only.
    EXPECT_NEAR(m.joints[1].peak_torque, kM22 * k1 * kK2, 1e-12 * kM22 * k1 * kK2);
    // Joint 1 stays at rest: only rounding (1e-16 relative of the joint-2 command) moves it.
    EXPECT_LT(m.joints[0].max_abs_error, 1e-12);
  }
}

// ---------------------------------------------------------------------------
// NLopt

TEST(TunerNlopt, BobyqaReachesTheClosedFormOptimum) {
  const Study study = Parse(ExactStudy(
      2, 50.0, NloptTuning({{"algorithm", "LN_BOBYQA"}, {"max_evaluations", 100}, {"xtol_rel", 1e-10}})));
  const TuningResult r = Tune(study);
  ExpectClosedFormOptimum(r);
  EXPECT_EQ(r.summary.library, "nlopt");
  // BOBYQA ends on its trust-region radius reaching the x tolerance: NLopt reports
  // that as success or xtol_reached.
  EXPECT_TRUE(r.summary.termination_reason == "xtol_reached" || r.summary.termination_reason == "success")
      << r.summary.termination_reason;
}

TEST(TunerNlopt, DirectWithLocalPolishReachesTheClosedFormOptimum) {
  const Study study = Parse(ExactStudy(2, 50.0,
                                       NloptTuning({{"algorithm", "GN_DIRECT_L"},
                                                    {"max_evaluations", 40},
                                                    {"local", {{"algorithm", "LN_BOBYQA"}, {"max_evaluations", 60}}}})));
  const TuningResult r = Tune(study);
  ExpectClosedFormOptimum(r);
  ASSERT_TRUE(r.summary.details.contains("phases"));
  ASSERT_EQ(r.summary.details["phases"].size(), 2u);
  EXPECT_EQ(r.summary.details["phases"][1]["phase"], "local");
  // Both phases are recorded: 40 global + at most 60 local evaluations.
  EXPECT_GT(r.summary.evaluations, 40);
  EXPECT_LE(r.summary.evaluations, 100);
}

// Objective ise(joint 2) alone decreases in k1; the constraint
// peak_torque(joint 2) = M22 k1 k2 S ≤ M22 k2 S · 30 makes k1 = 30 the optimum.
TEST(TunerNlopt, ConstrainedOptimumIsOnTheConstraintBoundary) {
  const double k_bound = 30.0;
  for (const std::string algorithm : {"LN_COBYLA", "LN_BOBYQA"}) {  // COBYLA takes constraints; BOBYQA goes through AUGLAG
    SCOPED_TRACE(algorithm);
    json tuning = {
        {"parameters", K1Parameter(2)},
        {"objective", json::array({{{"metric", "ise"}, {"joint", 2}}})},
        {"constraints", json::array({{{"metric", "peak_torque"}, {"joint", 2}, {"max", kM22 * kK2 * k_bound}}})},
        {"optimizer", {{"algorithm", algorithm}, {"max_evaluations", 300}, {"xtol_rel", 1e-12}}}};
    const TuningResult r = Tune(Parse(ExactStudy(2, 10.0, tuning)));
    ASSERT_TRUE(r.best.result.feasible);
    const double k = r.best.values[0];
    // Feasible: k1 ≤ 30 up to the rounding of the peak torque (1e-12 relative).
    EXPECT_LE(k, k_bound * (1 + 1e-12));
    // On the boundary to the x tolerance: xtol_rel 1e-12 on u ≈ 0.6 gives
    // Δk/k = ln(100/5)·Δu ≈ 2e-12; 1e-9 leaves a factor 500 for the best
    // feasible evaluation lying a few final steps from the limit point.
    EXPECT_GT(k, k_bound * (1 - 1e-9)) << r.summary.message;
    std::printf("  %s: k1 = %.17g, %ld evaluations, %s\n", algorithm.c_str(), k, r.summary.evaluations,
                r.summary.message.c_str());
  }
}

// ---------------------------------------------------------------------------
// NLopt's gradient algorithms (gradient.h), on the step of joint 1, whose
// torques are known in closed form (see the top of this file).

constexpr double kEnergyWeight = 5e-6;  // puts k1* near 20
const double kMSquaredAt0 = kM11At0 * kM11At0 + kM21At0 * kM21At0;  // tau = (M11(0), M21(0)) u

// ISE and control energy of the joint-1 step in closed form: ∫e² + w M² ∫u².
double IseAndEnergy(double k1, double weight) {
  const StepResponse r = Response(k1, kK2, 1.0);
  return r.e.SquareIntegral(kDuration) + weight * kMSquaredAt0 * r.u.SquareIntegral(kDuration);
}

TEST(TunerNloptGradient, LbfgsAndMmaReachTheClosedFormOptimum) {
  const auto cost = [](double k1) { return IseAndEnergy(k1, kEnergyWeight); };
  const double k_star = GoldenMin(cost, kLower, kUpper);
  const double J2 = SecondDerivative(cost, k_star);
  const double delta = kCostRelAccuracy * cost(k_star);
  for (const std::string algorithm : {"LD_LBFGS", "LD_MMA", "LD_SLSQP", "LD_CCSAQ", "LD_TNEWTON_PRECOND_RESTART"}) {
    SCOPED_TRACE(algorithm);
    const json tuning = {
        {"parameters", K1Parameter(1)},
        {"objective", json::array({{{"metric", "ise"}, {"joint", 1}},
                                   {{"metric", "control_energy"}, {"weight", kEnergyWeight}}})},
        {"optimizer", {{"algorithm", algorithm}, {"max_evaluations", 100}, {"xtol_rel", 1e-10}}}};
    const TuningResult r = Tune(Parse(ExactStudy(1, 60.0, tuning)));
    ASSERT_EQ(r.best.values.size(), 1u);
    const double k = r.best.values[0];
    EXPECT_NEAR(r.best.result.cost, cost(k), delta) << "simulated cost at the optimum";
    EXPECT_NEAR(k, k_star, std::sqrt(4.0 * delta / J2)) << "k1* = " << k_star;
    std::printf("  %s: closed-form k1* = %.10g, tuner k1 = %.10g (%ld evaluations, %s)\n", algorithm.c_str(), k_star,
                k, r.summary.evaluations, r.summary.termination_reason.c_str());
  }
}

// ISE of joint 1 falls with k1, the control energy E(k1) = M² ∫u² rises with
// it: under E ≤ E(30) the optimum is k1 = 30, on the constraint. SLSQP, MMA
// and CCSAQ take the constraint and its gradient; LBFGS goes through AUGLAG.
// Each run must end on the boundary: its last point within 1e-8 of k1 = 30 and
// within the simulated energy's accuracy (1e-10 relative) of the bound. MMA
// and CCSAQ keep their iterates feasible, so their best point is that one too;
// SLSQP and AUGLAG converge onto the boundary from either side, and a last
// point 1e-15 past it is infeasible (the spec has no constraint tolerance).
TEST(TunerNloptGradient, ActiveConstraintEndsOnTheBoundary) {
  const double k_bound = 30.0;
  const double energy_bound = IseAndEnergy(k_bound, 1.0) - IseAndEnergy(k_bound, 0.0);
  ASSERT_GT(IseAndEnergy(31.0, 1.0) - IseAndEnergy(31.0, 0.0), energy_bound);  // E rises with k1
  for (const std::string algorithm : {"LD_SLSQP", "LD_MMA", "LD_CCSAQ", "LD_LBFGS"}) {
    SCOPED_TRACE(algorithm);
    const json tuning = {
        {"parameters", K1Parameter(1)},
        {"objective", json::array({{{"metric", "ise"}, {"joint", 1}}})},
        {"constraints", json::array({{{"metric", "control_energy"}, {"max", energy_bound}, {"scale", energy_bound}}})},
        {"optimizer", {{"algorithm", algorithm}, {"max_evaluations", 300}, {"xtol_rel", 1e-12}}}};
    const TuningResult r = Tune(Parse(ExactStudy(1, 10.0, tuning)));
    ASSERT_TRUE(r.best.result.feasible) << r.summary.message;
    ASSERT_FALSE(r.history.empty());
    const EvaluationRecord& last = r.history.back();
    // k1 ≤ 30 up to the simulated energy's accuracy (1e-10 relative: E ∝ k1²
    // near 30, so 5e-11 of k1); on the boundary to the x tolerance.
    const double k_last = last.values[0];
    EXPECT_LE(k_last, k_bound * (1 + 1e-10));
    EXPECT_GT(k_last, k_bound * (1 - 1e-8)) << r.summary.message;
    ASSERT_EQ(last.result.constraint_values.size(), 1u);
    EXPECT_LT(last.result.constraint_values[0], 1e-10) << "violation of the energy bound, relative to it";
    const double k = r.best.values[0];
    if (algorithm == "LD_MMA" || algorithm == "LD_CCSAQ") {
      EXPECT_LE(k, k_bound * (1 + 1e-10));
      EXPECT_GT(k, k_bound * (1 - 1e-8)) << r.summary.message;
    }
    std::printf("  %s: last k1 = %.17g, best feasible k1 = %.17g, %ld evaluations, %s\n", algorithm.c_str(), k_last,
                k, r.summary.evaluations, r.summary.message.c_str());
  }
}

// ---------------------------------------------------------------------------
// Ceres

// Step on joint 1; residuals e_1, e_2 (≡ 0), √w tau_1, √w tau_2 with
// tau = (M11(0), M21(0)) u, so ½Σr² is ½Σ_k w_k [e(t_k)² + w M² u(t_k)²]
// with M² = M11(0)² + M21(0)².
constexpr double kTorqueWeight = 5e-6;  // puts k1* near 20
constexpr double kSampleStep = 0.001;   // s
const double kMSquared = kM11At0 * kM11At0 + kM21At0 * kM21At0;

TEST(TunerCeres, ReachesTheClosedFormOptimumUpToTheResidualQuadrature) {
  json tuning = {{"parameters", K1Parameter(1)},
                 {"objective", json::array({{{"metric", "ise"}, {"joint", 1}},
                                            {{"metric", "control_energy"}, {"weight", kTorqueWeight}}})},
                 {"optimizer",
                  {{"library", "ceres"}, {"max_iterations", 50}, {"sample_step", kSampleStep}, {"torque_weight", kTorqueWeight},
                   {"function_tolerance", 1e-8}}}};  // 100x below Ceres' default: a bound 10x tighter
  const Study study = Parse(ExactStudy(1, 40.0, tuning));
  const ParameterSpace space(study.tuning->parameters);
  const TrackingResiduals grid(study, space, study.tuning->optimizer);
  const std::vector<double>& t = grid.times();
  const std::vector<double>& w = grid.weights();

  // The continuous objective ISE + w ∫tau² and its trapezoid sum on the residual grid.
  const auto J_cont = [&](double k1) {
    const StepResponse r = Response(k1, kK2, 1.0);
    return r.e.SquareIntegral(kDuration) + kTorqueWeight * kMSquared * r.u.SquareIntegral(kDuration);
  };
  const auto residuals = [&](double k1) {
    const StepResponse r = Response(k1, kK2, 1.0);
    std::vector<double> out;
    for (std::size_t i = 0; i < t.size(); ++i) {
      out.push_back(std::sqrt(w[i]) * r.e(t[i]));
      out.push_back(std::sqrt(kTorqueWeight * w[i] * kMSquared) * r.u(t[i]));
    }
    return out;
  };
  const auto J_disc = [&](double k1) {
    double s = 0.0;
    for (double v : residuals(k1)) s += v * v;
    return s;
  };
  const double k_cont = GoldenMin(J_cont, kLower, kUpper);
  const double k_disc = GoldenMin(J_disc, kLower, kUpper);

  // Where Ceres may stop. In the unit coordinate x (k1 = lower·(upper/lower)^x)
  // F = ½ J_disc. Near x* Gauss–Newton iterates e_{n+1} = ρ e_n with
  // ρ = 1 − F''/H, H = Σ r'^2 (Levenberg–Marquardt damping ≤ 1e-4 H with
  // Ceres' initial trust region 1e4 is negligible). Ceres stops, without
  // taking the candidate step, when F(x_n) − F(x_{n+1}) = ½F''e_n²(1 − ρ²) ≤
  // ftol·F(x_n), ftol its function_tolerance; so the point it returns has
  // |e_n| ≤ sqrt(2 ftol F/(F''(1 − ρ²))).
  const double L = std::log(kUpper / kLower);
  const auto k_of = [&](double x) { return kLower * std::exp(L * x); };
  const double x_disc = std::log(k_disc / kLower) / L;
  const auto F = [&](double x) { return 0.5 * J_disc(k_of(x)); };
  const double hx = 1e-4;
  const double F2 = (F(x_disc + hx) - 2 * F(x_disc) + F(x_disc - hx)) / (hx * hx);
  double H = 0.0;
  {
    const std::vector<double> rp = residuals(k_of(x_disc + 1e-6)), rm = residuals(k_of(x_disc - 1e-6));
    for (std::size_t i = 0; i < rp.size(); ++i) H += std::pow((rp[i] - rm[i]) / 2e-6, 2);
  }
  const double rho = 1.0 - F2 / H;
  ASSERT_LT(std::abs(rho), 1.0) << "Gauss–Newton would not converge; the bound below does not apply";
  const double ftol = study.tuning->optimizer.function_tolerance;
  const double e_bound = std::sqrt(2.0 * ftol * F(x_disc) / (F2 * (1.0 - rho * rho)));
  const double k_bound = k_disc * L * e_bound;  // dk/dx = L k

  const TuningResult r = Tune(study);
  ASSERT_FALSE(r.history.empty());
  EXPECT_EQ(r.summary.library, "ceres");
  EXPECT_EQ(r.summary.termination_reason, "CONVERGENCE") << r.summary.message;
  const double k = r.history.back().values[0];  // where Ceres ended
  std::printf("  k1*: continuous %.10g, trapezoid sum %.10g (shift %.3g); Ceres %.10g; rho %.3f, bound %.3g\n", k_cont,
              k_disc, k_disc - k_cont, k, rho, k_bound);
  // The minimiser of the sampled least-squares cost, up to where Ceres stops
  // (the simulated residuals match the closed form to ~rtol, far below this).
  EXPECT_NEAR(k, k_disc, k_bound);
  // The minimiser of ISE + w ∫tau², up to the quadrature error of the grid.
  EXPECT_NEAR(k, k_cont, std::abs(k_disc - k_cont) + k_bound);
  // The grid is meant to make ½Σr² ≈ ½(ISE + w·energy): the trapezoid rule on a
  // geometric grid of ratio 10^(1/20) (spacing 12.2 % of t) errs by at most
  // (0.122)²/12 ≈ 1.2e-3 relative on any e^{−λt} part, less on the uniform part.
  EXPECT_NEAR(J_disc(k_cont), J_cont(k_cont), 1.2e-3 * J_cont(k_cont));
  std::printf("  trapezoid sum vs integral at k1*: %.3e relative\n", J_disc(k_cont) / J_cont(k_cont) - 1);
  // The recorded cost is the Evaluator's (ISE + w·control energy) at that k1.
  EXPECT_NEAR(r.history.back().result.cost, J_cont(k), kCostRelAccuracy * J_cont(k));
}

// The spec's stopping rules reach Ceres: each run stops by the one left on,
// and Ceres' message quotes the spec's value.
TEST(TunerCeres, StopsByTheSpecsTolerances) {
  const auto run = [](const json& tolerances) {
    json optimizer = {{"library", "ceres"}, {"max_iterations", 200}, {"sample_step", 0.01},
                      {"torque_weight", kTorqueWeight}, {"function_tolerance", 0.0}, {"gradient_tolerance", 0.0},
                      {"parameter_tolerance", 0.0}};
    optimizer.update(tolerances);
    const json tuning = {{"parameters", K1Parameter(1)},  // the interior optimum of the test above
                         {"objective", json::array({{{"metric", "ise"}, {"joint", 1}},
                                                    {{"metric", "control_energy"}, {"weight", kTorqueWeight}}})},
                         {"optimizer", optimizer}};
    return Tune(Parse(ExactStudy(1, 40.0, tuning)));
  };
  const TuningResult loose = run({{"function_tolerance", 1e-3}});
  EXPECT_NE(loose.summary.message.find("Function tolerance reached"), std::string::npos) << loose.summary.message;
  EXPECT_NE(loose.summary.message.find("<= 1.000000e-03"), std::string::npos) << loose.summary.message;
  const TuningResult tight = run({{"function_tolerance", 1e-12}});
  EXPECT_GT(tight.history.size(), loose.history.size());
  const TuningResult step = run({{"parameter_tolerance", 1e-4}});
  EXPECT_NE(step.summary.message.find("Parameter tolerance reached"), std::string::npos) << step.summary.message;
  EXPECT_NE(step.summary.message.find("<= 1.000000e-04"), std::string::npos) << step.summary.message;
  const TuningResult gradient = run({{"gradient_tolerance", 1e-300}, {"function_tolerance", 1e-14}});
  EXPECT_EQ(gradient.summary.termination_reason, "CONVERGENCE") << gradient.summary.message;
}

// Quadrature residuals: ½Σr² is the study's ISE + w·energy itself, so Ceres
// reaches the closed-form optimum of that cost, not of a sampled stand-in.
TEST(TunerCeres, QuadratureResidualsReachTheClosedFormOptimum) {
  const json tuning = {{"parameters", K1Parameter(1)},
                       {"objective", json::array({{{"metric", "ise"}, {"joint", 1}},
                                                  {{"metric", "control_energy"}, {"weight", kTorqueWeight}}})},
                       {"optimizer",
                        {{"library", "ceres"}, {"residuals", "quadrature"}, {"max_iterations", 200},
                         {"torque_weight", kTorqueWeight}, {"function_tolerance", 1e-14},
                         {"parameter_tolerance", 1e-12}}}};
  const Study study = Parse(ExactStudy(1, 40.0, tuning));
  const auto cost = [](double k1) { return IseAndEnergy(k1, kTorqueWeight); };
  const double k_star = GoldenMin(cost, kLower, kUpper);
  const double J2 = SecondDerivative(cost, k_star);
  const double delta = kCostRelAccuracy * cost(k_star);
  const TuningResult r = Tune(study);
  ASSERT_FALSE(r.history.empty());
  EXPECT_EQ(r.summary.termination_reason, "CONVERGENCE") << r.summary.message;
  const double k = r.history.back().values[0];
  // As for NLopt (ExpectClosedFormOptimum): J(k) − J(k*) ≤ 2δ.
  EXPECT_NEAR(k, k_star, std::sqrt(4.0 * delta / J2)) << r.summary.message;
  // Ceres' own least-squares cost is half the study's cost at the same point.
  EXPECT_NEAR(r.summary.details["final_least_squares_cost"].get<double>(), 0.5 * r.history.back().result.cost,
              1e-12 * r.history.back().result.cost);
  std::printf("  closed-form k1* = %.10g, Ceres (quadrature residuals) k1 = %.10g, %zu iterations\n", k_star, k,
              r.history.size());
}

// ---------------------------------------------------------------------------
// Jet derivatives of the residuals

// ½Σr² of the quadrature residuals equals the Evaluator's cost ISE + w·energy
// of the same candidate, on a tracking and a saturated, held step scenario.
TEST(CeresResiduals, QuadratureHalfSumOfSquaresIsTheStudysCost) {
  for (const char* scenario :
       {R"({"name": "track", "reference": {"type": "cosine"}, "initial_state": [0.05, -0.05, 0, 0]})",
        R"({"name": "step", "reference": {"type": "step", "target": [1, 0.5]}, "torque_limit": 20,
            "sample_time": 0.001})"}) {
    json doc = json::parse(R"({
      "name": "quadrature_check",
      "simulation": {"duration": 0.5, "output_step": 0.01, "rtol": 1e-8, "atol": 1e-11},
      "controllers": [{"name": "h", "type": "hybrid", "T_C": 0.1,
                       "backstepping": {"k1": [20, 20], "k2": [400, 400]},
                       "pch": {"KP": [2000, 200], "KD": [100, 1]}}],
      "tuning": {"parameters": [{"path": "/controllers/0/T_C", "lower": 0.01, "upper": 1, "scale": "log"}],
                 "objective": [{"metric": "ise", "joint": "sum"}, {"metric": "control_energy", "weight": 1e-4}],
                 "optimizer": {"library": "ceres", "residuals": "quadrature", "torque_weight": 1e-4}}})");
    doc["scenarios"] = json::array({json::parse(scenario)});
    const Study study = Parse(doc);
    SCOPED_TRACE(study.scenarios[0].name);
    const ParameterSpace space(study.tuning->parameters);
    const TrackingResiduals f(study, space, study.tuning->optimizer);
    std::vector<double> r(f.NumResiduals());
    const std::vector<double> u = space.Units(space.InitialValues());
    const double* p[1] = {u.data()};
    ASSERT_TRUE(f(p, r.data()));
    double sum = 0.0;
    for (double v : r) sum += v * v;
    // The functor maps u by ToValue, which gives T_C = 0.10000000000000002 here, not the spec's 0.1 (parameters.h);
    // the saturated, held loop's cost moves by 5e-5 of itself between the two (its events shift).
    const CostResult cost = Evaluator(study).Evaluate({space.ToValue(0, u[0])});
    EXPECT_NEAR(sum, cost.cost, 1e-12 * cost.cost);
  }
}

TEST(CeresResiduals, JetGradientMatchesCentralDifferences) {
  const json doc = json::parse(R"({
    "name": "jet_check",
    "simulation": {"duration": 0.3, "output_step": 0.01, "rtol": 1e-12, "atol": 1e-15},
    "scenarios": [{"name": "track", "reference": {"type": "cosine"}, "initial_state": [0.05, -0.05, 0, 0]}],
    "controllers": [{"name": "h", "type": "hybrid", "T_C": 0.1,
                     "backstepping": {"k1": [20, 20], "k2": [400, 400]},
                     "pch": {"KP": [2000, 200], "KD": [100, 1]}}],
    "tuning": {"parameters": [{"path": "/controllers/0/T_C", "lower": 0.01, "upper": 1, "scale": "log"},
                              {"path": "/controllers/0/backstepping/k1/0", "lower": 5, "upper": 200, "scale": "log"},
                              {"path": "/controllers/0/pch/KP/1", "lower": 10, "upper": 10000, "scale": "log"},
                              {"path": "/controllers/0/pch/a/1", "lower": -0.001, "upper": 0.001}],
               "objective": [{"metric": "ise", "joint": "sum"}],
               "optimizer": {"library": "ceres", "sample_step": 0.01, "torque_weight": 1e-4}}})");
  const Study study = Parse(doc);
  const ParameterSpace space(study.tuning->parameters);
  const TrackingResiduals f(study, space, study.tuning->optimizer);
  const int m = f.NumResiduals();
  constexpr int kN = 4;
  ASSERT_EQ(space.size(), static_cast<std::size_t>(kN));
  const std::vector<double> u0 = space.Units(space.InitialValues());

  using Jet = ceres::Jet<double, kN>;
  std::vector<Jet> uj(kN);
  for (int i = 0; i < kN; ++i) uj[i] = Jet(u0[i], i);
  std::vector<Jet> rj(m);
  const Jet* pj[1] = {uj.data()};
  ASSERT_TRUE(f(pj, rj.data()));
  std::vector<double> r0(m);
  const double* p0[1] = {u0.data()};
  ASSERT_TRUE(f(p0, r0.data()));
  double rmax = 0.0, vdiff = 0.0;
  for (int k = 0; k < m; ++k) rmax = std::max(rmax, std::abs(r0[k])), vdiff = std::max(vdiff, std::abs(rj[k].a - r0[k]));
  // Same scheme, same step sequence: only rounding differs (~1e-16 per operation,
  // accumulated over ~1e3 steps and their Newton iterations).
  EXPECT_LE(vdiff, 1e-11 * rmax);

  const double h = 3e-3;  // unit-cube step; fourth-order stencil: its h⁴ truncation is below the total measured below (≤ 6e-8)
  for (int i = 0; i < kN; ++i) {
    SCOPED_TRACE(space[i].path);
    // Fourth-order central difference: (−r(2h) + 8r(h) − 8r(−h) + r(−2h))/(12h).
    const auto shifted = [&](double d) {
      std::vector<double> u = u0, r(m);
      u[i] += d;
      const double* p[1] = {u.data()};
      EXPECT_TRUE(f(p, r.data()));
      return r;
    };
    const std::vector<double> r2p = shifted(2 * h), rp = shifted(h), rm = shifted(-h), r2m = shifted(-2 * h);
    double scale = 0.0, err = 0.0;
    for (int k = 0; k < m; ++k) {
      scale = std::max(scale, std::abs(rj[k].v[i]));
      const double fd = (-r2p[k] + 8 * rp[k] - 8 * rm[k] + r2m[k]) / (12 * h);
      err = std::max(err, std::abs(fd - rj[k].v[i]));
    }
    ASSERT_GT(scale, 0.0) << "the residuals do not depend on this parameter";
    // Jet differentiates the scheme at a frozen step sequence; the difference
    // quotient also sees the step-size controller react, a mismatch that
    // scales with the solver tolerance (measured (1–6)e4 · rtol of the largest
    // derivative for rtol 1e-8 … 1e-12, whatever h), so rtol 1e-12 gives
    // ≤ 6e-8. 1e-6 bounds that with margin and is far below any wrong
    // chain-rule factor or missing term.
    EXPECT_LE(err, 1e-6 * scale) << "max |dr/du| = " << scale;
    std::printf("  %-36s max |dr/du| %.3e, max |Jet − FD| %.3e\n", space[i].path.c_str(), scale, err);
  }
}

// ---------------------------------------------------------------------------
// Determinism

// Two scenarios (runs in parallel inside each evaluation), two parameters.
json TwoScenarioStudy(int threads, const json& optimizer) {
  json d = ExactStudy(2, 20.0, json());
  d["simulation"]["duration"] = 0.3;
  d["simulation"]["rtol"] = 1e-8;
  d["simulation"]["atol"] = 1e-11;
  d["scenarios"].push_back({{"name", "half_step"}, {"reference", {{"type", "step"}, {"target", {0.5, 0.5}}}}});
  d["tuning"] = {
      {"parameters", json::array({{{"path", "/controllers/0/k1/1"}, {"lower", 5}, {"upper", 100}, {"scale", "log"}},
                                  {{"path", "/controllers/0/k2/1"}, {"lower", 500}, {"upper", 5000}, {"scale", "log"}}})},
      {"objective", json::array({{{"metric", "ise"}, {"scenario", "all"}, {"joint", "sum"}},
                                 {{"metric", "peak_torque"}, {"scenario", "all"}, {"joint", 2}, {"weight", 2e-5},
                                  {"aggregate", "worst"}}})},
      {"optimizer", optimizer},
      {"threads", threads}};
  return d;
}

// Bitwise equality of two tuning results.
void ExpectIdentical(const TuningResult& a, const TuningResult& b) {
  ASSERT_EQ(a.history.size(), b.history.size());
  for (std::size_t i = 0; i < a.history.size(); ++i) {
    EXPECT_EQ(a.history[i].evaluation, b.history[i].evaluation);
    EXPECT_EQ(a.history[i].values, b.history[i].values) << "evaluation " << i + 1;
    EXPECT_EQ(a.history[i].result.cost, b.history[i].result.cost) << "evaluation " << i + 1;
  }
  EXPECT_EQ(a.best.values, b.best.values);
  EXPECT_EQ(a.best.result.cost, b.best.result.cost);
  EXPECT_EQ(a.summary.termination_reason, b.summary.termination_reason);
}

TEST(TunerDeterminism, SameSeedGivesTheSameResult) {
  const json optimizer = {{"algorithm", "GN_CRS2_LM"}, {"max_evaluations", 30}, {"seed", 7}};
  const TuningResult a = Tune(Parse(TwoScenarioStudy(1, optimizer)));
  const TuningResult b = Tune(Parse(TwoScenarioStudy(1, optimizer)));
  ExpectIdentical(a, b);
  // The seed matters (else the check above could not fail): another seed, another search.
  json other = optimizer;
  other["seed"] = 8;
  const TuningResult c = Tune(Parse(TwoScenarioStudy(1, other)));
  ASSERT_EQ(c.history.size(), a.history.size());
  bool differs = false;
  for (std::size_t i = 0; i < a.history.size(); ++i) differs = differs || a.history[i].values != c.history[i].values;
  EXPECT_TRUE(differs) << "seeds 7 and 8 gave the same search";
}

TEST(TunerDeterminism, ThreadsDoNotChangeTheResultWithParallelRuns) {
  const json optimizer = {{"algorithm", "LN_BOBYQA"}, {"max_evaluations", 25}};
  const TuningResult one = Tune(Parse(TwoScenarioStudy(1, optimizer)));
  const TuningResult two = Tune(Parse(TwoScenarioStudy(2, optimizer)));
  EXPECT_EQ(one.summary.threads, 1);
  EXPECT_EQ(two.summary.threads, 2);
  ExpectIdentical(one, two);
}

TEST(TunerDeterminism, ThreadsDoNotChangeTheResultWithParallelRestarts) {
  const json optimizer = {{"algorithm", "LN_BOBYQA"}, {"max_evaluations", 36}, {"restarts", 3}, {"seed", 3}};
  const TuningResult one = Tune(Parse(TwoScenarioStudy(1, optimizer)));
  const TuningResult two = Tune(Parse(TwoScenarioStudy(2, optimizer)));
  ExpectIdentical(one, two);
  ASSERT_EQ(two.summary.details["phases"].size(), 3u);
  // The first restart starts at the spec's point: its first evaluation is the baseline.
  ASSERT_FALSE(two.history.empty());
  EXPECT_EQ(two.history[0].values, two.baseline.values);
  EXPECT_EQ(two.history[0].result.cost, two.baseline.result.cost);
  // 36 evaluations split over 3 starts, in restart order.
  long total = 0;
  for (const json& phase : two.summary.details["phases"]) {
    EXPECT_LE(phase["evaluations"].get<long>(), 12);
    total += phase["evaluations"].get<long>();
  }
  EXPECT_EQ(total, two.summary.evaluations);
}

// ---------------------------------------------------------------------------
// Failing candidates

// Md = [[0.05, a2], [a2, 1e-4]] is positive definite iff a2² < 5e-6 (|a2| < 2.236e-3):
// DIRECT on a2 ∈ [−0.01, 0.01] samples both sides.
TEST(TunerFailures, RejectedCandidateIsPenalisedAndTheStudyContinues) {
  const json doc = json::parse(R"({
    "name": "md_failures",
    "simulation": {"duration": 0.05, "output_step": 0.01},
    "scenarios": [{"name": "step", "reference": {"type": "step", "target": [0.2, 0.2]}}],
    "controllers": [{"name": "h", "type": "hybrid", "T_C": 0.02,
                     "backstepping": {"k1": [20, 20], "k2": [400, 400]}}],
    "tuning": {"parameters": [{"path": "/controllers/0/pch/a/1", "lower": -0.01, "upper": 0.01}],
               "objective": [{"metric": "ise", "joint": "sum"}],
               "optimizer": {"algorithm": "GN_DIRECT_L", "max_evaluations": 15},
               "failure_cost": 1234.5}})");
  const TuningResult r = Tune(Parse(doc));
  EXPECT_EQ(r.summary.evaluations, 15) << "the study stopped early";
  ASSERT_EQ(r.history.size(), 15u);
  int rejected = 0, accepted = 0;
  for (const EvaluationRecord& rec : r.history) {
    const double a2 = rec.values[0];
    if (a2 * a2 >= 0.05 * 1e-4) {
      ++rejected;
      EXPECT_TRUE(rec.result.failed) << "a2 = " << a2;
      EXPECT_FALSE(rec.result.feasible);
      EXPECT_EQ(rec.result.cost, 1234.5);
      EXPECT_NE(rec.result.failure.find("positive definite"), std::string::npos) << rec.result.failure;
      EXPECT_EQ(rec.result.failure_kind, "rejected");
    } else {
      ++accepted;
      EXPECT_FALSE(rec.result.failed) << "a2 = " << a2 << ": " << rec.result.failure;
      EXPECT_LT(rec.result.cost, 1.0);  // ISE of a 0.2 rad step over 0.05 s is below 0.2² · 0.05 · 2
    }
  }
  EXPECT_GT(rejected, 0);
  EXPECT_GT(accepted, 0);
  const std::map<std::string, long> expected{{"total", rejected}, {"rejected", rejected}};
  EXPECT_EQ(CountFailures(r.history), expected);
  EXPECT_TRUE(r.best.result.feasible);
  EXPECT_LT(r.best.values[0] * r.best.values[0], 0.05 * 1e-4);
}

// A zero-order hold at 10 ms destabilises the loop when k2·T_s is large
// (the held command overshoots): large k2 diverge (or exhaust max_steps).
TEST(TunerFailures, DivergingSimulationIsPenalisedAndTheStudyContinues) {
  const json doc = json::parse(R"({
    "name": "zoh_failures",
    "simulation": {"duration": 1.0, "output_step": 0.01, "max_steps": 20000},
    "scenarios": [{"name": "step", "reference": {"type": "step", "target": [0, 1]}, "sample_time": 0.01}],
    "controllers": [{"name": "bs", "type": "backstepping", "k1": [5, 5], "k2": [10, 50]}],
    "tuning": {"parameters": [{"path": "/controllers/0/k2/1", "lower": 10, "upper": 10000, "scale": "log"}],
               "objective": [{"metric": "ise", "joint": 2}],
               "optimizer": {"algorithm": "GN_DIRECT_L", "max_evaluations": 12},
               "failure_cost": 777}})");
  const TuningResult r = Tune(Parse(doc));
  ASSERT_EQ(r.history.size(), 12u) << "the study stopped early";
  int failed = 0;
  for (const EvaluationRecord& rec : r.history) {
    if (rec.result.failed) {
      ++failed;
      EXPECT_EQ(rec.result.cost, 777);
      EXPECT_FALSE(rec.result.feasible);
      EXPECT_TRUE(rec.result.failure.find("bound_exceeded") != std::string::npos ||
                  rec.result.failure.find("non_finite_state") != std::string::npos ||
                  rec.result.failure.find("step_size_underflow") != std::string::npos ||
                  rec.result.failure.find("max_steps") != std::string::npos)
          << rec.result.failure;
      EXPECT_TRUE(rec.result.failure_kind == "diverged" || rec.result.failure_kind == "max_steps")
          << rec.result.failure_kind;
      EXPECT_GT(rec.values[0], 100.0) << "k2 T_s = " << rec.values[0] * 0.01 << " failed";
    } else {
      EXPECT_LT(rec.result.cost, 1.0);  // ISE of a unit step over 1 s is below 1
    }
  }
  EXPECT_GT(failed, 0);
  EXPECT_LT(failed, 12);
  const std::map<std::string, long> counts = CountFailures(r.history);
  EXPECT_EQ(counts.at("total"), failed);
  EXPECT_EQ(counts.count("diverged") ? counts.at("diverged") : 0, failed - (counts.count("max_steps") ? counts.at("max_steps") : 0));
  EXPECT_FALSE(r.best.result.failed);
}

// ---------------------------------------------------------------------------
// Termination reasons

TEST(TunerTermination, NloptResultNamesAreNloptsOwnNames) {
  for (int code : {NLOPT_SUCCESS, NLOPT_STOPVAL_REACHED, NLOPT_FTOL_REACHED, NLOPT_XTOL_REACHED, NLOPT_MAXEVAL_REACHED,
                   NLOPT_MAXTIME_REACHED, NLOPT_FAILURE, NLOPT_INVALID_ARGS, NLOPT_OUT_OF_MEMORY, NLOPT_ROUNDOFF_LIMITED,
                   NLOPT_FORCED_STOP}) {
    std::string expected = nlopt_result_to_string(static_cast<nlopt_result>(code));
    for (char& c : expected) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    EXPECT_EQ(NloptResultName(code), expected) << code;
  }
  EXPECT_STREQ(NloptResultName(NLOPT_ROUNDOFF_LIMITED), "roundoff_limited");
  EXPECT_STREQ(NloptResultName(12345), "unknown");
}

TEST(TunerTermination, ReasonsAreReportedAsStrings) {
  {  // budget spent: exactly max_evaluations recorded, reported as maxeval_reached, not forced_stop
    const TuningResult r = Tune(Parse(ExactStudy(2, 50.0, NloptTuning({{"algorithm", "LN_BOBYQA"}, {"max_evaluations", 5}}))));
    EXPECT_EQ(r.summary.termination_reason, "maxeval_reached");
    EXPECT_EQ(r.summary.evaluations, 5);
    EXPECT_EQ(r.history.size(), 5u);
    for (std::size_t i = 0; i < r.history.size(); ++i) EXPECT_EQ(r.history[i].evaluation, static_cast<long>(i) + 1);
    EXPECT_NE(r.summary.BriefReport().find("maxeval_reached"), std::string::npos) << r.summary.BriefReport();
  }
  {  // one Ceres iteration
    json tuning = {{"parameters", K1Parameter(1)},
                   {"objective", json::array({{{"metric", "ise"}, {"joint", 1}}})},
                   {"optimizer", {{"library", "ceres"}, {"max_iterations", 1}, {"sample_step", 0.01}}}};
    const TuningResult r = Tune(Parse(ExactStudy(1, 40.0, tuning)));
    EXPECT_EQ(r.summary.termination_reason, ceres::TerminationTypeToString(ceres::NO_CONVERGENCE))
        << r.summary.message;
    EXPECT_FALSE(r.summary.message.empty());
  }
  {  // a stop request from the progress callback
    std::atomic<bool> stop{false};
    TuneControl control;
    control.stop = &stop;
    control.progress = [&](const TuneProgress& p) {
      if (p.done >= 3) stop = true;
    };
    const TuningResult r =
        Tune(Parse(ExactStudy(2, 50.0, NloptTuning({{"algorithm", "LN_BOBYQA"}, {"max_evaluations", 50}}))), control);
    EXPECT_EQ(r.summary.termination_reason, "interrupted");
    EXPECT_EQ(r.summary.evaluations, 3);
  }
}

// A local optimizer's first evaluation is the spec's point bit for bit (log
// scale; a start at which the plain unit-cube maps do not round-trip).
TEST(TunerStart, FirstEvaluationIsTheSpecsPointBitForBit) {
  const ParameterSpace plain(Parse(ExactStudy(2, 50.0, NloptTuning({}))).tuning->parameters);
  double start = 0.0;
  for (double k1 : {50.0, 20.0, 33.3, 7.0, 91.0, 12.5}) {
    if (plain.ToValue(0, plain.ToUnit(0, k1)) != k1) {
      start = k1;
      break;
    }
  }
  ASSERT_NE(start, 0.0) << "no start whose plain log round trip is inexact";
  const TuningResult r = Tune(
      Parse(ExactStudy(2, start, NloptTuning({{"algorithm", "LN_BOBYQA"}, {"max_evaluations", 3}}))));
  ASSERT_FALSE(r.history.empty());
  EXPECT_EQ(r.history[0].values, std::vector<double>{start});
  EXPECT_EQ(r.baseline.values, std::vector<double>{start});
  EXPECT_EQ(r.history[0].result.cost, r.baseline.result.cost);
}

// The progress callback counts every evaluation of the study once, across the
// main phase (restarts in parallel) and the local polish, never beyond the
// budget, and its best feasible cost is the running minimum of the history.
TEST(TunerProgress, CountsAcrossPhasesUpToTheBudgetWithTheRunningBest) {
  json optimizer = {{"algorithm", "GN_DIRECT_L"}, {"max_evaluations", 12}, {"restarts", 2},
                    {"local", {{"algorithm", "LN_BOBYQA"}, {"max_evaluations", 8}}}};
  json tuning = NloptTuning(optimizer);
  tuning["threads"] = 2;
  std::vector<TuneProgress> calls;
  TuneControl control;
  control.progress = [&](const TuneProgress& p) { calls.push_back(p); };
  const TuningResult r = Tune(Parse(ExactStudy(2, 50.0, tuning)), control);
  ASSERT_EQ(static_cast<long>(calls.size()), r.summary.evaluations);
  std::vector<std::string> phases;
  for (std::size_t i = 0; i < calls.size(); ++i) {
    EXPECT_EQ(calls[i].done, static_cast<long>(i) + 1);
    EXPECT_EQ(calls[i].budget, 2 * 6 + 8);  // 12 split over 2 restarts, then the polish
    if (phases.empty() || phases.back() != calls[i].phase) phases.push_back(calls[i].phase);
  }
  ASSERT_FALSE(phases.empty());
  EXPECT_EQ(phases.back(), "local polish");
  for (std::size_t i = 0; i + 1 < phases.size(); ++i) {
    EXPECT_TRUE(phases[i] == "restart 1 of 2" || phases[i] == "restart 2 of 2") << phases[i];
  }
  // The history is in the study's order (restart 1, restart 2, polish); the
  // polish comes last in both, so the running best agrees at the end.
  double best = std::numeric_limits<double>::infinity();
  for (const EvaluationRecord& rec : r.history) {
    if (rec.result.feasible && !rec.result.failed) best = std::min(best, rec.result.cost);
  }
  ASSERT_TRUE(calls.back().best_feasible_cost.has_value());
  EXPECT_EQ(*calls.back().best_feasible_cost, best);
}

// best is the feasible evaluation of least cost, and never worse than the baseline.
TEST(TunerInvariants, BestIsTheLeastCostEvaluation) {
  const TuningResult r = Tune(Parse(TwoScenarioStudy(0, {{"algorithm", "LN_COBYLA"}, {"max_evaluations", 20}})));
  ASSERT_FALSE(r.history.empty());
  EXPECT_LE(r.best.result.cost, r.baseline.result.cost);
  for (const EvaluationRecord& rec : r.history) EXPECT_LE(r.best.result.cost, rec.result.cost);
  bool found = false;
  for (const EvaluationRecord& rec : r.history) found = found || (rec.values == r.best.values && rec.result.cost == r.best.result.cost);
  EXPECT_TRUE(found || r.best.values == r.baseline.values);
}

// ---------------------------------------------------------------------------
// Short runs of every backend: the cases the sanitized build (scripts/harden)
// runs, so that the pagmo algorithms (a batch one, a one-at-a-time one, gaco's
// own constraints, nsga2's fronts), Ceres' Jacobians and NLopt's gradient path
// run under AddressSanitizer and UndefinedBehaviorSanitizer. Each on a 0.05 s
// horizon at rtol 1e-6, through a journal: its evaluation count, and finite
// results both returned and journaled.

class ShortBackendRun : public scaratune_test::TempDirTest {
 protected:
  static json ShortStudy(const json& tuning) {
    return {{"name", "short_backend"},
            {"simulation", {{"duration", 0.05}, {"output_step", 0.01}, {"rtol", 1e-6}, {"atol", 1e-9}}},
            {"scenarios", json::array({{{"name", "step"}, {"reference", {{"type", "step"}, {"target", {0, 1}}}}}})},
            {"controllers", json::array({{{"name", "bs"}, {"type", "backstepping"}, {"k1", {50, 50}}, {"k2", {400, 400}}}})},
            {"tuning", tuning}};
  }
  static json Parameters() {
    return json::array({{{"path", "/controllers/0/k1/1"}, {"lower", 5}, {"upper", 500}, {"scale", "log"}},
                        {{"path", "/controllers/0/k2/1"}, {"lower", 5}, {"upper", 5000}, {"scale", "log"}}});
  }
  static json Objective() {
    return json::array({{{"metric", "ise"}, {"joint", 2}}, {{"metric", "peak_torque"}, {"joint", 2}, {"weight", 1e-4}}});
  }

  // Tunes `doc` through a journal in the test folder.
  TuningResult TuneJournaled(const json& doc) {
    const Study study = Parse(doc);
    std::string warnings;
    Journal journal(Path(), "tune", StudyFingerprint("tune", study), false, &warnings);
    TuneControl control;
    control.journal = &journal;
    return Tune(study, control);
  }
  ParetoResult ParetoJournaled(const json& doc) {
    const Study study = Parse(doc);
    std::string warnings;
    Journal journal(Path(), "pareto", StudyFingerprint("pareto", study), false, &warnings);
    TuneControl control;
    control.journal = &journal;
    return RunPareto(study, control);
  }
  std::string Path() const { return dir_ + "/journal.jsonl"; }

  // The journal: its header, then one line per evaluation (the baseline's
  // first), each with a finite cost and finite metrics.
  void ExpectJournaled(long evaluations) {
    const std::vector<std::string> lines = scaratune_test::Lines(scaratune_test::ReadText(Path()));
    ASSERT_EQ(static_cast<long>(lines.size()), evaluations + 2) << "header, baseline, evaluations";
    for (std::size_t i = 1; i < lines.size(); ++i) {
      const CostResult r = CostResultFromJournal(json::parse(lines[i])["result"]);
      EXPECT_FALSE(r.failed) << lines[i];
      ExpectFinite(r);
    }
  }
  static void ExpectFinite(const CostResult& r) {
    EXPECT_TRUE(std::isfinite(r.cost));
    for (double v : r.objective_terms) EXPECT_TRUE(std::isfinite(v));
    for (double v : r.constraint_values) EXPECT_TRUE(std::isfinite(v));
  }
  static void ExpectFinite(const std::vector<EvaluationRecord>& records) {
    for (const EvaluationRecord& e : records) {
      ExpectFinite(e.result);
      for (double v : e.values) EXPECT_TRUE(std::isfinite(v));
    }
  }
};

// Every single-objective family but gaco (below): each is checked in the Release
// suite only by its PagmoBeatsRandomSearch case, which is too long for the sanitized run.
TEST_F(ShortBackendRun, PagmoSingleObjectiveAlgorithms) {
  for (const char* algorithm : {"pso_gen", "sade", "de1220", "cmaes", "xnes"}) {
    SCOPED_TRACE(algorithm);
    const TuningResult r = TuneJournaled(ShortStudy(
        {{"parameters", Parameters()},
         {"objective", Objective()},
         {"optimizer", {{"library", "pagmo"}, {"algorithm", algorithm}, {"population", 8}, {"generations", 2}, {"seed", 1}}}}));
    EXPECT_EQ(r.summary.termination_reason, "generations_done") << r.summary.message;
    EXPECT_EQ(r.summary.evaluations, 8 * 3);
    ASSERT_EQ(r.history.size(), 24u);
    ExpectFinite(r.history);
    ExpectJournaled(24);
  }
}

TEST_F(ShortBackendRun, PagmoGacoWithItsOwnConstraints) {
  const TuningResult r = TuneJournaled(ShortStudy(
      {{"parameters", Parameters()},
       {"objective", json::array({{{"metric", "ise"}, {"joint", 2}}})},
       {"constraints", json::array({{{"metric", "peak_torque"}, {"joint", 2}, {"max", 100.0}}})},
       {"optimizer", {{"library", "pagmo"}, {"algorithm", "gaco"}, {"population", 8}, {"generations", 2}, {"seed", 1}}}}));
  EXPECT_EQ(r.summary.details["constraints"], "native");
  EXPECT_EQ(r.summary.evaluations, 24);
  ASSERT_EQ(r.history.size(), 24u);
  ExpectFinite(r.history);
  long infeasible = 0;
  for (const EvaluationRecord& e : r.history) infeasible += e.result.feasible ? 0 : 1;
  EXPECT_GT(infeasible, 0) << "the constraint had something to do";
  EXPECT_LT(infeasible, 24);
  ExpectJournaled(24);
}

TEST_F(ShortBackendRun, PagmoParetoMethods) {
  for (const char* method : {"nsga2", "moead", "nspso"}) {
    SCOPED_TRACE(method);
    json doc = ShortStudy({{"parameters", Parameters()},
                           {"optimizer", {{"library", "pagmo"}, {"population", 8}, {"generations", 2}, {"seed", 1}}}});
    doc["pareto"] = {{"objectives", json::array({{{"metric", "ise"}, {"joint", 2}}, {{"metric", "peak_torque"}, {"joint", 2}}})},
                     {"method", method}};
    const ParetoResult r = ParetoJournaled(doc);
    EXPECT_EQ(r.status, "complete");
    EXPECT_EQ(r.evaluations, 24);
    ASSERT_FALSE(r.front.empty());
    ExpectFinite(r.front);
    EXPECT_TRUE(std::isfinite(r.hypervolume) && r.hypervolume > 0.0);
    ExpectJournaled(24);
  }
}

// Levenberg–Marquardt on Jet simulations: the start and one candidate per iteration.
TEST_F(ShortBackendRun, CeresTwoIterations) {
  const TuningResult r = TuneJournaled(ShortStudy(
      {{"parameters", Parameters()},
       {"objective", json::array({{{"metric", "ise"}, {"joint", 2}}, {{"metric", "control_energy"}, {"weight", 1e-6}}})},
       {"optimizer", {{"library", "ceres"}, {"max_iterations", 2}, {"sample_step", 0.005}, {"torque_weight", 1e-6}}}}));
  EXPECT_EQ(r.summary.library, "ceres");
  EXPECT_EQ(r.summary.evaluations, 3) << r.summary.message;
  ASSERT_EQ(r.history.size(), 3u);
  ExpectFinite(r.history);
  ExpectJournaled(3);
}

// NLopt's gradient path: SLSQP on exact (Jet) gradients, five evaluations.
TEST_F(ShortBackendRun, NloptSlsqpFiveEvaluations) {
  const TuningResult r = TuneJournaled(ShortStudy(
      {{"parameters", Parameters()},
       {"objective", Objective()},
       {"constraints", json::array({{{"metric", "ise"}, {"joint", 2}, {"max", 1.0}}})},
       {"optimizer", {{"algorithm", "LD_SLSQP"}, {"max_evaluations", 5}}}}));
  EXPECT_EQ(r.summary.evaluations, 5) << r.summary.message;
  ASSERT_EQ(r.history.size(), 5u);
  ExpectFinite(r.history);
  for (const EvaluationRecord& e : r.history) {
    ASSERT_TRUE(e.result.gradient) << "each evaluation carries the cost's gradient";
    ASSERT_EQ(e.result.gradient->cost.size(), 2u);
    for (double g : e.result.gradient->cost) EXPECT_TRUE(std::isfinite(g));
  }
  ExpectJournaled(5);
}

}  // namespace tuner_test
