// Tests of the SCARA plant model, paper Eq. (1), against facts known
// independently of the code: the Lagrangian structure of the `consistent`
// model (skew-symmetry, Christoffel form, energy balance), the closed form of
// det M, dH/dq from H = ½ pᵀ M⁻¹ p, and the plant equation itself.
#include <cmath>
#include <random>

#include <Eigen/Dense>
#include <ceres/jet.h>
#include <gtest/gtest.h>

#include "scaratune/model/model.h"

namespace scaratune {
namespace model_test {

using Jet4 = ceres::Jet<double, 4>;

// Random states over several turns of q2 and velocities up to 20 rad/s
// (well beyond what the experiments reach).
struct StateSampler {
  std::mt19937 rng{12345};
  std::uniform_real_distribution<double> angle{-2.0 * M_PI, 2.0 * M_PI};
  std::uniform_real_distribution<double> speed{-20.0, 20.0};
  Eigen::Vector2d Q() { return Eigen::Vector2d(angle(rng), angle(rng)); }
  Eigen::Vector2d DQ() { return Eigen::Vector2d(speed(rng), speed(rng)); }
};

// M(q) written out from docs/explanation/model-and-laws.md ("Plant, Eq. (1)"), independently of model.h.
Eigen::Matrix2d PrintedInertia(double q2) {
  Eigen::Matrix2d m;
  m(0, 0) = 0.006012 * std::cos(q2) - 0.00507 * std::sin(q2) + 0.065;
  m(0, 1) = 0.003006 * std::cos(q2) - 0.002535 * std::sin(q2) + 0.02934;
  m(1, 0) = m(0, 1);
  m(1, 1) = 0.02934;
  return m;
}

// h of docs/explanation/model-and-laws.md: dM11/dq2 = −2h, dM12/dq2 = −h.
double H(double q2) { return 0.003006 * std::sin(q2) + 0.002535 * std::cos(q2); }

TEST(ModelTest, InertiaMatchesPrintedCoefficientsForBothModels) {
  StateSampler s;
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector2d q = s.Q(), dq = s.DQ();
    const Eigen::Matrix2d expected = PrintedInertia(q(1));
    for (ModelType type : {ModelType::kPaper, ModelType::kConsistent}) {
      const ModelTerms<double> terms = EvaluateModel<double>(type, q, dq);
      // Same few flops in a different order: a few ulps of entries of size ~0.1.
      EXPECT_LT((terms.M - expected).cwiseAbs().maxCoeff(), 1e-16);
    }
  }
}

// Every entry of C of both models pinned to the printed coefficients
// at many states (the exact-model closed-loop tests use one C in plant and
// controller, so an error in C12 or C21 would cancel there).
TEST(ModelTest, CoriolisMatchesPrintedCoefficientsForBothModels) {
  StateSampler s;
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector2d q = s.Q(), dq = s.DQ();
    const double s2 = std::sin(q(1));
    Eigen::Matrix2d paper;
    paper << -0.01788 * s2 * dq(1), -0.0008934 * s2 * dq(1), 0.0008934 * s2 * dq(0), 0.0;
    const double h = H(q(1));
    Eigen::Matrix2d consistent;
    consistent << -h * dq(1), -h * (dq(0) + dq(1)), h * dq(0), 0.0;
    const ModelTerms<double> tp = EvaluateModel<double>(ModelType::kPaper, q, dq);
    const ModelTerms<double> tc = EvaluateModel<double>(ModelType::kConsistent, q, dq);
    for (int r = 0; r < 2; ++r) {
      for (int c = 0; c < 2; ++c) {
        SCOPED_TRACE(testing::Message() << "C" << r + 1 << c + 1 << " at q2 = " << q(1) << ", dq = " << dq.transpose());
        // A product of three numbers in another order: a few ulps of entries up to ~0.4.
        EXPECT_NEAR(tp.C(r, c), paper(r, c), 1e-16 * (1.0 + std::abs(paper(r, c))));
        EXPECT_NEAR(tc.C(r, c), consistent(r, c), 1e-16 * (1.0 + std::abs(consistent(r, c))));
      }
    }
    // dH/dq of the consistent model: h (dq1² + dq1 dq2) in the second row (docs/explanation/model-and-laws.md).
    EXPECT_EQ(tc.dHdq(0), 0.0);
    const double dh2 = h * (dq(0) * dq(0) + dq(0) * dq(1));
    EXPECT_NEAR(tc.dHdq(1), dh2, 1e-15 * (1.0 + std::abs(dh2)));
  }
}

TEST(ModelTest, ConsistentModelHasSkewSymmetricMdotMinus2C) {
  StateSampler s;
  for (int i = 0; i < 1000; ++i) {
    const Eigen::Vector2d q = s.Q(), dq = s.DQ();
    const ModelTerms<double> terms = EvaluateModel<double>(ModelType::kConsistent, q, dq);
    const Eigen::Matrix2d N = InertiaRate<double>(q, dq) - 2.0 * terms.C;
    // Entries of N are ~h·|dq| ≤ 0.004·40; their symmetric part must vanish up
    // to rounding of those products (eps · 0.16 ≈ 4e-17).
    EXPECT_LT((N + N.transpose()).cwiseAbs().maxCoeff(), 1e-15) << "q = " << q.transpose()
                                                                 << ", dq = " << dq.transpose();
  }
}

TEST(ModelTest, InertiaRateIsTimeDerivativeOfInertia) {
  // dM/dt along dq = d/ds M(q + s dq) at s = 0, by forward-mode AD of M.
  StateSampler s;
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector2d q = s.Q(), dq = s.DQ();
    Vec2<Jet4> qj;
    for (int k = 0; k < 2; ++k) {
      qj(k) = Jet4(q(k));
      qj(k).v(0) = dq(k);  // direction of motion
    }
    const ModelTerms<Jet4> terms = EvaluateModel<Jet4>(ModelType::kConsistent, qj, Vec2<Jet4>::Zero());
    const Eigen::Matrix2d rate = InertiaRate<double>(q, dq);
    for (int r = 0; r < 2; ++r) {
      for (int c = 0; c < 2; ++c) {
        // Entries ~0.008·20; rounding of a handful of products.
        EXPECT_NEAR(rate(r, c), terms.M(r, c).v(0), 1e-15);
      }
    }
  }
}

// Coriolis/centripetal torque of a Lagrangian system with kinetic energy
// ½ dqᵀ M(q) dq:  c(q, dq) = Ṁ dq − ½ ∂/∂q (dqᵀ M dq), with Ṁ and ∂M/∂q by AD.
Eigen::Vector2d LagrangianCoriolis(const Eigen::Vector2d& q, const Eigen::Vector2d& dq) {
  Vec2<Jet4> qj;
  for (int k = 0; k < 2; ++k) {
    qj(k) = Jet4(q(k));
    qj(k).v(0) = dq(k);  // d/dt along dq
    qj(k).v(1 + k) = 1.0;  // ∂/∂q_k
  }
  const Mat2<Jet4> M = EvaluateModel<Jet4>(ModelType::kConsistent, qj, Vec2<Jet4>::Zero()).M;
  Eigen::Matrix2d Mdot, dM[2];
  for (int r = 0; r < 2; ++r) {
    for (int c = 0; c < 2; ++c) {
      Mdot(r, c) = M(r, c).v(0);
      dM[0](r, c) = M(r, c).v(1);
      dM[1](r, c) = M(r, c).v(2);
    }
  }
  Eigen::Vector2d c = Mdot * dq;
  for (int k = 0; k < 2; ++k) c(k) -= 0.5 * dq.dot(dM[k] * dq);
  return c;
}

TEST(ModelTest, ConsistentCoriolisIsChristoffelFormPaperIsNot) {
  StateSampler s;
  double worst_paper = 0.0;
  for (int i = 0; i < 500; ++i) {
    const Eigen::Vector2d q = s.Q(), dq = s.DQ();
    const Eigen::Vector2d expected = LagrangianCoriolis(q, dq);
    const Eigen::Vector2d consistent = EvaluateModel<double>(ModelType::kConsistent, q, dq).C * dq;
    const Eigen::Vector2d paper = EvaluateModel<double>(ModelType::kPaper, q, dq).C * dq;
    // Torques ~h·|dq|² ≤ 0.004·800; rounding of those products (≈ 1e-15).
    EXPECT_LT((consistent - expected).cwiseAbs().maxCoeff(), 1e-13);
    worst_paper = std::max(worst_paper, (paper - expected).cwiseAbs().maxCoeff());
  }
  // The printed C misses the Lagrangian torque by O(0.01·|dq|²): far above rounding.
  EXPECT_GT(worst_paper, 1.0);
}

TEST(ModelTest, PaperModelViolatesSkewSymmetry) {
  // At q2 = 1, dq = (1, 1): N11 = dM11/dt − 2 C11 = −2h(1) + 2·0.01788 sin(1) ≈ 0.0223,
  // a non-zero diagonal entry, which no skew-symmetric matrix has.
  const Eigen::Vector2d q(0.0, 1.0), dq(1.0, 1.0);
  const ModelTerms<double> terms = EvaluateModel<double>(ModelType::kPaper, q, dq);
  const Eigen::Matrix2d N = InertiaRate<double>(q, dq) - 2.0 * terms.C;
  const double expected_n11 = -2.0 * H(1.0) + 2.0 * 0.01788 * std::sin(1.0);
  EXPECT_NEAR(N(0, 0), expected_n11, 1e-15);  // rounding of a few products of size 0.03
  const Eigen::Matrix2d sym = N + N.transpose();
  // 0.04 is ~20 % below 2·N11 ≈ 0.0446 and ~1e14 times the rounding level.
  EXPECT_GT(sym.cwiseAbs().maxCoeff(), 0.04);
  // And the energy balance d/dt(½ dqᵀ M dq) = dqᵀ tau fails with it (see below).
}

TEST(ModelTest, DeterminantOfInertiaStaysAboveBound) {
  // With a(q2) = 0.006012 cos q2 − 0.00507 sin q2: M11 = 0.065 + a, M12 = 0.02934 + a/2,
  // so det M = 0.02934·(0.065 − 0.02934) − a²/4, minimum 0.0010463 − 1.5465e-5 ≈ 1.0308e-3.
  double min_det = 1.0;
  const int n = 200000;
  for (int i = 0; i <= n; ++i) {
    const double q2 = -M_PI + 2.0 * M_PI * i / n;
    const Eigen::Matrix2d M = EvaluateModel<double>(ModelType::kPaper, Eigen::Vector2d(0.3, q2),
                                                    Eigen::Vector2d::Zero()).M;
    const double det = M(0, 0) * M(1, 1) - M(0, 1) * M(1, 0);
    const double a = 0.006012 * std::cos(q2) - 0.00507 * std::sin(q2);
    // Cancellation in det from entries ~0.07: a few times eps·0.07² ≈ 1e-18.
    EXPECT_NEAR(det, 0.02934 * (0.065 - 0.02934) - 0.25 * a * a, 1e-17);
    min_det = std::min(min_det, det);
  }
  EXPECT_GT(min_det, 1.03e-3);
  const double analytic_min =
      0.02934 * (0.065 - 0.02934) - 0.25 * (0.006012 * 0.006012 + 0.00507 * 0.00507);
  // Grid spacing 3e-5 rad: the quadratic minimum is missed by O(R²·Δ²) ≪ 1e-12.
  EXPECT_NEAR(min_det, analytic_min, 1e-12);
}

TEST(ModelTest, DHdqOfConsistentModelIsGradientOfHamiltonian) {
  // H(q, p) = ½ pᵀ M(q)⁻¹ p; at fixed p = M dq, ∂H/∂q = −½ dqᵀ (∂M/∂q) dq, which for this
  // M is h (dq1² + dq1 dq2) in row 2 and zero in row 1 (M depends on q2 only).
  StateSampler s;
  for (int i = 0; i < 500; ++i) {
    const Eigen::Vector2d q = s.Q(), dq = s.DQ();
    const ModelTerms<double> terms = EvaluateModel<double>(ModelType::kConsistent, q, dq);
    const double expected2 = H(q(1)) * (dq(0) * dq(0) + dq(0) * dq(1));
    EXPECT_EQ(terms.dHdq(0), 0.0);
    // Magnitude ≤ 0.004·800; rounding of a few products.
    EXPECT_NEAR(terms.dHdq(1), expected2, 1e-14 * (1.0 + std::abs(expected2)));

    // The same from H by AD, at fixed momentum.
    const Eigen::Vector2d p = terms.M * dq;
    Vec2<Jet4> qj;
    for (int k = 0; k < 2; ++k) {
      qj(k) = Jet4(q(k));
      qj(k).v(k) = 1.0;
    }
    const Mat2<Jet4> Mj = EvaluateModel<Jet4>(ModelType::kConsistent, qj, Vec2<Jet4>::Zero()).M;
    const Vec2<Jet4> pj = p.cast<Jet4>();
    const Jet4 hamiltonian = 0.5 * pj.dot(Inverse2<Jet4>(Mj) * pj);
    // M⁻¹ has entries ~70 and p ~1: the gradient is formed from terms ~|dq|² with
    // cancellation; 1e-11 relative to 1 + |∂H/∂q| leaves ~1e4 ulps headroom.
    EXPECT_NEAR(hamiltonian.v(0), terms.dHdq(0), 1e-11 * (1.0 + std::abs(expected2)));
    EXPECT_NEAR(hamiltonian.v(1), terms.dHdq(1), 1e-11 * (1.0 + std::abs(expected2)));
  }
}

TEST(ModelTest, DHdqOfPaperModelIsPrintedC12Coefficient) {
  // docs/explanation/model-and-laws.md: the second row of Eq. (10)'s last term is −0.0008934 sin q2 (dq1² + dq1 dq2).
  StateSampler s;
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector2d q = s.Q(), dq = s.DQ();
    const ModelTerms<double> terms = EvaluateModel<double>(ModelType::kPaper, q, dq);
    const double expected2 = -0.0008934 * std::sin(q(1)) * (dq(0) * dq(0) + dq(0) * dq(1));
    EXPECT_EQ(terms.dHdq(0), 0.0);
    EXPECT_NEAR(terms.dHdq(1), expected2, 1e-15 * (1.0 + std::abs(expected2)));  // rounding
  }
}

TEST(ModelTest, JetAndDoubleEvaluationsAgree) {
  StateSampler s;
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector2d q = s.Q(), dq = s.DQ();
    Vec2<Jet4> qj, dqj;
    for (int k = 0; k < 2; ++k) {
      qj(k) = Jet4(q(k), k);
      dqj(k) = Jet4(dq(k), 2 + k);
    }
    for (ModelType type : {ModelType::kPaper, ModelType::kConsistent}) {
      const ModelTerms<double> d = EvaluateModel<double>(type, q, dq);
      const ModelTerms<Jet4> j = EvaluateModel<Jet4>(type, qj, dqj);
      for (int r = 0; r < 2; ++r) {
        // The value part runs the same operations as the double code; allow 1 ulp-ish.
        EXPECT_NEAR(j.dHdq(r).a, d.dHdq(r), 1e-15 * (1.0 + std::abs(d.dHdq(r))));
        for (int c = 0; c < 2; ++c) {
          EXPECT_NEAR(j.M(r, c).a, d.M(r, c), 1e-16);
          EXPECT_NEAR(j.C(r, c).a, d.C(r, c), 1e-16 * (1.0 + std::abs(d.C(r, c)) * 10));
        }
      }
      const Vec2<Jet4> accj = PlantAcceleration<Jet4>(PlantOptions{type}, qj, dqj, Vec2<Jet4>(Jet4(0.7), Jet4(-0.2)));
      const Eigen::Vector2d accd = PlantAcceleration<double>(PlantOptions{type}, q, dq, Eigen::Vector2d(0.7, -0.2));
      for (int r = 0; r < 2; ++r) {
        // Accelerations ~1e3; the value path is the double path.
        EXPECT_NEAR(accj(r).a, accd(r), 1e-12 * (1.0 + std::abs(accd(r))));
      }
    }
  }
}

TEST(ModelTest, JetDerivativeOfInertiaMatchesCentralDifference) {
  StateSampler s;
  const double delta = 1e-5;
  for (int i = 0; i < 100; ++i) {
    const Eigen::Vector2d q = s.Q(), dq = s.DQ();
    Vec2<Jet4> qj, dqj;
    for (int k = 0; k < 2; ++k) {
      qj(k) = Jet4(q(k), k);
      dqj(k) = Jet4(dq(k), 2 + k);
    }
    for (ModelType type : {ModelType::kPaper, ModelType::kConsistent}) {
      const ModelTerms<Jet4> j = EvaluateModel<Jet4>(type, qj, dqj);
      const Eigen::Vector2d qp(q(0), q(1) + delta), qm(q(0), q(1) - delta);
      const ModelTerms<double> tp = EvaluateModel<double>(type, qp, dq);
      const ModelTerms<double> tm = EvaluateModel<double>(type, qm, dq);
      const Eigen::Matrix2d fd_M = (tp.M - tm.M) / (2 * delta);
      const Eigen::Matrix2d fd_C = (tp.C - tm.C) / (2 * delta);
      for (int r = 0; r < 2; ++r) {
        for (int c = 0; c < 2; ++c) {
          // Central difference: truncation δ²/6·|M'''| ≈ 1e-10·0.008/6 ≈ 1e-13, rounding
          // eps·0.07/δ ≈ 2e-12; 1e-10 is a wide margin still 1e8 below |dM/dq2| ~ 0.008.
          EXPECT_NEAR(j.M(r, c).v(1), fd_M(r, c), 1e-10);
          EXPECT_EQ(j.M(r, c).v(0), 0.0);  // M does not depend on q1
          // C entries are ~0.02·|dq| ≤ 0.4: scale the same bound.
          EXPECT_NEAR(j.C(r, c).v(1), fd_C(r, c), 1e-10 * (1.0 + 20.0));
        }
      }
    }
  }
}

TEST(ModelTest, InertiaScaleDividesAccelerationAtRest) {
  // With dq = 0 (so C dq = 0) and no friction, s·M ddq = tau: ddq(s) = ddq(1)/s = M⁻¹ tau / s.
  StateSampler s;
  std::uniform_real_distribution<double> torque(-5.0, 5.0);
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector2d q = s.Q();
    const Eigen::Vector2d tau(torque(s.rng), torque(s.rng));
    for (ModelType type : {ModelType::kPaper, ModelType::kConsistent}) {
      PlantOptions unit;
      unit.model = type;
      const Eigen::Vector2d base = PlantAcceleration<double>(unit, q, Eigen::Vector2d::Zero(), tau);
      // Independent solve of M ddq = tau.
      const Eigen::Vector2d direct = PrintedInertia(q(1)).partialPivLu().solve(tau);
      // ddq ~ 5/1e-3 ≈ 5e3; cond(M) ≈ 100, so ~1e-13 relative rounding.
      EXPECT_LT((base - direct).norm(), 1e-12 * (1.0 + direct.norm()));
      for (double scale : {0.5, 1.7, 3.0}) {
        PlantOptions scaled = unit;
        scaled.inertia_scale = scale;
        const Eigen::Vector2d acc = PlantAcceleration<double>(scaled, q, Eigen::Vector2d::Zero(), tau);
        EXPECT_LT((acc - base / scale).norm(), 1e-13 * (1.0 + base.norm()));  // one division
      }
    }
  }
}

TEST(ModelTest, ScaledPlantSatisfiesItsEquationOfMotion) {
  // The scaled plant is s (M ddq + C dq) + friction(dq) = tau (model.h); check the residual.
  StateSampler s;
  std::uniform_real_distribution<double> torque(-5.0, 5.0);
  for (int i = 0; i < 300; ++i) {
    const Eigen::Vector2d q = s.Q(), dq = s.DQ();
    const Eigen::Vector2d tau(torque(s.rng), torque(s.rng));
    PlantOptions plant;
    plant.model = i % 2 ? ModelType::kPaper : ModelType::kConsistent;
    plant.inertia_scale = 1.5;
    plant.viscous_friction = {0.02, 0.01};
    plant.coulomb_friction = {0.3, 0.1};
    const Eigen::Vector2d acc = PlantAcceleration<double>(plant, q, dq, tau);
    const ModelTerms<double> t = EvaluateModel<double>(plant.model, q, dq);
    Eigen::Vector2d friction;
    for (int j = 0; j < 2; ++j) {
      friction(j) = plant.viscous_friction[j] * dq(j) +
                    plant.coulomb_friction[j] * std::tanh(dq(j) / plant.coulomb_velocity);
    }
    const Eigen::Vector2d residual = 1.5 * (t.M * acc + t.C * dq) + friction - tau;
    // Terms up to ~1.5·0.07·|ddq| with |ddq| ≲ 1e4: rounding ~1e-12.
    EXPECT_LT(residual.norm(), 1e-10) << "residual " << residual.transpose();
  }
}

TEST(ModelTest, FrictionOpposesMotion) {
  StateSampler s;
  for (int i = 0; i < 300; ++i) {
    const Eigen::Vector2d q = s.Q(), dq = s.DQ();
    PlantOptions free_plant;
    free_plant.model = ModelType::kConsistent;
    free_plant.inertia_scale = 1.3;
    PlantOptions rough = free_plant;
    rough.viscous_friction = {0.02, 0.01};
    rough.coulomb_friction = {0.3, 0.1};
    const Eigen::Vector2d tau(0.4, -0.1);
    const Eigen::Vector2d a0 = PlantAcceleration<double>(free_plant, q, dq, tau);
    const Eigen::Vector2d a1 = PlantAcceleration<double>(rough, q, dq, tau);
    // Torque the friction adds: s M (a1 − a0) = −friction(dq).
    const Eigen::Vector2d added = 1.3 * (EvaluateModel<double>(rough.model, q, dq).M * (a1 - a0));
    for (int j = 0; j < 2; ++j) {
      if (std::abs(dq(j)) < 1e-3) continue;  // sign is meaningless at rest
      EXPECT_LT(added(j) * dq(j), 0.0) << "joint " << j << " dq = " << dq(j);
      const double expected = -(rough.viscous_friction[j] * dq(j) +
                                rough.coulomb_friction[j] * std::tanh(dq(j) / rough.coulomb_velocity));
      // Difference of two accelerations ~1e4 times M ~0.07: rounding ~1e-11.
      EXPECT_NEAR(added(j), expected, 1e-9);
    }
    // Dissipated power.
    EXPECT_LT(dq.dot(added), 0.0);
  }
  // At rest friction vanishes.
  PlantOptions rough;
  rough.viscous_friction = {0.02, 0.01};
  rough.coulomb_friction = {0.3, 0.1};
  const Eigen::Vector2d q(0.2, 0.4), tau(0.4, -0.1);
  EXPECT_LT((PlantAcceleration<double>(rough, q, Eigen::Vector2d::Zero(), tau) -
             PlantAcceleration<double>(PlantOptions{}, q, Eigen::Vector2d::Zero(), tau))
                .norm(),
            1e-12);  // exactly zero friction torque; rounding only
}

TEST(ModelTest, ConsistentPlantConservesEnergyPaperPlantDoesNot) {
  // For a Lagrangian plant without friction: d/dt(½ dqᵀ M dq) = dqᵀ tau, i.e.
  // dqᵀ M ddq + ½ dqᵀ Ṁ dq − dqᵀ tau = 0, a consequence of the skew-symmetry.
  StateSampler s;
  double worst_paper = 0.0;
  for (int i = 0; i < 500; ++i) {
    const Eigen::Vector2d q = s.Q(), dq = s.DQ();
    const Eigen::Vector2d tau(0.3, -0.7);
    for (ModelType type : {ModelType::kConsistent, ModelType::kPaper}) {
      PlantOptions plant;
      plant.model = type;
      const Eigen::Vector2d acc = PlantAcceleration<double>(plant, q, dq, tau);
      const Eigen::Matrix2d M = EvaluateModel<double>(type, q, dq).M;
      const double balance = dq.dot(M * acc) + 0.5 * dq.dot(InertiaRate<double>(q, dq) * dq) - dq.dot(tau);
      if (type == ModelType::kConsistent) {
        // Power terms up to ~0.07·20·1e4; rounding with cancellation ~1e-10.
        EXPECT_NEAR(balance, 0.0, 1e-9);
      } else {
        worst_paper = std::max(worst_paper, std::abs(balance));
      }
    }
  }
  // The printed C creates or destroys O(0.01·|dq|³) W of power: far above rounding.
  EXPECT_GT(worst_paper, 1.0);
}

}  // namespace model_test
}  // namespace scaratune
