#include "scaratune/uncertainty/statistics.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

#include <Eigen/Dense>

namespace scaratune {

namespace {

double SortedQuantile(const std::vector<double>& sorted, double p) {
  const double h = (static_cast<double>(sorted.size()) - 1.0) * p;
  const std::size_t lo = static_cast<std::size_t>(std::floor(h));
  if (lo + 1 >= sorted.size()) return sorted.back();
  return sorted[lo] + (h - static_cast<double>(lo)) * (sorted[lo + 1] - sorted[lo]);
}

std::vector<double> Ranks(const std::vector<double>& v) {
  std::vector<std::size_t> order(v.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return v[a] < v[b]; });
  std::vector<double> rank(v.size());
  for (std::size_t i = 0; i < order.size();) {
    std::size_t j = i;
    while (j + 1 < order.size() && v[order[j + 1]] == v[order[i]]) ++j;
    const double mean_rank = 0.5 * static_cast<double>(i + j);
    for (std::size_t k = i; k <= j; ++k) rank[order[k]] = mean_rank;
    i = j + 1;
  }
  return rank;
}

double Pearson(const std::vector<double>& x, const std::vector<double>& y) {
  const double n = static_cast<double>(x.size());
  const double mx = std::accumulate(x.begin(), x.end(), 0.0) / n;
  const double my = std::accumulate(y.begin(), y.end(), 0.0) / n;
  double sxy = 0.0, sxx = 0.0, syy = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    sxy += (x[i] - mx) * (y[i] - my);
    sxx += (x[i] - mx) * (x[i] - mx);
    syy += (y[i] - my) * (y[i] - my);
  }
  return sxy / std::sqrt(sxx * syy);
}

bool Constant(const std::vector<double>& v) {
  return std::all_of(v.begin(), v.end(), [&](double a) { return a == v.front(); });
}

}  // namespace

double Quantile(std::vector<double> values, double p) {
  std::sort(values.begin(), values.end());
  return SortedQuantile(values, p);
}

SampleStatistics Summarize(std::vector<double> values) {
  SampleStatistics s;
  s.count = static_cast<long>(values.size());
  if (values.empty()) return s;
  std::sort(values.begin(), values.end());
  const double n = static_cast<double>(values.size());
  s.mean = std::accumulate(values.begin(), values.end(), 0.0) / n;
  double ss = 0.0;
  for (double v : values) ss += (v - s.mean) * (v - s.mean);
  s.std = values.size() > 1 ? std::sqrt(ss / (n - 1.0)) : 0.0;
  s.min = values.front();
  s.max = values.back();
  s.p5 = SortedQuantile(values, 0.05);
  s.p50 = SortedQuantile(values, 0.5);
  s.p95 = SortedQuantile(values, 0.95);
  return s;
}

double ConditionalValueAtRisk(const std::vector<double>& values, double q) {
  const double var = Quantile(values, q);
  if (q >= 1.0) return var;
  double tail = 0.0;
  for (double v : values) tail += std::max(0.0, v - var);
  return var + tail / ((1.0 - q) * static_cast<double>(values.size()));
}

double ReduceSamples(SampleStatistic statistic, double q, const std::vector<double>& values) {
  switch (statistic) {
    case SampleStatistic::kMean:
      return std::accumulate(values.begin(), values.end(), 0.0) / static_cast<double>(values.size());
    case SampleStatistic::kWorst:
      return *std::max_element(values.begin(), values.end());
    case SampleStatistic::kQuantile:
      return Quantile(values, q);
    case SampleStatistic::kCvar:
      return ConditionalValueAtRisk(values, q);
    case SampleStatistic::kFailureRate:
      break;
  }
  throw std::invalid_argument(std::string("ReduceSamples: ") + ToString(statistic) + " is not a statistic of values");
}

std::optional<double> Spearman(const std::vector<double>& x, const std::vector<double>& y) {
  if (x.size() < 3 || Constant(x) || Constant(y)) return std::nullopt;
  return Pearson(Ranks(x), Ranks(y));
}

std::vector<std::optional<double>> StandardizedRegression(const std::vector<std::vector<double>>& x,
                                                          const std::vector<double>& y) {
  const std::size_t n = y.size();
  const std::size_t d = x.empty() ? 0 : x[0].size();
  std::vector<std::optional<double>> out(d);
  if (n <= d + 1 || Constant(y)) return out;
  // Standardise, drop constant inputs, solve by column-pivoted QR.
  std::vector<std::size_t> used;
  std::vector<double> mean(d, 0.0), sd(d, 0.0);
  for (std::size_t k = 0; k < d; ++k) {
    for (std::size_t i = 0; i < n; ++i) mean[k] += x[i][k] / static_cast<double>(n);
    for (std::size_t i = 0; i < n; ++i) sd[k] += (x[i][k] - mean[k]) * (x[i][k] - mean[k]);
    sd[k] = std::sqrt(sd[k] / static_cast<double>(n - 1));
    if (sd[k] > 0.0) used.push_back(k);
  }
  double my = std::accumulate(y.begin(), y.end(), 0.0) / static_cast<double>(n), sy = 0.0;
  for (double v : y) sy += (v - my) * (v - my);
  sy = std::sqrt(sy / static_cast<double>(n - 1));
  Eigen::MatrixXd a(n, used.size());
  Eigen::VectorXd b(n);
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t c = 0; c < used.size(); ++c) a(i, c) = (x[i][used[c]] - mean[used[c]]) / sd[used[c]];
    b(i) = (y[i] - my) / sy;
  }
  const Eigen::VectorXd beta = a.colPivHouseholderQr().solve(b);
  for (std::size_t c = 0; c < used.size(); ++c) {
    if (std::isfinite(beta(c))) out[used[c]] = beta(c);
  }
  return out;
}

}  // namespace scaratune
