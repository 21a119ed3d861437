// Tests of the control laws against independent forms of the same law:
//  - PCH: the matrix law of controllers.h vs paper Eq. (10) with its eight
//    printed scalar gain formulas (Sec. III.A), evaluated in long double;
//  - Md positive definiteness vs eigenvalues and Cholesky;
//  - backstepping, paper Eq. (21): with an exact model the closed loop is the
//    linear error system de1 = −K1 e1 + e2, de2 = −K2 e2, whose closed-form
//    solution the simulated e1(t) must follow;
//  - hybrid, paper Eqs. (25)–(26): weight and blend.
#include <cmath>
#include <random>

#include <Eigen/Dense>
#include <ceres/jet.h>
#include <gtest/gtest.h>

#include "scaratune/model/controllers.h"
#include "scaratune/simulation/simulator.h"

namespace scaratune {
namespace controllers_test {

using LD = long double;

struct Sampler {
  std::mt19937 rng{2024};
  double Uniform(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng); }
  double LogUniform(double lo, double hi) { return std::exp(Uniform(std::log(lo), std::log(hi))); }
};

// Paper Eq. (10) with the printed k_p11..k_v22, in long double, for either model
// (M and the last term as docs/explanation/model-and-laws.md reads them).
Eigen::Vector2d Eq10(ModelType type, const PchGains<double>& g, const ControllerInput<double>& in) {
  const LD q2 = in.q(1);
  const LD M11 = 0.006012L * std::cos(q2) - 0.00507L * std::sin(q2) + 0.065L;
  const LD M12 = 0.003006L * std::cos(q2) - 0.002535L * std::sin(q2) + 0.02934L;
  const LD M22 = 0.02934L;
  const LD detM = M11 * M22 - M12 * M12;
  const LD a1 = g.a(0), a2 = g.a(1), a3 = g.a(2);
  const LD detMd = a1 * a3 - a2 * a2;
  const LD KP1 = g.KP(0), KP2 = g.KP(1), KD1 = g.KD(0), KD2 = g.KD(1);
  const LD kp11 = KP1 / detM * (a2 * M12 - a1 * M22);
  const LD kp12 = KP2 / detM * (a1 * M12 - a2 * M11);
  const LD kv11 = KD1 / detMd * (a2 * M12 - a3 * M11);
  const LD kv12 = KD1 / detMd * (a2 * M22 - a3 * M12);
  const LD kp21 = KP1 / detM * (a3 * M12 - a2 * M22);
  const LD kp22 = KP2 / detM * (a2 * M12 - a3 * M11);
  const LD kv21 = KD2 / detMd * (a2 * M11 - a1 * M12);
  const LD kv22 = KD2 / detMd * (a2 * M12 - a1 * M22);
  const LD e1 = (LD)in.q(0) - in.ref.qd(0), e2 = (LD)in.q(1) - in.ref.qd(1);
  const LD de1 = (LD)in.dq(0) - in.ref.dqd(0), de2 = (LD)in.dq(1) - in.ref.dqd(1);
  const LD dq1 = in.dq(0), dq2 = in.dq(1);
  // docs/explanation/model-and-laws.md: C12 in Eq. (10) read as the coefficient −0.0008934 sin q2 (paper model);
  // the consistent model's exact dH/dq2 coefficient is h.
  const LD c12 = type == ModelType::kPaper ? -0.0008934L * std::sin(q2)
                                           : 0.003006L * std::sin(q2) + 0.002535L * std::cos(q2);
  Eigen::Vector2d tau;
  tau(0) = static_cast<double>(kp11 * e1 + kp12 * e2 + kv11 * de1 + kv12 * de2);
  tau(1) = static_cast<double>(kp21 * e1 + kp22 * e2 + kv21 * de1 + kv22 * de2 + c12 * (dq1 * dq1 + dq1 * dq2));
  return tau;
}

// Size of the largest term of Eq. (10) in each row: the scale for rounding errors.
Eigen::Vector2d Eq10TermScale(const PchGains<double>& g, const ControllerInput<double>& in) {
  const ModelTerms<double> t = EvaluateModel<double>(ModelType::kPaper, in.q, in.dq);
  const Eigen::Matrix2d Md = g.Md();
  const Eigen::Vector2d e = (in.q - in.ref.qd).cwiseAbs(), de = (in.dq - in.ref.dqd).cwiseAbs();
  const Eigen::Matrix2d P = (Md.cwiseAbs() * t.M.inverse().cwiseAbs()) * g.KP.asDiagonal();
  const Eigen::Matrix2d D = g.KD.asDiagonal() * (Md.inverse().cwiseAbs() * t.M.cwiseAbs());
  return P * e + D * de + Eigen::Vector2d(0.0, 0.01 * (in.dq(0) * in.dq(0) + std::abs(in.dq(0) * in.dq(1))));
}

ControllerInput<double> RandomInput(Sampler& s) {
  ControllerInput<double> in;
  in.q << s.Uniform(-3, 3), s.Uniform(-3, 3);
  in.dq << s.Uniform(-10, 10), s.Uniform(-10, 10);
  in.ref.qd << s.Uniform(-3, 3), s.Uniform(-3, 3);
  in.ref.dqd << s.Uniform(-5, 5), s.Uniform(-5, 5);
  in.ref.ddqd << s.Uniform(-20, 20), s.Uniform(-20, 20);
  return in;
}

PchGains<double> RandomPchGains(Sampler& s) {
  PchGains<double> g;
  g.KP << s.LogUniform(1, 1e6), s.LogUniform(1, 1e6);
  g.KD << s.LogUniform(1e-2, 1e5), s.LogUniform(1e-2, 1e5);
  const double a1 = s.LogUniform(1e-4, 1.0), a3 = s.LogUniform(1e-4, 1.0);
  // |a2| ≤ 0.9 √(a1 a3): det Md ≥ 0.19 a1 a3, so Md⁻¹ is well conditioned.
  g.a << a1, 0.9 * s.Uniform(-1, 1) * std::sqrt(a1 * a3), a3;
  return g;
}

TEST(ControllersTest, PchMatrixLawEqualsEq10ScalarFormulas) {
  Sampler s;
  for (ModelType type : {ModelType::kPaper, ModelType::kConsistent}) {
    for (int i = 0; i < 2000; ++i) {
      const PchGains<double> g = i == 0 ? PchGains<double>() : RandomPchGains(s);  // i = 0: paper gains
      const ControllerInput<double> in = RandomInput(s);
      const Eigen::Vector2d tau = PchTorque(type, g, in);
      const Eigen::Vector2d expected = Eq10(type, g, in);
      const Eigen::Vector2d scale = Eq10TermScale(g, in);
      for (int j = 0; j < 2; ++j) {
        // Double rounding relative to the largest term of the row, amplified at most by
        // cond(M) ≈ 100 and cond(Md) ≤ ~20 (|a2| ≤ 0.9 √(a1a3)): 1e-12 leaves headroom,
        // while a wrong sign or index in any of the eight gains is an O(1) relative error.
        EXPECT_NEAR(tau(j), expected(j), 1e-12 * scale(j))
            << "model " << ToString(type) << " sample " << i << " joint " << j;
      }
    }
  }
}

TEST(ControllersTest, MdPositiveDefiniteMatchesEigenvaluesAndCholesky) {
  Sampler s;
  int positive = 0, negative = 0;
  for (int i = 0; i < 20000; ++i) {
    PchGains<double> g;
    g.a << s.Uniform(-1, 1), s.Uniform(-1, 1), s.Uniform(-1, 1);
    const Eigen::Matrix2d Md = g.Md();
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(Md);
    const double lmin = eig.eigenvalues().minCoeff(), lmax = eig.eigenvalues().cwiseAbs().maxCoeff();
    // Skip matrices within rounding of singular, where the two tests may honestly differ.
    if (std::abs(lmin) < 1e-12 * lmax) continue;
    const bool by_eigen = lmin > 0.0;
    EXPECT_EQ(IsMdPositiveDefinite(g), by_eigen) << "a = " << g.a.transpose();
    EXPECT_EQ(Eigen::LLT<Eigen::Matrix2d>(Md).info() == Eigen::Success, by_eigen);
    (by_eigen ? positive : negative)++;
  }
  // Both outcomes well represented (about a quarter of such matrices are PD).
  EXPECT_GT(positive, 2000);
  EXPECT_GT(negative, 2000);

  // Named cases of Sylvester's criterion.
  PchGains<double> g;
  EXPECT_TRUE(IsMdPositiveDefinite(g));  // paper: a1 = 0.05, a2 = a3 = 1e-4
  g.a << -0.05, 1e-4, -1e-4;  // det > 0 but negative definite
  EXPECT_FALSE(IsMdPositiveDefinite(g));
  g.a << 0.05, 0.01, 1e-4;  // a2² > a1 a3: indefinite
  EXPECT_FALSE(IsMdPositiveDefinite(g));
  g.a << 0.0, 0.0, 1.0;  // singular
  EXPECT_FALSE(IsMdPositiveDefinite(g));
  g.a << 1.0, 1.0, 1.0;  // singular
  EXPECT_FALSE(IsMdPositiveDefinite(g));

  // The Jet instantiation decides on values.
  using J = ceres::Jet<double, 3>;
  PchGains<J> gj;
  gj.a << J(0.05, 0), J(1e-4, 1), J(1e-4, 2);
  EXPECT_TRUE(IsMdPositiveDefinite(gj));
  gj.a(1) = J(0.01, 1);
  EXPECT_FALSE(IsMdPositiveDefinite(gj));
}

// ---------------------------------------------------------------------------
// Backstepping with an exact model: e2' = −K2 e2, e1' = −K1 e1 + e2.

struct ExactLoopCase {
  ModelType model;
  ReferenceOptions reference;
  std::array<double, 4> x0;
};

// Closed-form e1(t) per joint.
double ClosedFormE1(double e10, double e20, double k1, double k2, double t) {
  return e10 * std::exp(-k1 * t) + e20 * (std::exp(-k1 * t) - std::exp(-k2 * t)) / (k2 - k1);
}

void CheckExactBacksteppingLoop(const ExactLoopCase& c) {
  ControllerParams<double> controller;
  controller.type = ControllerType::kBackstepping;
  controller.backstepping.k1 << 20.0, 30.0;
  controller.backstepping.k2 << 50.0, 80.0;
  ScenarioOptions scenario;
  scenario.reference = c.reference;
  scenario.initial_state = c.x0;
  scenario.plant.model = c.model;  // plant = controller model, scale 1, no friction
  SimulationOptions options;
  options.duration = 1.0;
  options.integrator.rtol = 1e-10;
  options.integrator.atol = 1e-12;
  const SimulationResult<double> result = Simulate<double>(c.model, controller, scenario, options);
  ASSERT_EQ(result.status, SolverStatus::kOk) << result.message;

  const ReferenceSample r0 = EvaluateReference(c.reference, 0.0);
  Eigen::Vector2d e10, e20;
  for (int j = 0; j < 2; ++j) {
    e10(j) = c.x0[j] - r0.qd(j);
    const double x2d = -controller.backstepping.k1(j) * e10(j) + r0.dqd(j);
    e20(j) = c.x0[2 + j] - x2d;
  }
  double worst = 0.0, largest = 0.0;
  for (int i = 0; i <= 1000; ++i) {
    const double t = options.duration * i / 1000.0;
    const Vec4<double> x = result.solution.Evaluate(t);
    const ReferenceSample r = EvaluateReference(c.reference, t);
    for (int j = 0; j < 2; ++j) {
      const double expected =
          ClosedFormE1(e10(j), e20(j), controller.backstepping.k1(j), controller.backstepping.k2(j), t);
      const double got = x(j) - r.qd(j);
      worst = std::max(worst, std::abs(got - expected));
      largest = std::max(largest, std::abs(expected));
    }
  }
  // rtol 1e-10 over ~10³ steps on an O(1) state, dense output included: 1e-9 allows
  // 10 × rtol of accumulated error (observed ~2e-11). Any unmodelled or mis-cancelled
  // term (wrong C, missing ddqd in dx2d, Eq. (23) for a moving reference) shows up at ≥ 1e-3.
  EXPECT_LT(worst, 1e-9) << "largest |e1| " << largest;
  EXPECT_GT(largest, 0.1);  // the comparison is not of two near-zero signals
}

TEST(ControllersTest, BacksteppingExactModelStepFollowsLinearErrorDynamics) {
  ReferenceOptions step;  // qd = (1, 1)
  CheckExactBacksteppingLoop({ModelType::kPaper, step, {0.0, 0.0, 0.0, 0.0}});
  CheckExactBacksteppingLoop({ModelType::kConsistent, step, {0.2, -0.5, 1.0, -2.0}});
}

TEST(ControllersTest, BacksteppingExactModelCosineFollowsLinearErrorDynamics) {
  ReferenceOptions cosine;
  cosine.type = ReferenceType::kCosine;  // offset (1, 0.5), amplitude (1, 0.5), ω = π
  CheckExactBacksteppingLoop({ModelType::kPaper, cosine, {0.3, -0.2, 0.5, -1.0}});
  CheckExactBacksteppingLoop({ModelType::kConsistent, cosine, {0.3, -0.2, 0.5, -1.0}});
}

// ---------------------------------------------------------------------------
// Hybrid law.

TEST(ControllersTest, BacksteppingWeightIsOneThenExponential) {
  const double t1 = 0.0001, TC = 0.3;
  EXPECT_EQ(BacksteppingWeight(TC, 0.0, t1), 1.0);
  EXPECT_EQ(BacksteppingWeight(TC, 0.5 * t1, t1), 1.0);
  EXPECT_EQ(BacksteppingWeight(TC, t1, t1), 1.0);  // continuous at t1
  for (double dt : {1e-3, 0.1, 0.3, 0.9, 2.0}) {
    // exp of the same argument; 1 ulp.
    EXPECT_NEAR(BacksteppingWeight(TC, t1 + dt, t1), std::exp(-dt / TC), 1e-16);
  }
  EXPECT_NEAR(BacksteppingWeight(TC, t1 + TC, t1), std::exp(-1.0), 1e-16);  // one time constant
  // ∂c_BS/∂T_C = (t − t1)/T_C² · c_BS, by Jet.
  using J = ceres::Jet<double, 1>;
  const J w = BacksteppingWeight(J(TC, 0), t1 + 0.2, t1);
  EXPECT_NEAR(w.v(0), 0.2 / (TC * TC) * std::exp(-0.2 / TC), 1e-15);  // rounding
  EXPECT_EQ(BacksteppingWeight(J(TC, 0), 0.5 * t1, t1).v(0), 0.0);
}

TEST(ControllersTest, ControllerTorqueDispatchesAndBlends) {
  Sampler s;
  for (int i = 0; i < 500; ++i) {
    const ModelType model = i % 2 ? ModelType::kPaper : ModelType::kConsistent;
    ControllerParams<double> c;
    c.pch = RandomPchGains(s);
    c.backstepping.k1 << s.LogUniform(1, 1e3), s.LogUniform(1, 1e3);
    c.backstepping.k2 << s.LogUniform(1, 1e5), s.LogUniform(1, 1e5);
    c.T_C = s.LogUniform(0.01, 1.0);
    c.t1 = s.Uniform(0.0, 0.5);
    const ControllerInput<double> in = RandomInput(s);
    const Eigen::Vector2d bs = BacksteppingTorque(model, c.backstepping, in);
    const Eigen::Vector2d pch = PchTorque(model, c.pch, in);
    const double t = s.Uniform(0.0, 2.0);

    c.type = ControllerType::kBackstepping;
    EXPECT_EQ(ControllerTorque(model, c, t, c.t1, in), bs);
    c.type = ControllerType::kPch;
    EXPECT_EQ(ControllerTorque(model, c, t, c.t1, in), pch);
    c.type = ControllerType::kHybrid;
    const Eigen::Vector2d hybrid = ControllerTorque(model, c, t, c.t1, in);
    const double w = t < c.t1 ? 1.0 : std::exp(-(t - c.t1) / c.T_C);  // paper Eq. (25)
    const Eigen::Vector2d expected = w * bs + (1.0 - w) * pch;       // paper Eq. (26)
    const double scale = bs.cwiseAbs().maxCoeff() + pch.cwiseAbs().maxCoeff();
    // Rounding of a two-term blend relative to the larger torque.
    EXPECT_LT((hybrid - expected).cwiseAbs().maxCoeff(), 1e-14 * scale);
    // The blend start in force is the argument, not c.t1 (β re-trigger).
    const double t1_late = t + 0.1;
    EXPECT_EQ(ControllerTorque(model, c, t, t1_late, in), bs);
  }
}

}  // namespace controllers_test
}  // namespace scaratune
