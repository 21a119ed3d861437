// Joint rates and accelerations from logged positions: a zero-phase low-pass
// (a Butterworth filter run forward, then backward) and central differences.
//
// The filter: a digital Butterworth low-pass of order N (bilinear transform,
// cut-off pre-warped, as cascaded second-order sections), run over the signal
// forward and then backward. The two passes cancel each other's phase, so the
// filtered q is not delayed against τ (a delay of a one-way filter would put
// q̈ out of step with τ and bias every parameter), and its magnitude is
//     |H(f)|² = 1 / (1 + (tan(π f / fs) / tan(π f_c / fs))^(2N)),
// ½ at f_c (−6 dB), falling at 12 N dB per octave above it. Edges: the
// signal is extended at each end by its point reflection ("odd" extension,
// which continues value and slope) over `pad` samples, and each section starts
// from its steady state at the first value (scipy.signal.sosfiltfilt's
// method: with the same padding the two agree to 1e-12 relative, orders 3
// and 4 at 10 Hz of 1 kHz, checked once outside the suite, which has no
// scipy); the odd extension turns the curvature's sign at each end, and
// that jump's transient reaches 3 N fs / (2 f_c) samples into the log
// (`edge_samples`: there q̈'s error has fallen to the interior's; at a third
// of it, it is still 2e-3 of q̈'s scale), so drop them from a fit.
// Derivatives: of the filtered q, q̇_k = (q_{k+1} − q_{k−1}) / 2h and
// q̈_k = (q_{k+1} − 2 q_k + q_{k−1}) / h², second order one-sided at the ends.
//
// Effect on the estimate (choosing f_c): a component of the motion at f is
// scaled by |H(f)|² in q, q̇ and q̈ alike, so τ = Y π sees q̈ too small by
// 1 − |H|² ≈ (f/f_c)^(2N): for N = 4 at f = f_c / 2 that is 0.4 %, at f_c / 4
// 1.5e-5. Central differences add (2π f h)² / 6 (q̇) and / 12 (q̈). So put
// f_c at 4–5 times the excitation's highest frequency (the Fourier
// trajectories of Swevers et al. stay below a few Hz). The noise of q passes
// into q̈ amplified by (2π f)², so the cut-off also bounds the noise in Y:
// halving f_c divides q̈'s noise by about 2^2.5 ≈ 5.7 (white noise, its power
// ∝ ∫ f⁴ |H|² df ∝ f_c⁵). What noise remains in Y biases the least-squares
// estimate towards zero (errors in variables); least_squares.h states what its
// standard errors assume. Filter τ with the same filter only if the fit's
// rows are then decimated to about 2 f_c: filtered noise is not white.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace scaratune {

struct DerivativeFilterOptions {
  double cutoff = 10.0;  // f_c, Hz
  int order = 4;         // N of the Butterworth filter (each pass), 1..8
  // The sampling intervals may differ from their mean by this fraction.
  double uniform_tolerance = 1e-6;

  // cut-off positive and below the Nyquist frequency of `sample_rate` (Hz;
  // 0 skips that check), order within 1..8, tolerance in [0, 0.5).
  bool IsValid(double sample_rate, std::string* error) const;
};

// One second-order section: y = (b0 + b1 z⁻¹ + b2 z⁻²) / (1 + a1 z⁻¹ + a2 z⁻²) x.
struct FilterSection {
  double b0 = 1, b1 = 0, b2 = 0, a1 = 0, a2 = 0;
};

// The Butterworth low-pass as sections, each of unit gain at f = 0 (a first-
// order one, b2 = a2 = 0, last for an odd order). Throws std::invalid_argument
// on an order outside 1..8 or a cut-off outside (0, fs/2).
std::vector<FilterSection> ButterworthLowPass(int order, double cutoff, double sample_rate);

// The forward–backward filter over each column of x (N samples × signals),
// with odd extension of `pad` samples (0: scipy's default, 3 (2 s + 1) for s
// sections, less 3 for an odd order; at most N − 1). Throws std::invalid_argument on fewer than 2 samples.
Eigen::MatrixXd ZeroPhaseLowPass(const Eigen::MatrixXd& x, double sample_rate, const DerivativeFilterOptions& options,
                                 int pad = 0);

struct FilteredLog {
  Eigen::MatrixXd q, dq, ddq;  // N × n: filtered positions and their derivatives
  double sample_rate = 0.0;    // Hz, 1 / mean interval
  int edge_samples = 0;        // to drop at each end: ceil(3 N fs / (2 f_c)), N the order (the transient)
};

// q (N × n) sampled at times t (N, increasing, uniform within
// uniform_tolerance): filtered q, q̇, q̈. Throws std::invalid_argument naming
// the sample: fewer than 8 samples, a time that does not increase, a
// non-uniform interval, a non-finite value, invalid options.
FilteredLog DifferentiateLog(const Eigen::VectorXd& t, const Eigen::MatrixXd& q,
                             const DerivativeFilterOptions& options = {});

}  // namespace scaratune
