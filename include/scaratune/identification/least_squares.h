// Weighted least squares of the base parameters (base_parameters.h) from a
// log of (q, q̇, q̈, τ) samples (Gautier & Poignet, "Extended Kalman
// filtering and weighted least squares dynamic identification of robot",
// Control Engineering Practice 9, 2001, §3).
//
// The model: per sample s and joint j, τ_sj = Y_b(q_s, q̇_s, q̈_s)_j β + ε_sj
// with ε_sj independent, zero-mean, of variance σ_j² (one σ per joint: torque
// sensors or motor-current noise differ by joint). The torque of every known
// (not requested) standard parameter, at its value in the given chain, is
// subtracted from τ first. Rows are weighted by 1/σ_j:
//     β̂ = argmin Σ_s Σ_j ((τ_sj − Y_b,sj β) / σ_j)²,   Cov β̂ = (W_bᵀ Σ⁻¹ W_b)⁻¹,
// solved by Householder QR, not normal equations: each joint's N rows are
// compressed once, W_j = Q_j [R_j; 0], and every weighted fit is the QR of
// the small stack [R_j / σ_j] (n r rows, the same β, covariance and singular
// values as the N n rows); Cov = R⁻¹ R⁻ᵀ with R that stack's factor.
//
// Noise: NoiseModel::kGiven uses LeastSquaresOptions::sigma as the truth.
// kEstimated first fits with unit weights, then sets
//     σ_j² = ‖ρ_j‖² / (N − r / n)
// from joint j's residuals ρ_j (N samples, r base parameters, n joints; the
// r degrees of freedom shared out over the joints, so Σ_j ‖ρ_j‖²/σ_j² = N n − r
// as for one σ), and refits with those weights; `noise_passes` times in all.
// The standard errors are then asymptotic (σ estimated): intervals of
// ±1.96 se cover 95 % for N n ≫ r.
//
// What the standard errors assume, so what invalidates them: white noise on τ
// only. Noise on q passes through the derivative filter into every column of
// Y (errors in variables: β̂ is biased towards zero, by the noise-to-signal
// ratio of q̈ squared), and a τ filtered by a low-pass is no longer white (the
// covariance is then too small by about fs / (2 f_c); decimate to ~2 f_c
// first, as Gautier does). filter.h says how to choose the cut-off.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "scaratune/identification/base_parameters.h"
#include "scaratune/model/chain.h"
#include "scaratune/model/regressor.h"

namespace scaratune {

enum class NoiseModel { kGiven, kEstimated };
const char* ToString(NoiseModel model);  // "given", "estimated"
bool FromString(const std::string& text, NoiseModel* model);

// A log as one row per sample (N × n each): positions, rates, accelerations
// (filter.h derives the last two from q) and measured joint torques.
struct IdentificationSamples {
  Eigen::MatrixXd q, dq, ddq, tau;
};

struct LeastSquaresOptions {
  NoiseModel noise = NoiseModel::kEstimated;
  std::vector<double> sigma;  // kGiven: σ_j per joint, N·m or N, positive
  int noise_passes = 2;       // kEstimated: fits in all (the first unweighted), ≥ 2
  // A warning when the weighted base regressor's condition number exceeds this.
  double condition_warning = 1e6;

  // With `dof` joints: sigma of that length and positive for kGiven, passes ≥ 2.
  bool IsValid(int dof, std::string* error) const;
};

struct LeastSquaresResult {
  std::vector<std::string> names;  // the base parameters' combinations (BaseParameters::names)
  Eigen::VectorXd estimate;        // β̂, r
  Eigen::VectorXd standard_error;  // sqrt(diag Cov)
  Eigen::MatrixXd covariance;      // r × r
  Eigen::MatrixXd correlation;     // Cov_kl / (se_k se_l)
  Eigen::MatrixXd information;     // Cov⁻¹ = Rᵀ R (for physical_consistency.h)
  double condition_number = 0.0;   // of the weighted base regressor, σ_max / σ_min
  Eigen::VectorXd residual_rms;    // per joint, N·m or N, of τ − Y_b β̂
  Eigen::VectorXd sigma;           // per joint: given, or the last estimate
  int samples = 0;
  std::vector<std::string> warnings;  // requested parameters not identifiable alone; poor excitation
};

// Fits the base parameters to the samples. `chain` gives the structure and
// the values of the known parameters; `gravity` as in the regressor.
// Throws std::invalid_argument, naming the sample and column where it can:
// samples of different lengths or of another joint count, a non-finite value,
// fewer equations than base parameters (or, estimating σ, fewer samples
// than r / n + 1), a log that leaves a base parameter unexcited (a zero pivot).
LeastSquaresResult FitBaseParameters(const Chain& chain, const Eigen::Vector3d& gravity,
                                     const RegressorOptions& regressor, const BaseParameters& base,
                                     const IdentificationSamples& samples, const LeastSquaresOptions& options = {});

// Y_b of one sample (n × r), for predictions: τ̂ = BaseRegressor(...) β̂ plus the known torque.
Eigen::MatrixXd BaseRegressor(const Chain& chain, const Eigen::Vector3d& gravity, const RegressorOptions& regressor,
                              const BaseParameters& base, const Eigen::VectorXd& q, const Eigen::VectorXd& dq,
                              const Eigen::VectorXd& ddq);

}  // namespace scaratune
