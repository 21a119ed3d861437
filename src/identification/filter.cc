#include "scaratune/identification/filter.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace scaratune {

namespace filter_internal {

// Runs the sections over x in place, each from its steady state at x(0)'s level
// (unit gain at f = 0 per section, so every section starts at the same level).
void RunSections(const std::vector<FilterSection>& sections, Eigen::VectorXd* x) {
  const double level = (*x)(0);
  for (const FilterSection& s : sections) {
    // Transposed direct form II: y = b0 x + z1, z1' = b1 x − a1 y + z2, z2' = b2 x − a2 y.
    double z2 = (s.b2 - s.a2) * level;
    double z1 = (s.b1 - s.a1) * level + z2;
    for (Eigen::Index k = 0; k < x->size(); ++k) {
      const double in = (*x)(k);
      const double out = s.b0 * in + z1;
      z1 = s.b1 * in - s.a1 * out + z2;
      z2 = s.b2 * in - s.a2 * out;
      (*x)(k) = out;
    }
  }
}

// Forward, backward, over the odd extension (scipy.signal.sosfiltfilt).
Eigen::VectorXd FilterForwardBackward(const std::vector<FilterSection>& sections, const Eigen::VectorXd& x, int pad) {
  const Eigen::Index N = x.size();
  Eigen::VectorXd ext(N + 2 * pad);
  for (int k = 0; k < pad; ++k) {
    ext(k) = 2.0 * x(0) - x(pad - k);
    ext(N + pad + k) = 2.0 * x(N - 1) - x(N - 2 - k);
  }
  ext.segment(pad, N) = x;
  RunSections(sections, &ext);
  ext.reverseInPlace();
  RunSections(sections, &ext);
  ext.reverseInPlace();
  return ext.segment(pad, N);
}

}  // namespace filter_internal

bool DerivativeFilterOptions::IsValid(double sample_rate, std::string* error) const {
  if (!(cutoff > 0.0) || !std::isfinite(cutoff)) {
    *error = "cutoff must be a positive number of Hz";
    return false;
  }
  if (sample_rate > 0.0 && !(cutoff < 0.5 * sample_rate)) {
    *error = "cutoff " + std::to_string(cutoff) + " Hz is not below the Nyquist frequency " +
             std::to_string(0.5 * sample_rate) + " Hz of the log";
    return false;
  }
  if (order < 1 || order > 8) {
    *error = "order must be 1 to 8";
    return false;
  }
  if (!(uniform_tolerance >= 0.0) || !(uniform_tolerance < 0.5)) {
    *error = "uniform_tolerance must lie in [0, 0.5)";
    return false;
  }
  return true;
}

std::vector<FilterSection> ButterworthLowPass(int order, double cutoff, double sample_rate) {
  if (order < 1 || order > 8) throw std::invalid_argument("ButterworthLowPass: order must be 1 to 8");
  if (!(cutoff > 0.0) || !(cutoff < 0.5 * sample_rate)) {
    throw std::invalid_argument("ButterworthLowPass: the cut-off must lie between 0 and half the sample rate");
  }
  // Bilinear transform s = (1/K)(1 − z⁻¹)/(1 + z⁻¹) of the normalised prototype,
  // K = tan(π f_c / fs) pre-warping the cut-off; pole pair k at angle (2k − 1) π / 2N.
  const double K = std::tan(M_PI * cutoff / sample_rate);
  std::vector<FilterSection> sections;
  for (int k = 1; k <= order / 2; ++k) {
    const double a = 2.0 * std::sin((2 * k - 1) * M_PI / (2.0 * order));  // s² + a s + 1
    const double D = 1.0 + a * K + K * K;
    FilterSection s;
    s.b0 = K * K / D;
    s.b1 = 2.0 * K * K / D;
    s.b2 = K * K / D;
    s.a1 = 2.0 * (K * K - 1.0) / D;
    s.a2 = (1.0 - a * K + K * K) / D;
    sections.push_back(s);
  }
  if (order % 2 == 1) {  // s + 1
    FilterSection s;
    s.b0 = K / (1.0 + K);
    s.b1 = K / (1.0 + K);
    s.a1 = (K - 1.0) / (K + 1.0);
    sections.push_back(s);
  }
  return sections;
}

Eigen::MatrixXd ZeroPhaseLowPass(const Eigen::MatrixXd& x, double sample_rate, const DerivativeFilterOptions& options,
                                 int pad) {
  std::string error;
  if (!options.IsValid(sample_rate, &error)) throw std::invalid_argument("ZeroPhaseLowPass: " + error);
  if (x.rows() < 2) throw std::invalid_argument("ZeroPhaseLowPass: fewer than 2 samples");
  const std::vector<FilterSection> sections = ButterworthLowPass(options.order, options.cutoff, sample_rate);
  // scipy's padlen: 3 (2 sections + 1), less one per first-order section.
  const int default_pad = 3 * (2 * static_cast<int>(sections.size()) + 1 - options.order % 2);
  pad = std::min<int>(static_cast<int>(x.rows()) - 1, pad > 0 ? pad : default_pad);
  Eigen::MatrixXd y(x.rows(), x.cols());
  for (Eigen::Index c = 0; c < x.cols(); ++c)
    y.col(c) = filter_internal::FilterForwardBackward(sections, x.col(c), pad);
  return y;
}

FilteredLog DifferentiateLog(const Eigen::VectorXd& t, const Eigen::MatrixXd& q,
                             const DerivativeFilterOptions& options) {
  const Eigen::Index N = t.size();
  // Step 1: the times, increasing and uniform; the positions, finite.
  if (N < 8) throw std::invalid_argument("DifferentiateLog: " + std::to_string(N) + " samples, at least 8 needed");
  if (q.rows() != N) {
    throw std::invalid_argument("DifferentiateLog: " + std::to_string(q.rows()) + " positions for " +
                                std::to_string(N) + " times");
  }
  for (Eigen::Index k = 0; k < N; ++k) {
    if (!std::isfinite(t(k)))
      throw std::invalid_argument("DifferentiateLog: sample " + std::to_string(k) + ": t is not finite");
    for (Eigen::Index j = 0; j < q.cols(); ++j) {
      if (!std::isfinite(q(k, j))) {
        throw std::invalid_argument("DifferentiateLog: sample " + std::to_string(k) + ": q" + std::to_string(j + 1) +
                                    " is not finite");
      }
    }
    if (k > 0 && !(t(k) > t(k - 1))) {
      throw std::invalid_argument("DifferentiateLog: sample " + std::to_string(k) + ": time " + std::to_string(t(k)) +
                                  " s does not increase");
    }
  }
  const double h = (t(N - 1) - t(0)) / static_cast<double>(N - 1);
  for (Eigen::Index k = 1; k < N; ++k) {
    if (std::abs(t(k) - t(k - 1) - h) > options.uniform_tolerance * h) {
      throw std::invalid_argument("DifferentiateLog: sample " + std::to_string(k) + ": interval " +
                                  std::to_string(t(k) - t(k - 1)) + " s differs from the mean " + std::to_string(h) +
                                  " s (the filter needs uniform sampling)");
    }
  }
  std::string error;
  if (!options.IsValid(1.0 / h, &error)) throw std::invalid_argument("DifferentiateLog: " + error);
  // Step 2: the zero-phase low-pass, with the transient's length as the padding.
  FilteredLog out;
  out.sample_rate = 1.0 / h;
  out.edge_samples = static_cast<int>(std::ceil(3.0 * options.order * out.sample_rate / (2.0 * options.cutoff)));
  out.q = ZeroPhaseLowPass(q, out.sample_rate, options, out.edge_samples);
  // Step 3: central differences, second-order one-sided at the ends.
  const Eigen::MatrixXd& y = out.q;
  out.dq.resize(N, q.cols());
  out.ddq.resize(N, q.cols());
  out.dq.middleRows(1, N - 2) = (y.bottomRows(N - 2) - y.topRows(N - 2)) / (2.0 * h);
  out.ddq.middleRows(1, N - 2) = (y.bottomRows(N - 2) - 2.0 * y.middleRows(1, N - 2) + y.topRows(N - 2)) / (h * h);
  out.dq.row(0) = (-3.0 * y.row(0) + 4.0 * y.row(1) - y.row(2)) / (2.0 * h);
  out.dq.row(N - 1) = (3.0 * y.row(N - 1) - 4.0 * y.row(N - 2) + y.row(N - 3)) / (2.0 * h);
  out.ddq.row(0) = (2.0 * y.row(0) - 5.0 * y.row(1) + 4.0 * y.row(2) - y.row(3)) / (h * h);
  out.ddq.row(N - 1) = (2.0 * y.row(N - 1) - 5.0 * y.row(N - 2) + 4.0 * y.row(N - 3) - y.row(N - 4)) / (h * h);
  return out;
}

}  // namespace scaratune
