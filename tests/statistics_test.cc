// Statistics of per-sample values (statistics.h) on hand-made samples whose
// order statistics are known by construction: the integers 0..18 and one
// outlier, 1000, given in a shuffled order. Every expected value below is
// worked out by hand from statistics.h's definitions (type-7 quantiles,
// Rockafellar–Uryasev CVaR), not with the project's sort; the outlier puts the
// mean (58.55) far from the median (9.5) and the worst value (1000) far from
// p95 (67.1), so a statistic that returns the other one fails.
#include "scaratune/uncertainty/statistics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <optional>
#include <stdexcept>
#include <vector>

namespace scaratune {
namespace statistics_test {

// 0..18 and 1000 (n = 20), not sorted.
const std::vector<double> kSample = {7, 1000, 3, 15, 0, 11, 18, 4, 9, 2, 13, 6, 17, 1, 10, 5, 16, 12, 8, 14};

// Sorted: x_(i) = i for i = 0..18, x_(19) = 1000; h = (n − 1) p = 19 p.
//  Q(0.05): h = 0.95  -> 0 + 0.95·(1 − 0)       = 0.95
//  Q(0.5):  h = 9.5   -> 9 + 0.5·(10 − 9)       = 9.5
//  Q(0.9):  h = 17.1  -> 17 + 0.1·(18 − 17)     = 17.1
//  Q(0.95): h = 18.05 -> 18 + 0.05·(1000 − 18)  = 67.1
//  mean = (0 + 1 + ... + 18 + 1000)/20 = (171 + 1000)/20 = 58.55
//  CVaR_0.9 = 17.1 + [(18 − 17.1) + (1000 − 17.1)]/(0.1·20) = 17.1 + 983.8/2 = 509.0
//  CVaR_0   = the mean; CVaR_1 = the maximum
//  std: Σ (x − 58.55)² = Σ_{0..18} (i − 58.55)² + (1000 − 58.55)²
//       = [Σ i² − 2·58.55·Σ i + 19·58.55²] + 941.45²
//       = [2109 − 20024.1 + 65133.9475] + 886328.1025 = 933546.95, so std = sqrt(933546.95/19)
constexpr double kTol = 1e-9;  // rounding of h = 19 p and of the interpolation

TEST(Statistics, QuantilesAreTheHandComputedType7Values) {
  EXPECT_NEAR(Quantile(kSample, 0.05), 0.95, kTol);
  EXPECT_NEAR(Quantile(kSample, 0.5), 9.5, kTol);
  EXPECT_NEAR(Quantile(kSample, 0.9), 17.1, kTol);
  EXPECT_NEAR(Quantile(kSample, 0.95), 67.1, kTol);
  EXPECT_EQ(Quantile(kSample, 0.0), 0.0);
  EXPECT_EQ(Quantile(kSample, 1.0), 1000.0);
  // At an order statistic exactly: h = 19·(6/19) = 6.
  EXPECT_NEAR(Quantile(kSample, 6.0 / 19.0), 6.0, kTol);
}

TEST(Statistics, SummaryTellsTheMedianFromTheMeanAndP95FromTheWorst) {
  const SampleStatistics s = Summarize(kSample);
  EXPECT_EQ(s.count, 20);
  EXPECT_NEAR(s.mean, 58.55, kTol);
  EXPECT_NEAR(s.std, std::sqrt(933546.95 / 19.0), 1e-9 * 221.7);
  EXPECT_EQ(s.min, 0.0);
  EXPECT_EQ(s.max, 1000.0);
  EXPECT_NEAR(s.p5, 0.95, kTol);
  EXPECT_NEAR(s.p50, 9.5, kTol);
  EXPECT_NEAR(s.p95, 67.1, kTol);
  // One value: std 0, every quantile the value; none: count 0.
  const SampleStatistics one = Summarize({4.25});
  EXPECT_EQ(one.std, 0.0);
  EXPECT_EQ(one.p5, 4.25);
  EXPECT_EQ(one.p95, 4.25);
  EXPECT_EQ(Summarize({}).count, 0);
}

TEST(Statistics, CvarIsTheHandComputedTailMean) {
  EXPECT_NEAR(ConditionalValueAtRisk(kSample, 0.9), 509.0, kTol);
  EXPECT_NEAR(ConditionalValueAtRisk(kSample, 0.0), 58.55, kTol);
  EXPECT_EQ(ConditionalValueAtRisk(kSample, 1.0), 1000.0);
  // q = 0.5: Q = 9.5; tail Σ (x − 9.5)⁺ = (0.5 + 1.5 + ... + 8.5) + 990.5 = 40.5 + 990.5 = 1031;
  // CVaR = 9.5 + 1031/(0.5·20) = 112.6.
  EXPECT_NEAR(ConditionalValueAtRisk(kSample, 0.5), 112.6, kTol);
}

TEST(Statistics, ReduceSamplesGivesEachStatisticByName) {
  EXPECT_NEAR(ReduceSamples(SampleStatistic::kMean, 0.0, kSample), 58.55, kTol);
  EXPECT_EQ(ReduceSamples(SampleStatistic::kWorst, 0.0, kSample), 1000.0);
  EXPECT_NEAR(ReduceSamples(SampleStatistic::kQuantile, 0.95, kSample), 67.1, kTol);
  EXPECT_NEAR(ReduceSamples(SampleStatistic::kQuantile, 0.5, kSample), 9.5, kTol);
  EXPECT_NEAR(ReduceSamples(SampleStatistic::kCvar, 0.9, kSample), 509.0, kTol);
  EXPECT_THROW(ReduceSamples(SampleStatistic::kFailureRate, 0.0, kSample), std::invalid_argument);
}

// Spearman on hand-made ranks: y = x³ is monotone (1), y reversed (−1); with one
// tie the mean rank: x = (1, 2, 3, 4), y = (1, 2, 2, 3) has ranks (0, 1, 2, 3)
// and (0, 1.5, 1.5, 3): Pearson of those is 4.5/sqrt(5·4.5) = 0.9486832980505138.
TEST(Statistics, SpearmanOnHandRankedPairs) {
  EXPECT_NEAR(*Spearman({1, 2, 3, 4, 5}, {1, 8, 27, 64, 125}), 1.0, 1e-15);
  EXPECT_NEAR(*Spearman({1, 2, 3, 4, 5}, {5, 4, 3, 2, 1}), -1.0, 1e-15);
  EXPECT_NEAR(*Spearman({1, 2, 3, 4}, {1, 2, 2, 3}), 4.5 / std::sqrt(5.0 * 4.5), 1e-15);
  EXPECT_FALSE(Spearman({1, 2, 3}, {2, 2, 2}));
  EXPECT_FALSE(Spearman({1, 2}, {1, 2}));
}

// y = 2 x1 − x2 exactly, x1 and x2 uncorrelated by construction (±1 patterns):
// b = (2, −1), sd(x1) = sd(x2) = s, sd(y) = sqrt(5) s, so src = (2, −1)/sqrt(5).
TEST(Statistics, StandardizedRegressionOfAnExactLinearModel) {
  const std::vector<std::vector<double>> x = {{1, 1}, {1, -1}, {-1, 1}, {-1, -1}, {1, 1}, {1, -1}, {-1, 1}, {-1, -1}};
  std::vector<double> y;
  for (const auto& xi : x) y.push_back(3.0 + 2.0 * xi[0] - xi[1]);
  const std::vector<std::optional<double>> src = StandardizedRegression(x, y);
  ASSERT_EQ(src.size(), 2u);
  EXPECT_NEAR(*src[0], 2.0 / std::sqrt(5.0), 1e-12);
  EXPECT_NEAR(*src[1], -1.0 / std::sqrt(5.0), 1e-12);
}

}  // namespace statistics_test
}  // namespace scaratune
