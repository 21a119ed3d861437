// Tests of the closed-loop simulator: the adaptive Radau solution against a
// fine RK4 reference on the paper cases, Jet vs double runs and Jet
// derivatives vs finite differences, saturation, zero-order hold (against an
// independent sampled-data loop), breakpoints, the β re-trigger, divergence.
#include <algorithm>
#include <cmath>
#include <vector>

#include <ceres/jet.h>
#include <gtest/gtest.h>

#include "scaratune/simulation/simulator.h"

namespace scaratune {
namespace simulator_test {

using Jet12 = ceres::Jet<double, 12>;

// Times at which to compare two runs: a uniform grid, a log-spaced grid through
// the initial transient (poles near −2e5 rad/s), and every step end and step
// midpoint of `run` (the midpoints probe the dense output between nodes).
std::vector<double> ComparisonTimes(const SimulationResult<double>& run, double duration) {
  std::vector<double> times;
  for (int i = 0; i <= 2000; ++i) times.push_back(duration * i / 2000.0);
  for (double t = 1e-7; t < 1e-2; t *= 1.2) times.push_back(t);
  for (const auto& seg : run.solution.segments) {
    times.push_back(seg.t_end);
    times.push_back(seg.t0 + 0.5 * (seg.t_end - seg.t0));
  }
  return times;
}

double MaxJointDifference(const SimulationResult<double>& a, const SimulationResult<double>& b,
                          const std::vector<double>& times) {
  double worst = 0.0;
  for (double t : times) {
    const Vec4<double> xa = a.solution.Evaluate(t), xb = b.solution.Evaluate(t);
    worst = std::max(worst, (xa.head<2>() - xb.head<2>()).cwiseAbs().maxCoeff());
  }
  return worst;
}

struct PaperCase {
  const char* name;
  ControllerType type;
  ReferenceType reference;
};

TEST(SimulatorTest, AdaptiveAgreesWithFineRk4OnPaperCases) {
  // Horizon 0.5 s: it holds the whole step transient and a quarter period of the
  // cosine; 2 s of RK4 at 1e-6 would cost ~10 s per case.
  const double duration = 0.5;
  const PaperCase cases[] = {{"hybrid step", ControllerType::kHybrid, ReferenceType::kStep},
                             {"backstepping step", ControllerType::kBackstepping, ReferenceType::kStep},
                             {"pch step", ControllerType::kPch, ReferenceType::kStep},
                             {"hybrid cosine", ControllerType::kHybrid, ReferenceType::kCosine}};
  for (const PaperCase& c : cases) {
    ControllerParams<double> controller;  // paper gains, T_C = 0.3, t1 = 1e-4
    controller.type = c.type;
    ScenarioOptions scenario;  // step qd = (1, 1) from rest; cosine offset/amplitude (1, 0.5), ω = π
    scenario.reference.type = c.reference;
    SimulationOptions adaptive;
    adaptive.duration = duration;
    adaptive.integrator.rtol = 1e-8;
    adaptive.integrator.atol = 1e-11;
    SimulationOptions rk4 = adaptive;
    rk4.integrator.type = IntegratorType::kRk4;
    rk4.integrator.rk4_step = 2e-6;  // |λ| h ≈ 0.4 on the −2e5 rad/s poles (stable below 2.785)
    SimulationOptions rk4_half = rk4;
    rk4_half.integrator.rk4_step = 1e-6;

    const SimulationResult<double> a = Simulate<double>(ModelType::kPaper, controller, scenario, adaptive);
    const SimulationResult<double> r = Simulate<double>(ModelType::kPaper, controller, scenario, rk4);
    const SimulationResult<double> rh = Simulate<double>(ModelType::kPaper, controller, scenario, rk4_half);
    ASSERT_EQ(a.status, SolverStatus::kOk) << c.name << ": " << a.message;
    ASSERT_EQ(r.status, SolverStatus::kOk) << c.name;
    ASSERT_EQ(rh.status, SolverStatus::kOk) << c.name;

    const std::vector<double> times = ComparisonTimes(a, duration);
    // Richardson: the error of RK4 at h/2 is ≈ |x(h) − x(h/2)| / 15.
    const double rk4_error = MaxJointDifference(r, rh, times) / 15.0;
    const double difference = MaxJointDifference(a, rh, times);
    // The adaptive run must agree with the reference to within the reference's own
    // error (×2 for the Richardson estimate being an estimate) plus 10 × rtol on
    // O(1) angles for its own global error.
    EXPECT_LT(difference, 2.0 * rk4_error + 10.0 * adaptive.integrator.rtol)
        << c.name << ": rk4 error estimate " << rk4_error;
    // Not a comparison of two flat signals.
    double travel = 0.0;
    for (double t : times) travel = std::max(travel, (a.solution.Evaluate(t).head<2>() - a.solution.Evaluate(0.0).head<2>()).cwiseAbs().maxCoeff());
    EXPECT_GT(travel, 0.5) << c.name;
  }
}

// ---------------------------------------------------------------------------
// Jet runs

// Moderate backstepping gains so that the hybrid blend still matters at t = 0.3
// (with the paper's k1 = 1000 the error is ~0 after 10 ms and every derivative of
// q1(0.3) is ~1e-12, which would make the comparison vacuous).
ControllerParams<double> ModerateHybrid() {
  ControllerParams<double> c;  // paper PCH gains, T_C = 0.3, t1 = 1e-4
  c.backstepping.k1 << 5.0, 5.0;
  c.backstepping.k2 << 20.0, 20.0;
  return c;
}

// The 12 controller parameters as Jet<12> with unit seeds, in the order
// k1(0..1), k2(0..1), KP(0..1), KD(0..1), a(0..2), T_C.
ControllerParams<Jet12> Lift(const ControllerParams<double>& c) {
  ControllerParams<Jet12> j;
  j.type = c.type;
  j.t1 = c.t1;
  j.beta = c.beta;
  for (int k = 0; k < 2; ++k) {
    j.backstepping.k1(k) = Jet12(c.backstepping.k1(k), k);
    j.backstepping.k2(k) = Jet12(c.backstepping.k2(k), 2 + k);
    j.pch.KP(k) = Jet12(c.pch.KP(k), 4 + k);
    j.pch.KD(k) = Jet12(c.pch.KD(k), 6 + k);
  }
  for (int k = 0; k < 3; ++k) j.pch.a(k) = Jet12(c.pch.a(k), 8 + k);
  j.T_C = Jet12(c.T_C, 11);
  return j;
}

SimulationOptions TightOptions(double duration) {
  SimulationOptions o;
  o.duration = duration;
  o.integrator.rtol = 1e-10;
  o.integrator.atol = 1e-12;
  return o;
}

TEST(SimulatorTest, JetRunHasSameValuesAsDoubleRun) {
  const ControllerParams<double> c = ModerateHybrid();
  const ScenarioOptions scenario;
  const SimulationOptions options = TightOptions(0.5);
  const SimulationResult<double> d = Simulate<double>(ModelType::kPaper, c, scenario, options);
  const SimulationResult<Jet12> j = Simulate<Jet12>(ModelType::kPaper, Lift(c), scenario, options);
  ASSERT_EQ(d.status, SolverStatus::kOk);
  ASSERT_EQ(j.status, SolverStatus::kOk);
  // The stage equations are solved on values in double (integrator.h), so the
  // Jet run takes the double run's steps and its value parts are the double
  // run's numbers, bit for bit (README, Integrators).
  EXPECT_EQ(j.stats.accepted_steps, d.stats.accepted_steps);
  EXPECT_EQ(j.stats.rejected_steps, d.stats.rejected_steps);
  ASSERT_EQ(j.solution.segments.size(), d.solution.segments.size());
  for (std::size_t i = 0; i < d.solution.segments.size(); ++i) {
    const auto& sd = d.solution.segments[i];
    const auto& sj = j.solution.segments[i];
    ASSERT_EQ(sj.t0, sd.t0) << "segment " << i;
    ASSERT_EQ(sj.h, sd.h) << "segment " << i;
    ASSERT_EQ(sj.t_end, sd.t_end) << "segment " << i;
    for (int r = 0; r < 4; ++r) {
      for (int k = 0; k < 4; ++k) ASSERT_EQ(sj.coeff(r, k).a, sd.coeff(r, k)) << "segment " << i;
    }
  }
}

TEST(SimulatorTest, JetDerivativesMatchCentralDifferences) {
  const ControllerParams<double> c = ModerateHybrid();
  const ScenarioOptions scenario;
  const SimulationOptions options = TightOptions(0.5);
  const double t_probe = 0.3;
  const SimulationResult<Jet12> j = Simulate<Jet12>(ModelType::kPaper, Lift(c), scenario, options);
  ASSERT_EQ(j.status, SolverStatus::kOk);
  const Jet12 q1 = j.solution.Evaluate(t_probe)(0);

  struct Param {
    const char* name;
    int index;  // in the Jet
    double* (*field)(ControllerParams<double>*);
  };
  const Param params[] = {
      {"T_C", 11, [](ControllerParams<double>* p) { return &p->T_C; }},
      {"k1[0]", 0, [](ControllerParams<double>* p) { return &p->backstepping.k1(0); }},
      {"KD[1]", 7, [](ControllerParams<double>* p) { return &p->pch.KD(1); }},
      {"a1", 8, [](ControllerParams<double>* p) { return &p->pch.a(0); }},
  };
  for (const Param& p : params) {
    ControllerParams<double> plus = c, minus = c;
    const double value = *p.field(&plus);
    const double delta = 1e-4 * std::abs(value);
    *p.field(&plus) = value + delta;
    *p.field(&minus) = value - delta;
    const SimulationResult<double> rp = Simulate<double>(ModelType::kPaper, plus, scenario, options);
    const SimulationResult<double> rm = Simulate<double>(ModelType::kPaper, minus, scenario, options);
    ASSERT_EQ(rp.status, SolverStatus::kOk);
    ASSERT_EQ(rm.status, SolverStatus::kOk);
    const double fd = (rp.solution.Evaluate(t_probe)(0) - rm.solution.Evaluate(t_probe)(0)) / (2.0 * delta);
    const double ad = q1.v(p.index);
    // Central difference: truncation ~(δ/p)² = 1e-8 relative; integration noise up to
    // ~rtol·|q1|/δ when the perturbed runs take different steps, ≲ 4e-4 of these
    // derivatives. 1e-3 relative bounds both; a derivative dropped or mis-propagated
    // anywhere in the loop is off by O(1).
    EXPECT_NEAR(ad, fd, 1e-3 * std::abs(fd)) << p.name;
    EXPECT_GT(std::abs(fd), 1e-6) << p.name << ": q1(0.3) does not depend on it";
  }
}

// Every state component at t_probe against central differences in each of the
// 12 parameters. Tolerance: relative·|fd| (1e-3 bounds the truncation (δ/p)² = 1e-8,
// as above) plus the integration noise of a difference quotient, 10·(atol + rtol·|x|)/δ.
// Returns how many parameters move the state at t_probe beyond that noise.
int ExpectJetDerivativesOfAllParameters(const ControllerParams<double>& c, const ScenarioOptions& scenario,
                                        const SimulationOptions& options, double t_probe, double relative = 1e-3) {
  const SimulationResult<Jet12> j = Simulate<Jet12>(ModelType::kPaper, Lift(c), scenario, options);
  EXPECT_EQ(j.status, SolverStatus::kOk) << j.message;
  if (j.status != SolverStatus::kOk) return 0;
  const Vec4<Jet12> xj = j.solution.Evaluate(t_probe);
  int dependent = 0;
  for (int index = 0; index < 12; ++index) {
    ControllerParams<double> plus = c, minus = c;
    const auto field = [index](ControllerParams<double>* p) -> double* {
      if (index < 2) return &p->backstepping.k1(index);
      if (index < 4) return &p->backstepping.k2(index - 2);
      if (index < 6) return &p->pch.KP(index - 4);
      if (index < 8) return &p->pch.KD(index - 6);
      if (index < 11) return &p->pch.a(index - 8);
      return &p->T_C;
    };
    const double value = *field(&plus);
    const double delta = 1e-4 * std::abs(value);
    *field(&plus) = value + delta;
    *field(&minus) = value - delta;
    const SimulationResult<double> rp = Simulate<double>(ModelType::kPaper, plus, scenario, options);
    const SimulationResult<double> rm = Simulate<double>(ModelType::kPaper, minus, scenario, options);
    EXPECT_EQ(rp.status, SolverStatus::kOk);
    EXPECT_EQ(rm.status, SolverStatus::kOk);
    const Vec4<double> xp = rp.solution.Evaluate(t_probe), xm = rm.solution.Evaluate(t_probe);
    bool depends = false;
    for (int k = 0; k < 4; ++k) {
      const double fd = (xp(k) - xm(k)) / (2.0 * delta);
      const double noise = 10.0 * (options.integrator.atol + options.integrator.rtol * std::abs(xj(k).a)) / delta;
      EXPECT_NEAR(xj(k).v(index), fd, relative * std::abs(fd) + noise) << "parameter " << index << ", state " << k;
      depends = depends || std::abs(fd) > 100.0 * noise;
    }
    dependent += depends;
  }
  return dependent;
}

// A plant beyond the exact, frictionless one: a mismatched inertia with viscous
// and Coulomb friction and a disturbance.
TEST(SimulatorTest, JetDerivativesOfAllParametersOnRealisticPlants) {
  ScenarioOptions mismatch;
  mismatch.plant.inertia_scale = 1.3;
  mismatch.plant.viscous_friction = {0.02, 0.01};
  mismatch.plant.coulomb_friction = {0.05, 0.02};
  mismatch.disturbances.push_back(Disturbance{0, 0.1, 0.2, 0.3});
  EXPECT_GE(ExpectJetDerivativesOfAllParameters(ModerateHybrid(), mismatch, TightOptions(0.5), 0.3), 10)
      << "most parameters move the state at t = 0.3 s";
}

// ---------------------------------------------------------------------------
// Actuator

TEST(SimulatorTest, SaturatedTorqueNeverExceedsLimit) {
  ControllerParams<double> c;  // paper hybrid: peak demands ~1e7 N·m at the step
  ScenarioOptions scenario;
  scenario.actuator.torque_limit = std::array<double, 2>{5.0, 2.0};
  SimulationOptions options;
  options.duration = 1.0;
  const SimulationResult<double> r = Simulate<double>(ModelType::kPaper, c, scenario, options);
  ASSERT_EQ(r.status, SolverStatus::kOk) << r.message;
  ClosedLoop<double> loop(ModelType::kPaper, c, scenario);
  double peak[2] = {0.0, 0.0}, demand[2] = {0.0, 0.0};
  for (const auto& seg : r.solution.segments) {
    const DiscreteState<double>& mode = r.modes[seg.mode];
    for (double theta : {0.0, 0.25, 0.5, 0.75, 1.0}) {
      const double t = seg.t0 + theta * (seg.t_end - seg.t0);
      const Vec4<double> x = seg.Evaluate(t);
      const Eigen::Vector2d tau = loop.AppliedTorque(t, x, mode);
      ControllerInput<double> in;
      in.q = x.head<2>();
      in.dq = x.tail<2>();
      in.ref = EvaluateReference(scenario.reference, t);
      const Eigen::Vector2d raw = ControllerTorque(ModelType::kPaper, c, t, mode.t1, in);
      for (int j = 0; j < 2; ++j) {
        EXPECT_LE(std::abs(tau(j)), (*scenario.actuator.torque_limit)[j]) << "t = " << t;  // exact clamp
        peak[j] = std::max(peak[j], std::abs(tau(j)));
        demand[j] = std::max(demand[j], std::abs(raw(j)));
      }
    }
  }
  for (int j = 0; j < 2; ++j) {
    EXPECT_EQ(peak[j], (*scenario.actuator.torque_limit)[j]);  // the limit is reached
    EXPECT_GT(demand[j], 100.0 * (*scenario.actuator.torque_limit)[j]);  // and saturation was active
  }
}

// Independent sampled-data loop: the controller is evaluated at k·Ts on the state
// there and the plant integrated with that constant torque by fine RK4.
std::vector<Vec4<double>> SampledDataReference(const ControllerParams<double>& c, const ScenarioOptions& s,
                                               double ts, int samples) {
  std::vector<Vec4<double>> out;
  Vec4<double> x(s.initial_state[0], s.initial_state[1], s.initial_state[2], s.initial_state[3]);
  out.push_back(x);
  const auto f = [&](const Vec4<double>& y, const Eigen::Vector2d& tau) {
    Vec4<double> dy;
    dy.head<2>() = y.tail<2>();
    dy.tail<2>() = PlantAcceleration<double>(s.plant, y.head<2>(), y.tail<2>(), tau);
    return dy;
  };
  const int sub = 50;
  for (int k = 0; k < samples; ++k) {
    const double t = k * ts;
    ControllerInput<double> in;
    in.q = x.head<2>();
    in.dq = x.tail<2>();
    in.ref = EvaluateReference(s.reference, t);
    const Eigen::Vector2d tau = Saturate(s.actuator, ControllerTorque(ModelType::kPaper, c, t, c.t1, in));
    const double h = ts / sub;
    for (int i = 0; i < sub; ++i) {
      const Vec4<double> k1 = f(x, tau), k2 = f(x + 0.5 * h * k1, tau), k3 = f(x + 0.5 * h * k2, tau),
                         k4 = f(x + h * k3, tau);
      x += h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4);
    }
    out.push_back(x);
  }
  return out;
}

ControllerParams<double> ModerateHybridForHold() {
  // Gains slow enough for a 1 ms hold: BS poles at −20, −50; PCH with Md ≈ M.
  ControllerParams<double> c;
  c.backstepping.k1 << 20.0, 20.0;
  c.backstepping.k2 << 50.0, 50.0;
  c.pch.KP << 2.0, 2.0;
  c.pch.KD << 0.5, 0.5;
  c.pch.a << 0.07, 0.03, 0.03;
  c.t1 = 0.0105;  // between two sample instants
  return c;
}

// The sample instants do not move with the gains, and between them the torque
// is the one held from the last instant: the state stays differentiable in every
// gain, through the held torque's derivative parts.
TEST(SimulatorTest, JetDerivativesUnderZeroOrderHold) {
  ScenarioOptions scenario;
  scenario.actuator.sample_time = 1e-3;
  EXPECT_GE(ExpectJetDerivativesOfAllParameters(ModerateHybridForHold(), scenario, TightOptions(0.3), 0.2), 10);
}

// The clamp is continuous, so x(t) is differentiable in the gains while a joint
// enters and leaves saturation (the derivative of the clamp switches between the
// controller's and zero); both joints saturate for part of the run here. The
// switches are not located: a step that crosses one has sensitivities with an
// error of first order in its length, which the step control (on values) does
// not see. Measured on q1(0.3)'s derivative in k2[1] against the limit of central
// differences (which agree to 3e-10 over δ = 1e-3..1e-5 of k2 at rtol 1e-12): 3.3 %
// at rtol 1e-8, 0.06 % at 1e-10 (where the quotients at δ = 1e-4 are off by 0.3 %
// themselves), 0.03 % at 1e-12; over all 12 parameters and 4 states at 1e-12 the
// largest is 0.14 % (k2[1], q2), hence rtol 1e-12 and 5e-3 relative here. A clamp
// whose Jet let the derivative through would be off by O(1) once saturated.
TEST(SimulatorTest, JetDerivativesUnderATorqueLimit) {
  ScenarioOptions scenario;
  scenario.actuator.torque_limit = std::array<double, 2>{3.0, 1.0};
  SimulationOptions options = TightOptions(0.5);
  options.integrator.rtol = 1e-12;
  options.integrator.atol = 1e-14;
  EXPECT_GE(ExpectJetDerivativesOfAllParameters(ModerateHybrid(), scenario, options, 0.3, 5e-3), 10);
}

TEST(SimulatorTest, ZeroOrderHoldIsPiecewiseConstantAndMatchesSampledDataLoop) {
  const ControllerParams<double> c = ModerateHybridForHold();
  ScenarioOptions scenario;
  const double ts = 1e-3;
  scenario.actuator.sample_time = ts;
  SimulationOptions options = TightOptions(0.3);
  const SimulationResult<double> r = Simulate<double>(ModelType::kPaper, c, scenario, options);
  ASSERT_EQ(r.status, SolverStatus::kOk) << r.message;
  ClosedLoop<double> loop(ModelType::kPaper, c, scenario);
  const int samples = static_cast<int>(std::lround(options.duration / ts));

  // A segment boundary at every sample instant.
  for (int k = 1; k < samples; ++k) {
    const double tk = k * ts;
    const bool found = std::any_of(r.solution.segments.begin(), r.solution.segments.end(),
                                   [&](const Segment<double, 4>& s) { return std::abs(s.t0 - tk) < 1e-12; });
    EXPECT_TRUE(found) << "no segment starts at " << tk;
  }
  // No step straddles a sample instant, and within each sample interval the applied
  // torque is one constant vector (also across the blend start t1 = 0.0105).
  std::vector<Eigen::Vector2d> held(samples, Eigen::Vector2d::Constant(std::nan("")));
  for (const auto& seg : r.solution.segments) {
    const int k = static_cast<int>(std::floor(seg.t0 / ts + 1e-9));
    EXPECT_LE(seg.t_end, (k + 1) * ts + 1e-12) << "segment " << seg.t0 << "–" << seg.t_end;
    const DiscreteState<double>& mode = r.modes[seg.mode];
    EXPECT_TRUE(mode.holding);
    for (double theta : {0.0, 0.5, 1.0}) {
      const double t = seg.t0 + theta * (seg.t_end - seg.t0);
      const Eigen::Vector2d tau = loop.AppliedTorque(t, seg.Evaluate(t), mode);
      if (std::isnan(held[k](0))) held[k] = tau;
      EXPECT_EQ(tau, held[k]) << "t = " << t;
    }
  }
  // The held torque changes from sample to sample (the hold is not a constant).
  EXPECT_NE(held[0], held[1]);

  // The state at each sample instant equals the independent sampled-data loop.
  const std::vector<Vec4<double>> reference = SampledDataReference(c, scenario, ts, samples);
  double worst = 0.0;
  for (int k = 0; k <= samples; ++k) {
    worst = std::max(worst, (r.solution.Evaluate(std::min(k * ts, options.duration)) - reference[k]).cwiseAbs().maxCoeff());
  }
  // Radau at rtol 1e-10 and RK4 with 20 µs substeps on the non-stiff open-loop plant
  // (error ~1e-14 per interval): 1e-9 = 10 × rtol on states of size ≲ 10.
  EXPECT_LT(worst, 1e-9);
}

TEST(SimulatorTest, DisturbanceEdgesAndBlendStartAreSegmentBoundaries) {
  ControllerParams<double> c;  // paper hybrid, t1 = 1e-4
  ScenarioOptions scenario;
  Disturbance d;
  d.joint = 0;
  d.start = 0.6;
  d.end = 0.8;
  d.torque = 10.0;
  scenario.disturbances.push_back(d);
  Disturbance d2;  // open-ended, on the other joint
  d2.joint = 1;
  d2.start = 0.9;
  d2.torque = -3.0;
  scenario.disturbances.push_back(d2);
  SimulationOptions options;
  options.duration = 1.0;

  const std::vector<double> breaks = Breakpoints(scenario, c, options.duration);
  const std::vector<double> expected_breaks{0.0, 1e-4, 0.6, 0.8, 0.9, 1.0};
  EXPECT_EQ(breaks, expected_breaks);

  const SimulationResult<double> r = Simulate<double>(ModelType::kPaper, c, scenario, options);
  ASSERT_EQ(r.status, SolverStatus::kOk) << r.message;
  for (double b : {1e-4, 0.6, 0.8, 0.9}) {
    const bool starts = std::any_of(r.solution.segments.begin(), r.solution.segments.end(),
                                    [&](const Segment<double, 4>& s) { return s.t0 == b; });
    EXPECT_TRUE(starts) << "no segment starts at " << b;
  }
  for (const auto& seg : r.solution.segments) {
    for (double b : expected_breaks) {
      EXPECT_FALSE(seg.t0 < b && b < seg.t_end) << "segment " << seg.t0 << "–" << seg.t_end << " straddles " << b;
    }
    const double mid = 0.5 * (seg.t0 + seg.t_end);
    const DiscreteState<double>& mode = r.modes[seg.mode];
    EXPECT_EQ(mode.disturbance(0), (mid >= 0.6 && mid < 0.8) ? 10.0 : 0.0) << "t = " << mid;
    EXPECT_EQ(mode.disturbance(1), mid >= 0.9 ? -3.0 : 0.0) << "t = " << mid;
  }
  EXPECT_EQ(r.solution.t_end(), 1.0);
  // The disturbance acts: the error leaves zero after 0.6 s.
  const Vec4<double> before = r.solution.Evaluate(0.599), after = r.solution.Evaluate(0.7);
  EXPECT_LT(std::abs(before(0) - 1.0), 1e-12);
  EXPECT_GT(std::abs(after(0) - 1.0), 1e-7);
}

// ---------------------------------------------------------------------------
// β re-trigger

TEST(SimulatorTest, BetaRetriggerRestartsBlendAtCrossing) {
  // With the paper's stiff gains a 10 N·m step on joint 2 moves q by ~1e-5 rad, so
  // β = 1e-5 rad: the loop settles to |e| ~ 1e-14 ≪ β first, then the disturbance
  // (0.6–0.8 s) pushes max|e| through β.
  const double beta = 1e-5;
  ControllerParams<double> c;
  c.beta = beta;
  ScenarioOptions scenario;
  Disturbance d;
  d.joint = 1;
  d.start = 0.6;
  d.end = 0.8;
  d.torque = 10.0;
  scenario.disturbances.push_back(d);
  SimulationOptions options;
  options.duration = 1.0;
  const SimulationResult<double> r = Simulate<double>(ModelType::kPaper, c, scenario, options);
  ASSERT_EQ(r.status, SolverStatus::kOk) << r.message;
  ClosedLoop<double> loop(ModelType::kPaper, c, scenario);

  ASSERT_EQ(r.blend_starts.size(), 2u);
  EXPECT_EQ(r.blend_starts[0], c.t1);
  const double t_cross = r.blend_starts[1];
  EXPECT_GT(t_cross, 0.6);
  EXPECT_LT(t_cross, 0.8);
  // max|e| − β vanishes there up to the resolution of q − qd near q ≈ 1 (ulp 2.2e-16).
  EXPECT_NEAR(loop.BetaEvent(t_cross, r.solution.Evaluate(t_cross)), 0.0, 1e-15);
  // Settled below β before the disturbance, above β just after the crossing.
  EXPECT_LT(loop.BetaEvent(0.599, r.solution.Evaluate(0.599)), -0.99 * beta);
  // The blend clock restarted: segments after the crossing carry t1 = t_cross.
  for (const auto& seg : r.solution.segments) {
    EXPECT_EQ(r.modes[seg.mode].t1, seg.t0 >= t_cross ? t_cross : c.t1) << "segment at " << seg.t0;
  }

  // The crossing time is the root of max|e| − β on the run without β, which is the
  // same trajectory up to the crossing: bisect on its dense output.
  ControllerParams<double> no_beta = c;
  no_beta.beta.reset();
  const SimulationResult<double> plain = Simulate<double>(ModelType::kPaper, no_beta, scenario, options);
  ASSERT_EQ(plain.blend_starts.size(), 1u);
  double lo = 0.6, hi = 0.8;
  ASSERT_LT(loop.BetaEvent(lo, plain.solution.Evaluate(lo)), 0.0);
  ASSERT_GT(loop.BetaEvent(hi, plain.solution.Evaluate(hi)), 0.0);
  for (int i = 0; i < 200 && hi - lo > 1e-15; ++i) {
    const double mid = 0.5 * (lo + hi);
    (loop.BetaEvent(mid, plain.solution.Evaluate(mid)) > 0.0 ? hi : lo) = mid;
  }
  // Same steps up to the crossing, so the same dense polynomial: the roots agree to the
  // width of one step of the error, quantised at 2.2e-16 rad, at de/dt ~ 7e-3 rad/s
  // (≈ 3e-14 s).
  EXPECT_NEAR(t_cross, hi, 1e-12);
}

// Across a β re-trigger the state at a later time depends on the gains also
// through the re-trigger time t_e(p) (simulator.h: the blend restarts at t_e,
// the sensitivities jump there). The step settles to max|e| ~ 3e-4 by 0.5 s; a
// 0.5 N·m pulse on joint 1 (0.6–0.7 s) lifts it to ~0.04 and back through β, set
// halfway between its level before the pulse and its peak (on the run without β).
TEST(SimulatorTest, JetDerivativesAcrossABetaRetrigger) {
  ControllerParams<double> c = ModerateHybridForHold();
  ScenarioOptions scenario;
  scenario.disturbances.push_back(Disturbance{0, 0.6, 0.7, 0.5});
  const SimulationOptions options = TightOptions(1.0);
  const SimulationResult<double> plain = Simulate<double>(ModelType::kPaper, c, scenario, options);
  ASSERT_EQ(plain.status, SolverStatus::kOk);
  ControllerParams<double> zero_beta = c;
  zero_beta.beta = 0.0;  // BetaEvent is then max|e|
  const ClosedLoop<double> loop(ModelType::kPaper, zero_beta, scenario);
  const auto max_error = [&](double t) { return loop.BetaEvent(t, plain.solution.Evaluate(t)); };
  double before = 0.0, peak = 0.0;
  for (double t = 0.5; t < 0.6; t += 1e-3) before = std::max(before, max_error(t));
  for (double t = 0.6; t < 0.8; t += 1e-3) peak = std::max(peak, max_error(t));
  ASSERT_GT(peak, 2.0 * before) << "the pulse must lift max|e| well above its level before";
  c.beta = 0.5 * (before + peak);
  const SimulationResult<double> r = Simulate<double>(ModelType::kPaper, c, scenario, options);
  ASSERT_EQ(r.status, SolverStatus::kOk);
  ASSERT_EQ(r.blend_starts.size(), 2u);
  EXPECT_GT(r.blend_starts[1], 0.6);
  EXPECT_LT(r.blend_starts[1], 0.8);
  EXPECT_GE(ExpectJetDerivativesOfAllParameters(c, scenario, options, 0.9), 10);
}

// ---------------------------------------------------------------------------
// Divergence

TEST(SimulatorTest, UnstableLoopEndsDivergedWithFiniteData) {
  // Backstepping with k1 = −20 on both joints, exact model: e2 = e2(0) e^{−50t} and
  // e1' = 20 e1 + e2, so e1 ≈ −(5/7) e^{20t} from the step at rest and |dq| ≈ (100/7) e^{20t}
  // passes the 1e10 divergence bound at t* = ln(7e8)/20 ≈ 1.0183 s.
  ControllerParams<double> c;
  c.type = ControllerType::kBackstepping;
  c.backstepping.k1 << -20.0, -20.0;
  c.backstepping.k2 << 50.0, 50.0;
  ScenarioOptions scenario;
  SimulationOptions options;
  options.duration = 2.0;
  const SimulationResult<double> r = Simulate<double>(ModelType::kPaper, c, scenario, options);
  EXPECT_EQ(r.status, SolverStatus::kBoundExceeded) << r.message;
  EXPECT_FALSE(r.message.empty());
  const double t_star = std::log(7e8) / 20.0;
  // The run stops at the start of the step that crosses the bound: before t*, and
  // within a few steps (~5 ms here) of it.
  EXPECT_LE(r.t_stop, t_star + 1e-9);
  EXPECT_GT(r.t_stop, t_star - 0.05);
  ASSERT_FALSE(r.solution.segments.empty());
  for (const auto& seg : r.solution.segments) {
    EXPECT_TRUE(seg.coeff.allFinite());
    EXPECT_LE(seg.coeff.col(0).cwiseAbs().maxCoeff(), options.integrator.divergence_bound);
  }
  EXPECT_LE(r.solution.t_end(), r.t_stop + 1e-12);

  // Not PD desired inertia (a1 < 0): the PCH loop is unstable within microseconds.
  ControllerParams<double> bad_pch;
  bad_pch.type = ControllerType::kPch;
  bad_pch.pch.a << -0.05, 1e-4, 1e-4;
  ASSERT_FALSE(IsMdPositiveDefinite(bad_pch.pch));
  const SimulationResult<double> r2 = Simulate<double>(ModelType::kPaper, bad_pch, scenario, options);
  EXPECT_EQ(r2.status, SolverStatus::kBoundExceeded) << r2.message;
  EXPECT_LT(r2.t_stop, options.duration);
  for (const auto& seg : r2.solution.segments) EXPECT_TRUE(seg.coeff.allFinite());
}

}  // namespace simulator_test
}  // namespace scaratune
