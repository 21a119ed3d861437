#include "scaratune/study/distributions.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace scaratune {

namespace {
constexpr double kSqrt2 = 1.4142135623730951;
constexpr double kSqrt2Pi = 2.5066282746310002;

double Quantile(const UncertainParameter& p, double prob) {
  switch (p.distribution) {
    case Distribution::kUniform:
      return p.a + prob * (p.b - p.a);
    case Distribution::kNormal:
      return p.b == 0.0 ? p.a : p.a + p.b * NormalQuantile(prob);
    case Distribution::kLognormal:
      return std::exp(p.b == 0.0 ? p.a : p.a + p.b * NormalQuantile(prob));
  }
  return p.a;
}
}  // namespace

double NormalCdf(double z) { return 0.5 * std::erfc(-z / kSqrt2); }

double NormalQuantile(double p) {
  if (!(p > 0.0)) return -std::numeric_limits<double>::infinity();
  if (!(p < 1.0)) return std::numeric_limits<double>::infinity();
  static const double a[] = {-3.969683028665376e+01, 2.209460984245205e+02, -2.759285104469687e+02,
                             1.383577518672690e+02,  -3.066479806614716e+01, 2.506628277459239e+00};
  static const double b[] = {-5.447609879822406e+01, 1.615858368580409e+02, -1.556989798598866e+02,
                             6.680131188771972e+01, -1.328068155288572e+01};
  static const double c[] = {-7.784894002430293e-03, -3.223964580411365e-01, -2.400758277161838e+00,
                             -2.549732539343734e+00, 4.374664141464968e+00,  2.938163982698783e+00};
  static const double d[] = {7.784695709041462e-03, 3.224671290700398e-01, 2.445134137142996e+00,
                             3.754408661907416e+00};
  constexpr double p_low = 0.02425;
  double x;
  if (p < p_low) {
    const double q = std::sqrt(-2.0 * std::log(p));
    x = (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1.0);
  } else if (p <= 1.0 - p_low) {
    const double q = p - 0.5, r = q * q;
    x = (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q /
        (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1.0);
  } else {
    const double q = std::sqrt(-2.0 * std::log1p(-p));
    x = -(((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1.0);
  }
  // Halley step on Φ(x) − p; the upper tail through the complement keeps digits.
  const double e = x > 0.0 ? (1.0 - p) - 0.5 * std::erfc(x / kSqrt2) : 0.5 * std::erfc(-x / kSqrt2) - p;
  const double u = e * kSqrt2Pi * std::exp(0.5 * x * x);
  return x - u / (1.0 + 0.5 * x * u);
}

double ParameterCdf(const UncertainParameter& p, double x) {
  switch (p.distribution) {
    case Distribution::kUniform:
      return std::clamp((x - p.a) / (p.b - p.a), 0.0, 1.0);
    case Distribution::kNormal:
      if (p.b == 0.0) return x < p.a ? 0.0 : 1.0;
      return NormalCdf((x - p.a) / p.b);
    case Distribution::kLognormal:
      if (!(x > 0.0)) return 0.0;
      if (p.b == 0.0) return std::log(x) < p.a ? 0.0 : 1.0;
      return NormalCdf((std::log(x) - p.a) / p.b);
  }
  return 0.0;
}

double TruncationMass(const UncertainParameter& p) {
  const double lo = p.lower ? ParameterCdf(p, *p.lower) : 0.0;
  const double hi = p.upper ? ParameterCdf(p, *p.upper) : 1.0;
  return hi - lo;
}

double ParameterValue(const UncertainParameter& p, double u) {
  const double lo = p.lower ? ParameterCdf(p, *p.lower) : 0.0;
  const double hi = p.upper ? ParameterCdf(p, *p.upper) : 1.0;
  double v = Quantile(p, lo + u * (hi - lo));
  // Rounding may step just outside the truncation interval.
  if (p.lower) v = std::max(v, *p.lower);
  if (p.upper) v = std::min(v, *p.upper);
  return v;
}

}  // namespace scaratune
