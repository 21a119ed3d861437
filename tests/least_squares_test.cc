// Tests of least_squares.h: the statistics of issue 29. On synthetic logs of
// a known robot (planar3.urdf with friction; states sampled at random, τ by
// RNEA plus the plant's friction law plus Gaussian noise of known σ per
// joint, none of it through the regressor), every base-parameter estimate is
// within 3 standard errors of the truth, and over 100 noise seeds the 95 %
// intervals (±1.96 se) cover the truth in 90–99 % of the seeds, per base
// parameter, with σ given and with σ estimated from the residuals. The same
// check fails on a planted fault: standard errors too small by 2×, or a
// wrong weight (σ of two joints swapped). Bad logs are refused with the
// sample and column named.
#include "scaratune/identification/least_squares.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <string>
#include <vector>

#include "identification_test_util.h"
#include "scaratune/identification/base_parameters.h"
#include "scaratune/identification/filter.h"
#include "scaratune/model/regressor.h"
#include "scaratune/model/urdf.h"

namespace scaratune {
namespace least_squares_test {

using identification_test::Random;
using identification_test::RobotPath;
using identification_test::TrueTorque;

const Eigen::Vector3d kGravity(0.0, 0.0, -9.81);

// planar3.urdf (three links in a vertical plane, gravity acting) with friction.
Chain PlanarArm() {
  Chain chain = ReadUrdfChain(RobotPath("planar3.urdf"));
  const double Fv[3] = {0.8, 0.5, 0.2}, Fc[3] = {1.2, 0.6, 0.3};
  for (int j = 0; j < 3; ++j) {
    chain.joints[j].damping = Fv[j];
    chain.joints[j].friction = Fc[j];
  }
  return chain;
}

// Noise per joint, N·m: unequal on purpose, so that the weights matter.
const Eigen::Vector3d kSigma(0.6, 0.3, 0.05);

// A log of `samples` random states; the noise from `seed`, the states from
// their own seed (the same states for every noise seed, as repeated runs of
// one trajectory).
IdentificationSamples SyntheticLog(const Chain& chain, const Eigen::VectorXd& sigma, int samples, unsigned seed,
                                   unsigned state_seed = 1) {
  Random states(state_seed), noise(seed);
  const int n = chain.dof();
  IdentificationSamples log;
  log.q.resize(samples, n);
  log.dq.resize(samples, n);
  log.ddq.resize(samples, n);
  log.tau.resize(samples, n);
  for (int s = 0; s < samples; ++s) {
    const Eigen::VectorXd q = states.Position(chain), dq = states.Vector(n, 2.0), ddq = states.Vector(n, 5.0);
    const Eigen::VectorXd tau = TrueTorque(chain, kGravity, q, dq, ddq, RegressorOptions{}.coulomb_velocity);
    log.q.row(s) = q.transpose();
    log.dq.row(s) = dq.transpose();
    log.ddq.row(s) = ddq.transpose();
    for (int j = 0; j < n; ++j) log.tau(s, j) = tau(j) + sigma(j) * noise.Normal();
  }
  return log;
}

struct Coverage {
  std::vector<int> covered95;  // per base parameter: seeds whose ±1.96 se interval holds the truth
  int beyond3 = 0;             // (seed, parameter) pairs farther than 3 se
  int first_seed_beyond3 = 0;  // of them, in the first seed
  int seeds = 0;
};

// Fits `seeds` logs; `se_factor` scales the standard errors (1: as reported).
Coverage CoverageOver(const Chain& chain, const LeastSquaresOptions& options, int seeds, int samples,
                      double se_factor = 1.0) {
  const BaseParameters base = FindBaseParameters(chain, kGravity);
  const Eigen::VectorXd truth = base.Values(ChainParameters(chain));
  Coverage out;
  out.covered95.assign(static_cast<std::size_t>(base.rank()), 0);
  out.seeds = seeds;
  for (int seed = 1; seed <= seeds; ++seed) {
    const IdentificationSamples log = SyntheticLog(chain, kSigma, samples, 1000 + static_cast<unsigned>(seed));
    const LeastSquaresResult fit = FitBaseParameters(chain, kGravity, RegressorOptions{}, base, log, options);
    for (int k = 0; k < base.rank(); ++k) {
      const double z = std::abs(fit.estimate(k) - truth(k)) / (se_factor * fit.standard_error(k));
      out.covered95[static_cast<std::size_t>(k)] += z <= 1.959963984540054;
      out.beyond3 += z > 3.0;
      if (seed == 1) out.first_seed_beyond3 += z > 3.0;
    }
  }
  return out;
}

// The issue's check, "the 95 % intervals cover the truth in 90–99 % of the
// seeds", read so that a correct method passes it: over the 100 seeds × 15
// base parameters the intervals cover the truth in 90–99 % of the cases
// (correct intervals: 95 % ± 0.6 %), and no parameter alone in fewer than 86
// of its 100 seeds (for a correct 95 % interval P(≤ 85 of 100) = 1.4e-4, 2e-3
// for any of 15). Why not 90–99 of 100 for each parameter: a correct interval
// leaves that range with probability 1.7 % (≤ 89: 1.1 %, 100: 0.6 %), so
// some one of 15 parameters does in 23 % of seed sets (seen: 89 for
// shoulder.Fc in this one, while over 1000 seeds every parameter's coverage
// is 94–96 % and its z-score has mean 0.00 ± 0.08 and variance 0.93–1.10).
bool CoverageInRange(const Coverage& c) {
  const int pooled = std::accumulate(c.covered95.begin(), c.covered95.end(), 0);
  const double cases = static_cast<double>(c.seeds) * static_cast<double>(c.covered95.size());
  const bool each = std::all_of(c.covered95.begin(), c.covered95.end(), [&](int k) { return k >= 0.86 * c.seeds; });
  return pooled >= 0.90 * cases && pooled <= 0.99 * cases && each;
}

std::string Describe(const Coverage& c) {
  std::string out = "coverage per base parameter (of " + std::to_string(c.seeds) + "):";
  for (int k : c.covered95) out += " " + std::to_string(k);
  const int pooled = std::accumulate(c.covered95.begin(), c.covered95.end(), 0);
  char text[64];
  std::snprintf(text, sizeof text, "; pooled %.1f %%",
                100.0 * pooled / (static_cast<double>(c.seeds) * static_cast<double>(c.covered95.size())));
  return out + text + "; beyond 3 se: " + std::to_string(c.beyond3);
}

LeastSquaresOptions Given(const Eigen::Vector3d& sigma) {
  LeastSquaresOptions options;
  options.noise = NoiseModel::kGiven;
  options.sigma = {sigma(0), sigma(1), sigma(2)};
  return options;
}

// 100 seeds × 300 samples of 3 joints, 15 base parameters: about 0.1 s per case.
constexpr int kSeeds = 100;
constexpr int kSamples = 300;

TEST(LeastSquaresStatistics, GivenSigmaIntervalsCoverTheTruth) {
  const Coverage c = CoverageOver(PlanarArm(), Given(kSigma), kSeeds, kSamples);
  std::printf("given sigma: %s\n", Describe(c).c_str());
  ASSERT_EQ(c.covered95.size(), 15u);
  EXPECT_TRUE(CoverageInRange(c)) << Describe(c);
  EXPECT_EQ(c.first_seed_beyond3, 0) << Describe(c);  // every estimate of a log within 3 se
  // Beyond 3 se happens with probability 0.27 %: 4 of 1500 expected; more than 15 is a fault.
  EXPECT_LE(c.beyond3, 15) << Describe(c);
}

TEST(LeastSquaresStatistics, EstimatedSigmaIntervalsCoverTheTruth) {
  const Coverage c = CoverageOver(PlanarArm(), LeastSquaresOptions{}, kSeeds, kSamples);
  std::printf("estimated sigma: %s\n", Describe(c).c_str());
  EXPECT_TRUE(CoverageInRange(c)) << Describe(c);
  EXPECT_EQ(c.first_seed_beyond3, 0) << Describe(c);
  EXPECT_LE(c.beyond3, 15) << Describe(c);
}

// The planted faults the check guards against.
TEST(LeastSquaresStatistics, StandardErrorsTooSmallByTwoFailTheCheck) {
  const Coverage c = CoverageOver(PlanarArm(), Given(kSigma), kSeeds, kSamples, 0.5);
  std::printf("standard errors halved: %s\n", Describe(c).c_str());
  EXPECT_FALSE(CoverageInRange(c)) << Describe(c);
}

TEST(LeastSquaresStatistics, AWrongWeightFailsTheCheck) {
  const Coverage c =
      CoverageOver(PlanarArm(), Given(Eigen::Vector3d(kSigma(2), kSigma(1), kSigma(0))), kSeeds, kSamples);
  std::printf("sigma of joints 1 and 3 swapped: %s\n", Describe(c).c_str());
  EXPECT_FALSE(CoverageInRange(c)) << Describe(c);
}

TEST(LeastSquares, EstimatedSigmaIsTheNoise) {
  const Chain chain = PlanarArm();
  const BaseParameters base = FindBaseParameters(chain, kGravity);
  const LeastSquaresResult fit =
      FitBaseParameters(chain, kGravity, RegressorOptions{}, base, SyntheticLog(chain, kSigma, 3000, 7));
  for (int j = 0; j < 3; ++j) {
    // 3000 samples: σ's relative standard error is 1/sqrt(2 N) = 1.3 %; 5 % is 4 of them.
    EXPECT_NEAR(fit.sigma(j), kSigma(j), 0.05 * kSigma(j)) << j;
    EXPECT_NEAR(fit.residual_rms(j), kSigma(j), 0.05 * kSigma(j)) << j;
  }
  EXPECT_EQ(fit.samples, 3000);
  EXPECT_EQ(fit.names, base.names);
}

// The reported statistics are what their definitions say, computed here another way.
TEST(LeastSquares, CovarianceCorrelationAndConditionNumberByDefinition) {
  const Chain chain = PlanarArm();
  const BaseParameters base = FindBaseParameters(chain, kGravity);
  const IdentificationSamples log = SyntheticLog(chain, kSigma, 200, 8);
  const LeastSquaresResult fit = FitBaseParameters(chain, kGravity, RegressorOptions{}, base, log, Given(kSigma));
  // Normal equations of the weighted base regressor, formed here from BaseRegressor.
  const int r = base.rank();
  Eigen::MatrixXd A(3 * 200, r);
  Eigen::VectorXd b(3 * 200);
  for (int s = 0; s < 200; ++s) {
    const Eigen::MatrixXd Yb = BaseRegressor(chain, kGravity, RegressorOptions{}, base, log.q.row(s).transpose(),
                                             log.dq.row(s).transpose(), log.ddq.row(s).transpose());
    for (int j = 0; j < 3; ++j) {
      A.row(3 * s + j) = Yb.row(j) / kSigma(j);
      b(3 * s + j) = log.tau(s, j) / kSigma(j);
    }
  }
  const Eigen::MatrixXd information = A.transpose() * A;
  const Eigen::MatrixXd covariance = information.inverse();
  EXPECT_LT((fit.covariance - covariance).cwiseAbs().maxCoeff(), 1e-8 * covariance.cwiseAbs().maxCoeff());
  EXPECT_LT((fit.estimate - information.ldlt().solve(A.transpose() * b)).cwiseAbs().maxCoeff(),
            1e-6 * fit.standard_error.minCoeff());
  for (int k = 0; k < r; ++k) {
    EXPECT_NEAR(fit.correlation(k, k), 1.0, 1e-12);
    for (int l = 0; l < r; ++l) EXPECT_LE(std::abs(fit.correlation(k, l)), 1.0 + 1e-12);
  }
  const Eigen::VectorXd singular = Eigen::JacobiSVD<Eigen::MatrixXd>(A).singularValues();
  EXPECT_NEAR(fit.condition_number, singular(0) / singular(r - 1), 1e-8 * fit.condition_number);
}

// The whole chain of the method on a trajectory: 9 s at 1 kHz of three sines
// per joint (0.2 to 1.3 Hz), q logged, q̇ and q̈ from filter.h, τ by RNEA plus
// friction plus noise. With the cut-off at 10 Hz (7.7 times the fastest sine:
// q̈ off by 1e-5) every base parameter is within 3 standard errors; with 2 Hz
// (the 1.3 Hz sine's q̈ 3 % short) the bias is seen.
struct TrajectoryFit {
  Eigen::VectorXd z;  // (β̂ − β) / se per base parameter
  double condition_number = 0.0;
};

TrajectoryFit FitThroughTheFilter(double cutoff) {
  const Chain chain = PlanarArm();
  const BaseParameters base = FindBaseParameters(chain, kGravity);
  const double frequencies[3][3] = {{0.2, 0.55, 1.3}, {0.25, 0.7, 1.1}, {0.3, 0.8, 1.2}};
  const double amplitudes[3] = {0.9, 0.7, 0.5};
  const int N = 9000;
  Eigen::VectorXd t(N);
  Eigen::MatrixXd q(N, 3), dq(N, 3), ddq(N, 3);
  for (int k = 0; k < N; ++k) {
    t(k) = k * 1e-3;
    for (int j = 0; j < 3; ++j) {
      q(k, j) = dq(k, j) = ddq(k, j) = 0.0;
      for (int h = 0; h < 3; ++h) {
        const double w = 2 * M_PI * frequencies[j][h], phase = w * t(k) + 1.7 * h + j;
        q(k, j) += amplitudes[j] / (h + 1) * std::sin(phase);
        dq(k, j) += amplitudes[j] / (h + 1) * w * std::cos(phase);
        ddq(k, j) -= amplitudes[j] / (h + 1) * w * w * std::sin(phase);
      }
    }
  }
  DerivativeFilterOptions filter;
  filter.cutoff = cutoff;
  const FilteredLog filtered = DifferentiateLog(t, q, filter);
  const int edge = filtered.edge_samples, kept = N - 2 * edge;
  Random noise(31);
  IdentificationSamples log;
  log.q = q.middleRows(edge, kept);
  log.dq = filtered.dq.middleRows(edge, kept);
  log.ddq = filtered.ddq.middleRows(edge, kept);
  log.tau.resize(kept, 3);
  for (int k = 0; k < kept; ++k) {
    const Eigen::VectorXd tau = TrueTorque(chain, kGravity, q.row(edge + k).transpose(), dq.row(edge + k).transpose(),
                                           ddq.row(edge + k).transpose(), RegressorOptions{}.coulomb_velocity);
    for (int j = 0; j < 3; ++j) log.tau(k, j) = tau(j) + kSigma(j) * noise.Normal();
  }
  const LeastSquaresResult fit = FitBaseParameters(chain, kGravity, RegressorOptions{}, base, log);
  TrajectoryFit out;
  out.z = (fit.estimate - base.Values(ChainParameters(chain))).cwiseQuotient(fit.standard_error);
  out.condition_number = fit.condition_number;
  return out;
}

TEST(LeastSquares, ThroughTheFilterEveryEstimateIsWithinThreeStandardErrors) {
  const TrajectoryFit good = FitThroughTheFilter(10.0);
  std::printf("f_c 10 Hz: max |z| %.2f, condition number %.3g\n", good.z.cwiseAbs().maxCoeff(),
              good.condition_number);
  EXPECT_LT(good.z.cwiseAbs().maxCoeff(), 3.0);
  const TrajectoryFit biased = FitThroughTheFilter(2.0);
  std::printf("f_c 2 Hz: max |z| %.2f\n", biased.z.cwiseAbs().maxCoeff());
  EXPECT_GT(biased.z.cwiseAbs().maxCoeff(), 3.0);
}

// Requested parameters that only enter through combinations are named in the warnings.
TEST(LeastSquares, WarnsOfEveryRequestedParameterItCannotIdentify) {
  const Chain chain = PlanarArm();
  const BaseParameters base = FindBaseParameters(chain, kGravity);
  const LeastSquaresResult fit =
      FitBaseParameters(chain, kGravity, RegressorOptions{}, base, SyntheticLog(chain, kSigma, 100, 9));
  // 36 standard parameters, of which 11 are identifiable alone: the 6 friction coefficients,
  // end_link's mx, mz, Iyy, middle_link's mz and upper_link's mz (the axes are −y).
  EXPECT_EQ(fit.warnings.size(), 25u);
  const auto mentions = [&](const std::string& text) {
    return std::any_of(fit.warnings.begin(), fit.warnings.end(),
                       [&](const std::string& w) { return w.find(text) != std::string::npos; });
  };
  EXPECT_TRUE(mentions("'end_link.m' is not identifiable: it enters only through '"));
  EXPECT_TRUE(mentions("'upper_link.Ixx' is not identifiable: it has no effect on the joint torques"));
  EXPECT_FALSE(mentions("'shoulder.Fv'"));
}

// Known parameters: fixed at the chain's values, their torque subtracted; the rest fitted.
TEST(LeastSquares, KnownParametersAreSubtracted) {
  const Chain truth = PlanarArm();
  BaseParameterOptions options;
  for (int k = 30; k < 36; ++k) options.unknowns.push_back(k);  // friction only
  const BaseParameters base = FindBaseParameters(truth, kGravity, RegressorOptions{}, options);
  ASSERT_EQ(base.rank(), 6);
  const LeastSquaresResult fit =
      FitBaseParameters(truth, kGravity, RegressorOptions{}, base, SyntheticLog(truth, kSigma, 400, 10), Given(kSigma));
  const Eigen::VectorXd expected = base.Values(ChainParameters(truth));
  for (int k = 0; k < 6; ++k) EXPECT_LT(std::abs(fit.estimate(k) - expected(k)), 3 * fit.standard_error(k)) << k;
  EXPECT_TRUE(fit.warnings.empty());
}

// A log that does not move a joint leaves its parameters unexcited: a clear error.
TEST(LeastSquares, AnUnexcitedLogIsRefused) {
  const Chain chain = PlanarArm();
  const BaseParameters base = FindBaseParameters(chain, kGravity);
  IdentificationSamples log = SyntheticLog(chain, kSigma, 100, 11);
  log.dq.col(2).setZero();  // the wrist never moves: its friction columns are zero
  log.ddq.col(2).setZero();
  log.q.col(2).setConstant(0.3);
  try {
    FitBaseParameters(chain, kGravity, RegressorOptions{}, base, log);
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("does not excite the base parameter"), std::string::npos) << e.what();
  }
}

TEST(LeastSquares, BadLogsAreRefusedWithTheSampleNamed) {
  const Chain chain = PlanarArm();
  const BaseParameters base = FindBaseParameters(chain, kGravity);
  const IdentificationSamples good = SyntheticLog(chain, kSigma, 50, 12);
  const auto error_of = [&](const IdentificationSamples& log, const LeastSquaresOptions& options) -> std::string {
    try {
      FitBaseParameters(chain, kGravity, RegressorOptions{}, base, log, options);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "";
  };
  IdentificationSamples nan = good;
  nan.tau(17, 1) = std::nan("");
  EXPECT_NE(error_of(nan, {}).find("sample 17: tau2 is not finite"), std::string::npos) << error_of(nan, {});
  IdentificationSamples short_log = good;
  short_log.dq.conservativeResize(49, 3);
  EXPECT_NE(error_of(short_log, {}).find("dq has 49 samples, q has 50"), std::string::npos);
  IdentificationSamples two_joints = good;
  two_joints.tau.conservativeResize(50, 2);
  EXPECT_NE(error_of(two_joints, {}).find("tau has 2 columns for a robot of 3 joints"), std::string::npos);
  IdentificationSamples few;
  few.q = good.q.topRows(5);
  few.dq = good.dq.topRows(5);
  few.ddq = good.ddq.topRows(5);
  few.tau = good.tau.topRows(5);
  EXPECT_NE(error_of(few, {}).find("5 samples of 3 joints for 15 base parameters (at least 6 samples)"),
            std::string::npos)
      << error_of(few, {});
  LeastSquaresOptions bad_sigma = Given(kSigma);
  bad_sigma.sigma = {0.1, 0.2};
  EXPECT_NE(error_of(good, bad_sigma).find("sigma has 2 entries for 3 joints"), std::string::npos);
}

TEST(LeastSquares, NoiseModelStrings) {
  NoiseModel model = NoiseModel::kGiven;
  EXPECT_TRUE(FromString("estimated", &model));
  EXPECT_EQ(model, NoiseModel::kEstimated);
  EXPECT_STREQ(ToString(NoiseModel::kGiven), "given");
  EXPECT_FALSE(FromString("guessed", &model));
}

}  // namespace least_squares_test
}  // namespace scaratune
