// Tests of filter.h against what is known without it:
//  - the sections' frequency response is the Butterworth magnitude
//    |H(f)|² = 1 / (1 + (tan(π f/fs) / tan(π f_c/fs))^(2N)) per pass;
//  - forward–backward filtering scales a sinusoid by |H(f)|² with no phase shift;
//  - on a sum of sines, q̇ and q̈ match the analytic derivatives within the
//    error the header predicts, Σ_k A_k ω_k^p ((1 − |H(f_k)|²) + (ω_k h)² / c),
//    c = 6 for q̇ and 12 for q̈, and that prediction is the error's size, at
//    every cut-off of the table below;
//  - white noise on q reaches q̈ scaled as f_c^(5/2);
//  - bad logs are refused with the sample named.
//
// Error of the derivatives against the cut-off (order 4, fs = 1 kHz, the
// sines of kSines: 0.3 to 2.1 Hz; max over the samples beyond edge_samples,
// relative to max |q̇|, max |q̈|; measured by this test, which prints them):
//   f_c     q̇ error   q̈ error   (what dominates)
//   3 Hz    1.7e-2    3.0e-2    the filter: (2.1 / 3)^8 of the fastest sine
//   5 Hz    3.1e-4    5.4e-4
//   10 Hz   1.4e-5    1.2e-5    the central differences: (ω h)² / 6, / 12
//   20 Hz   1.3e-5    9.9e-6
#include "scaratune/identification/filter.h"

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <complex>
#include <string>
#include <vector>

#include "identification_test_util.h"

namespace scaratune {
namespace filter_test {

using identification_test::Random;

// |H(e^{iωT})| of the cascade, evaluated from the sections.
double Magnitude(const std::vector<FilterSection>& sections, double f, double fs) {
  const std::complex<double> z1 = std::polar(1.0, -2.0 * M_PI * f / fs);  // z⁻¹
  std::complex<double> H = 1.0;
  for (const FilterSection& s : sections) {
    H *= (s.b0 + s.b1 * z1 + s.b2 * z1 * z1) / (1.0 + s.a1 * z1 + s.a2 * z1 * z1);
  }
  return std::abs(H);
}

double ButterworthMagnitudeSquared(int order, double f, double fc, double fs) {
  return 1.0 / (1.0 + std::pow(std::tan(M_PI * f / fs) / std::tan(M_PI * fc / fs), 2 * order));
}

TEST(Butterworth, ResponseIsButterworthsMagnitude) {
  for (int order = 1; order <= 8; ++order) {
    for (double fc : {2.0, 10.0, 100.0, 400.0}) {
      SCOPED_TRACE("order " + std::to_string(order) + ", f_c " + std::to_string(fc));
      const std::vector<FilterSection> sections = ButterworthLowPass(order, fc, 1000.0);
      EXPECT_EQ(static_cast<int>(sections.size()), (order + 1) / 2);
      for (const FilterSection& s : sections) {
        // Unit gain at f = 0, to the round-off of 1 + a1 + a2 = 4 K² / D (K = tan(π f_c / fs)).
        const double K = std::tan(M_PI * fc / 1000.0);
        EXPECT_NEAR((s.b0 + s.b1 + s.b2) / (1.0 + s.a1 + s.a2), 1.0, 10 * 2.2e-16 / (K * K));
      }
      for (double f : {0.0, 0.1 * fc, 0.5 * fc, fc, 1.5 * fc, std::min(3.0 * fc, 499.0)}) {
        const double expected = std::sqrt(ButterworthMagnitudeSquared(order, f, fc, 1000.0));
        EXPECT_NEAR(Magnitude(sections, f, 1000.0), expected, 1e-9 * std::max(expected, 1e-3)) << "f " << f;
      }
    }
  }
  EXPECT_THROW(ButterworthLowPass(9, 10.0, 1000.0), std::invalid_argument);
  EXPECT_THROW(ButterworthLowPass(4, 500.0, 1000.0), std::invalid_argument);
}

TEST(ZeroPhaseLowPass, ScalesASinusoidWithoutPhase) {
  const double fs = 1000.0, f = 5.0;
  DerivativeFilterOptions options;
  options.cutoff = 5.0;  // |H|² = ½ at the cut-off
  const int N = 10000;
  Eigen::MatrixXd x(N, 1);
  for (int k = 0; k < N; ++k) x(k, 0) = std::sin(2 * M_PI * f * k / fs + 0.4);
  const Eigen::MatrixXd y = ZeroPhaseLowPass(x, fs, options, 2000);
  const double gain = ButterworthMagnitudeSquared(4, f, options.cutoff, fs);  // both passes
  ASSERT_NEAR(gain, 0.5, 1e-12);
  double worst = 0.0;
  for (int k = 2000; k < N - 2000; ++k) worst = std::max(worst, std::abs(y(k, 0) - gain * x(k, 0)));
  EXPECT_LT(worst, 1e-6);
}

// q = Σ A_k sin(ω_k t + φ_k): incommensurate frequencies from 0.3 to 2.1 Hz.
struct Sine {
  double amplitude, frequency, phase;
};
const std::vector<Sine> kSines = {{0.8, 0.3, 0.1}, {0.4, 0.7, 1.3}, {0.25, 1.3, -0.6}, {0.15, 2.1, 2.2}};

struct DerivativeErrors {
  double dq = 0.0, ddq = 0.0;                      // max error over the interior, relative to the max
  double predicted_dq = 0.0, predicted_ddq = 0.0;  // the header's bound, same scale
};

DerivativeErrors SumOfSinesErrors(double cutoff, int order, const Eigen::VectorXd& noise = {}) {
  const double fs = 1000.0, h = 1.0 / fs;
  const int N = 8000;
  Eigen::VectorXd t(N);
  Eigen::MatrixXd q(N, 1), dq(N, 1), ddq(N, 1);
  for (int k = 0; k < N; ++k) {
    t(k) = 0.25 + k * h;
    q(k, 0) = dq(k, 0) = ddq(k, 0) = 0.0;
    for (const Sine& s : kSines) {
      const double w = 2 * M_PI * s.frequency, phase = w * t(k) + s.phase;
      q(k, 0) += s.amplitude * std::sin(phase);
      dq(k, 0) += s.amplitude * w * std::cos(phase);
      ddq(k, 0) -= s.amplitude * w * w * std::sin(phase);
    }
    if (noise.size() == N) q(k, 0) += noise(k);
  }
  DerivativeFilterOptions options;
  options.cutoff = cutoff;
  options.order = order;
  const FilteredLog filtered = DifferentiateLog(t, q, options);
  DerivativeErrors out;
  const int edge = filtered.edge_samples;
  for (int k = edge; k < N - edge; ++k) {
    out.dq = std::max(out.dq, std::abs(filtered.dq(k, 0) - dq(k, 0)));
    out.ddq = std::max(out.ddq, std::abs(filtered.ddq(k, 0) - ddq(k, 0)));
  }
  out.dq /= dq.cwiseAbs().maxCoeff();
  out.ddq /= ddq.cwiseAbs().maxCoeff();
  for (const Sine& s : kSines) {
    const double w = 2 * M_PI * s.frequency, loss = 1.0 - ButterworthMagnitudeSquared(order, s.frequency, cutoff, fs);
    out.predicted_dq += s.amplitude * w * (loss + (w * h) * (w * h) / 6.0);
    out.predicted_ddq += s.amplitude * w * w * (loss + (w * h) * (w * h) / 12.0);
  }
  out.predicted_dq /= dq.cwiseAbs().maxCoeff();
  out.predicted_ddq /= ddq.cwiseAbs().maxCoeff();
  return out;
}

TEST(DifferentiateLog, SumOfSinesDerivativesWithinThePredictedError) {
  for (double cutoff : {3.0, 5.0, 10.0, 20.0}) {
    const DerivativeErrors e = SumOfSinesErrors(cutoff, 4);
    std::printf("f_c %4.0f Hz: q̇ error %.2g (predicted ≤ %.2g), q̈ error %.2g (predicted ≤ %.2g)\n", cutoff, e.dq,
                e.predicted_dq, e.ddq, e.predicted_ddq);
    SCOPED_TRACE("f_c " + std::to_string(cutoff));
    // Within the bound (plus the edges' transient, 1e-6 of the scale), ...
    EXPECT_LT(e.dq, e.predicted_dq + 1e-6);
    EXPECT_LT(e.ddq, e.predicted_ddq + 1e-6);
    // ... and the bound is the error's size, not a loose cover (the terms add up at some instant).
    EXPECT_GT(e.dq, 0.3 * e.predicted_dq);
    EXPECT_GT(e.ddq, 0.3 * e.predicted_ddq);
  }
  // 10 Hz, 5 times the highest sine: the accuracy the header recommends.
  const DerivativeErrors e = SumOfSinesErrors(10.0, 4);
  EXPECT_LT(e.dq, 1e-4);
  EXPECT_LT(e.ddq, 1e-4);
}

TEST(DifferentiateLog, NoiseInAccelerationGrowsAsCutoffToTheFiveHalves) {
  Random rng(4);
  Eigen::VectorXd noise(8000);
  for (int k = 0; k < 8000; ++k) noise(k) = 1e-5 * rng.Normal();
  const auto noise_of = [&](double cutoff) {
    // The error with noise minus the error without: the noise's share, as an RMS.
    DerivativeFilterOptions options;
    options.cutoff = cutoff;
    Eigen::VectorXd t(8000);
    for (int k = 0; k < 8000; ++k) t(k) = k * 1e-3;
    const FilteredLog filtered = DifferentiateLog(t, Eigen::MatrixXd(noise), options);
    const int edge = filtered.edge_samples;
    return std::sqrt(filtered.ddq.col(0).segment(edge, 8000 - 2 * edge).squaredNorm() / (8000 - 2 * edge));
  };
  const double ratio = noise_of(20.0) / noise_of(10.0);
  EXPECT_NEAR(ratio, std::pow(2.0, 2.5), 0.15 * std::pow(2.0, 2.5));
}

TEST(DifferentiateLog, BadLogsAreRefusedWithTheSampleNamed) {
  Eigen::VectorXd t(20);
  Eigen::MatrixXd q = Eigen::MatrixXd::Zero(20, 2);
  for (int k = 0; k < 20; ++k) t(k) = 0.01 * k;
  const auto error_of = [](const Eigen::VectorXd& t, const Eigen::MatrixXd& q, const DerivativeFilterOptions& o) {
    try {
      DifferentiateLog(t, q, o);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  DerivativeFilterOptions options;  // 10 Hz at 100 Hz sampling: fine
  EXPECT_EQ(error_of(t, q, options), "");
  Eigen::VectorXd back = t;
  back(7) = back(6);
  EXPECT_NE(error_of(back, q, options).find("sample 7: time"), std::string::npos) << error_of(back, q, options);
  Eigen::VectorXd uneven = t;
  uneven(7) += 0.002;
  EXPECT_NE(error_of(uneven, q, options).find("sample 7: interval"), std::string::npos);
  Eigen::MatrixXd nan = q;
  nan(3, 1) = std::nan("");
  EXPECT_NE(error_of(t, nan, options).find("sample 3: q2 is not finite"), std::string::npos);
  EXPECT_NE(error_of(t.head(5), q.topRows(5), options).find("5 samples, at least 8"), std::string::npos);
  options.cutoff = 60.0;
  EXPECT_NE(error_of(t, q, options).find("not below the Nyquist frequency"), std::string::npos);
}

}  // namespace filter_test
}  // namespace scaratune
