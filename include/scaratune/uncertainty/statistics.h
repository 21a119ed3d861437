// Statistics of per-sample values (robustness reports, costs over an
// uncertainty set). Quantiles interpolate linearly between order statistics
// (Hyndman–Fan type 7, as R's and NumPy's default): for sorted x_(0..n−1),
//   Q(p) = x_(⌊h⌋) + (h − ⌊h⌋)(x_(⌊h⌋+1) − x_(⌊h⌋)),  h = (n − 1) p.
// CVaR_q is the mean of the upper tail beyond Q(q) in Rockafellar–Uryasev form,
//   CVaR_q = Q(q) + Σ max(0, x_i − Q(q)) / ((1 − q) n),
// which is the mean for q = 0 and tends to the maximum as q → 1.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "scaratune/study/tuning_options.h"  // SampleStatistic

namespace scaratune {

struct SampleStatistics {
  long count = 0;
  double mean = 0.0, std = 0.0;  // std with n − 1 (0 for one value)
  double min = 0.0, p5 = 0.0, p50 = 0.0, p95 = 0.0, max = 0.0;
};

// Empty values give count 0.
SampleStatistics Summarize(std::vector<double> values);
// Q(p) of values (not necessarily sorted, not empty), p in [0, 1].
double Quantile(std::vector<double> values, double p);
double ConditionalValueAtRisk(const std::vector<double>& values, double q);
// mean, worst (the maximum), Q(q) or CVaR_q of values (not empty);
// kFailureRate is not a statistic of values (the caller counts failures).
double ReduceSamples(SampleStatistic statistic, double q, const std::vector<double>& values);

// Spearman's rank correlation (ties take their mean rank); nullopt if either
// side is constant or there are fewer than 3 pairs.
std::optional<double> Spearman(const std::vector<double>& x, const std::vector<double>& y);

// Standardized regression coefficients of y on the columns of x (x[i] = the
// i-th sample's inputs): least squares y ≈ b0 + Σ b_k x_k, then
// src_k = b_k sd(x_k)/sd(y). nullopt for a constant input, and for all if y is
// constant or there are not more samples than inputs + 1.
std::vector<std::optional<double>> StandardizedRegression(const std::vector<std::vector<double>>& x,
                                                          const std::vector<double>& y);

}  // namespace scaratune
