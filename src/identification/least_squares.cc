#include "scaratune/identification/least_squares.h"

#include <Eigen/QR>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <vector>

namespace scaratune {

const char* ToString(NoiseModel model) { return model == NoiseModel::kGiven ? "given" : "estimated"; }

bool FromString(const std::string& text, NoiseModel* model) {
  if (text == "given") {
    *model = NoiseModel::kGiven;
  } else if (text == "estimated") {
    *model = NoiseModel::kEstimated;
  } else {
    return false;
  }
  return true;
}

bool LeastSquaresOptions::IsValid(int dof, std::string* error) const {
  if (noise == NoiseModel::kGiven) {
    if (static_cast<int>(sigma.size()) != dof) {
      *error = "sigma has " + std::to_string(sigma.size()) + " entries for " + std::to_string(dof) + " joints";
      return false;
    }
    for (std::size_t j = 0; j < sigma.size(); ++j) {
      if (!(sigma[j] > 0.0) || !std::isfinite(sigma[j])) {
        *error = "sigma/" + std::to_string(j) + " must be positive and finite";
        return false;
      }
    }
  }
  if (noise == NoiseModel::kEstimated && noise_passes < 2) {
    *error = "noise_passes must be at least 2 (an unweighted fit, then a weighted one)";
    return false;
  }
  if (!(condition_warning > 1.0)) {
    *error = "condition_warning must exceed 1";
    return false;
  }
  return true;
}

namespace least_squares_internal {

// The log's shape and values: N × n matrices, all finite.
void CheckSamples(const IdentificationSamples& samples, int n) {
  const std::pair<const char*, const Eigen::MatrixXd*> columns[] = {
      {"q", &samples.q}, {"dq", &samples.dq}, {"ddq", &samples.ddq}, {"tau", &samples.tau}};
  const Eigen::Index N = samples.q.rows();
  for (const auto& [name, m] : columns) {
    if (m->cols() != n) {
      throw std::invalid_argument(std::string("FitBaseParameters: ") + name + " has " + std::to_string(m->cols()) +
                                  " columns for a robot of " + std::to_string(n) + " joints");
    }
    if (m->rows() != N) {
      throw std::invalid_argument(std::string("FitBaseParameters: ") + name + " has " + std::to_string(m->rows()) +
                                  " samples, q has " + std::to_string(N));
    }
    for (Eigen::Index s = 0; s < N; ++s) {
      for (int j = 0; j < n; ++j) {
        if (!std::isfinite((*m)(s, j))) {
          throw std::invalid_argument(std::string("FitBaseParameters: sample ") + std::to_string(s) + ": " + name +
                                      std::to_string(j + 1) + " is not finite");
        }
      }
    }
  }
}

// One sample's full regressor, fixed-size up to 7 joints.
void SampleRegressor(const Chain& chain, const Eigen::Vector3d& gravity, const RegressorOptions& regressor,
                     const Eigen::VectorXd& q, const Eigen::VectorXd& dq, const Eigen::VectorXd& ddq,
                     Eigen::MatrixXd* Y) {
  if (chain.dof() <= kMaxFixedDof) {
    RegressorMatrix<double> fixed(chain.dof(), Y->cols());
    JointTorqueRegressor<double, kMaxFixedDof>(chain, q, dq, ddq, gravity, regressor, &fixed);
    *Y = fixed;
  } else {
    JointTorqueRegressor<double, Eigen::Dynamic>(chain, q, dq, ddq, gravity, regressor, Y);
  }
}

// Joint j's equations, QR-compressed: W_j = Q_j [R_j; 0] (W_j: N × r, the base
// regressor's row j at every sample), c_j = (Q_jᵀ y_j)(0:k), and the part of y_j
// no β reaches, |(Q_jᵀ y_j)(k:N)|². Weights are per joint, so every weighted
// problem is the small stack [R_j / σ_j] β ≈ [c_j / σ_j] (n k × r rows, the same
// β, covariance and singular values as the N n rows), and joint j's residual is
// |c_j − R_j β|² + outside_j.
struct JointEquations {
  Eigen::MatrixXd R;  // k × r, k = min(N, r)
  Eigen::VectorXd c;  // k
  double outside = 0.0;
};

// The compressed equations of every joint, y = τ − (the known parameters' torque).
std::vector<JointEquations> CompressedProblem(const Chain& chain, const Eigen::Vector3d& gravity,
                                              const RegressorOptions& regressor, const BaseParameters& base,
                                              const IdentificationSamples& samples) {
  const int n = chain.dof();
  const int p = StandardParameterCount(n, regressor);
  const Eigen::Index N = samples.q.rows();
  const int r = base.rank();
  // Step 1: per joint, W_j and y_j; the known parameters at the chain's values.
  Eigen::VectorXd known = ChainParameters(chain, regressor);
  for (int k : base.unknowns) known(k) = 0.0;
  std::vector<Eigen::MatrixXd> W(static_cast<std::size_t>(n), Eigen::MatrixXd(N, r));
  Eigen::MatrixXd y(N, n);
  Eigen::MatrixXd Y(n, p);
  for (Eigen::Index s = 0; s < N; ++s) {
    SampleRegressor(chain, gravity, regressor, samples.q.row(s).transpose(), samples.dq.row(s).transpose(),
                    samples.ddq.row(s).transpose(), &Y);
    for (int j = 0; j < n; ++j) {
      for (int k = 0; k < r; ++k)
        W[static_cast<std::size_t>(j)](s, k) = Y(j, base.independent[static_cast<std::size_t>(k)]);
    }
    y.row(s) = samples.tau.row(s) - (Y * known).transpose();
  }
  // Step 2: each joint's QR.
  const Eigen::Index k = std::min<Eigen::Index>(N, r);
  std::vector<JointEquations> out(static_cast<std::size_t>(n));
  for (int j = 0; j < n; ++j) {
    const Eigen::HouseholderQR<Eigen::MatrixXd> qr(W[static_cast<std::size_t>(j)]);
    const Eigen::VectorXd Qty = qr.householderQ().transpose() * y.col(j);
    JointEquations& e = out[static_cast<std::size_t>(j)];
    e.R = qr.matrixQR().topRows(k).triangularView<Eigen::Upper>();
    e.c = Qty.head(k);
    e.outside = Qty.tail(N - k).squaredNorm();
  }
  return out;
}

struct WeightedFit {
  Eigen::VectorXd beta;
  Eigen::MatrixXd R;  // r × r, of the weighted regressor
};

// β minimising Σ_j |(c_j − R_j β) / σ_j|², by Householder QR; throws on a zero pivot.
WeightedFit SolveWeighted(const std::vector<JointEquations>& joints, const Eigen::VectorXd& sigma,
                          const BaseParameters& base) {
  const Eigen::Index k = joints[0].R.rows(), r = joints[0].R.cols();
  const Eigen::Index n = static_cast<Eigen::Index>(joints.size());
  Eigen::MatrixXd A(n * k, r);
  Eigen::VectorXd b(n * k);
  for (Eigen::Index j = 0; j < n; ++j) {
    A.middleRows(j * k, k) = joints[static_cast<std::size_t>(j)].R / sigma(j);
    b.segment(j * k, k) = joints[static_cast<std::size_t>(j)].c / sigma(j);
  }
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(A);
  WeightedFit fit;
  fit.R = qr.matrixQR().topLeftCorner(r, r).triangularView<Eigen::Upper>();
  const double largest = fit.R.diagonal().cwiseAbs().maxCoeff();
  for (Eigen::Index c = 0; c < r; ++c) {
    if (!(std::abs(fit.R(c, c)) > 1e-13 * largest)) {
      throw std::invalid_argument("FitBaseParameters: the log does not excite the base parameter '" +
                                  base.names[static_cast<std::size_t>(c)] +
                                  "' apart from the others (a zero pivot of the weighted regressor)");
    }
  }
  const Eigen::VectorXd Qtb = (qr.householderQ().transpose() * b).head(r);
  fit.beta = fit.R.triangularView<Eigen::Upper>().solve(Qtb);
  return fit;
}

// |ρ_j|² per joint at β.
Eigen::VectorXd ResidualSquares(const std::vector<JointEquations>& joints, const Eigen::VectorXd& beta) {
  Eigen::VectorXd out(static_cast<Eigen::Index>(joints.size()));
  for (std::size_t j = 0; j < joints.size(); ++j) {
    out(static_cast<Eigen::Index>(j)) = (joints[j].c - joints[j].R * beta).squaredNorm() + joints[j].outside;
  }
  return out;
}

// σ_j² = |ρ_j|² / (N − r / n), see the header.
Eigen::VectorXd NoiseFromResiduals(const Eigen::VectorXd& squares, Eigen::Index N, int r) {
  const double n = static_cast<double>(squares.size());
  Eigen::VectorXd sigma = (squares / (static_cast<double>(N) - r / n)).cwiseSqrt();
  // A joint fitted exactly (noise-free synthetic data) keeps a tiny positive weight.
  for (Eigen::Index j = 0; j < sigma.size(); ++j) {
    if (!(sigma(j) > 0.0)) sigma(j) = std::numeric_limits<double>::min();
  }
  return sigma;
}

}  // namespace least_squares_internal

Eigen::MatrixXd BaseRegressor(const Chain& chain, const Eigen::Vector3d& gravity, const RegressorOptions& regressor,
                              const BaseParameters& base, const Eigen::VectorXd& q, const Eigen::VectorXd& dq,
                              const Eigen::VectorXd& ddq) {
  Eigen::MatrixXd Y(chain.dof(), StandardParameterCount(chain.dof(), regressor));
  least_squares_internal::SampleRegressor(chain, gravity, regressor, q, dq, ddq, &Y);
  Eigen::MatrixXd Yb(chain.dof(), base.rank());
  for (int k = 0; k < base.rank(); ++k) Yb.col(k) = Y.col(base.independent[static_cast<std::size_t>(k)]);
  return Yb;
}

LeastSquaresResult FitBaseParameters(const Chain& chain, const Eigen::Vector3d& gravity,
                                     const RegressorOptions& regressor, const BaseParameters& base,
                                     const IdentificationSamples& samples, const LeastSquaresOptions& options) {
  const int n = chain.dof();
  const int r = base.rank();
  std::string error;
  if (!regressor.IsValid(&error) || !options.IsValid(n, &error))
    throw std::invalid_argument("FitBaseParameters: " + error);
  if (static_cast<int>(base.standard_names.size()) != StandardParameterCount(n, regressor)) {
    throw std::invalid_argument("FitBaseParameters: the base parameters are of another chain or friction model");
  }
  // Step 1: the log.
  least_squares_internal::CheckSamples(samples, n);
  const Eigen::Index N = samples.q.rows();
  const double needed =
      options.noise == NoiseModel::kEstimated ? static_cast<double>(r) / n + 1.0 : static_cast<double>(r) / n;
  if (static_cast<double>(N) < needed) {
    throw std::invalid_argument("FitBaseParameters: " + std::to_string(N) + " samples of " + std::to_string(n) +
                                " joints for " + std::to_string(r) + " base parameters (at least " +
                                std::to_string(static_cast<long>(std::ceil(needed))) + " samples)");
  }
  // Step 2: the base regressor, joint by joint, QR-compressed.
  const std::vector<least_squares_internal::JointEquations> joints =
      least_squares_internal::CompressedProblem(chain, gravity, regressor, base, samples);
  // Step 3: the weighted fit, with σ given or re-estimated between passes.
  Eigen::VectorXd sigma = options.noise == NoiseModel::kGiven
                              ? Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(options.sigma.data(), n))
                              : Eigen::VectorXd::Ones(n);
  least_squares_internal::WeightedFit fit = least_squares_internal::SolveWeighted(joints, sigma, base);
  for (int pass = 1; options.noise == NoiseModel::kEstimated && pass < options.noise_passes; ++pass) {
    sigma = least_squares_internal::NoiseFromResiduals(least_squares_internal::ResidualSquares(joints, fit.beta), N, r);
    fit = least_squares_internal::SolveWeighted(joints, sigma, base);
  }
  // Step 4: the statistics of the estimate.
  LeastSquaresResult out;
  out.names = base.names;
  out.samples = static_cast<int>(N);
  out.estimate = fit.beta;
  out.sigma = sigma;
  const Eigen::MatrixXd Rinv = fit.R.triangularView<Eigen::Upper>().solve(Eigen::MatrixXd::Identity(r, r));
  out.covariance = Rinv * Rinv.transpose();
  out.information = fit.R.transpose() * fit.R;
  out.standard_error = out.covariance.diagonal().cwiseSqrt();
  out.correlation = out.covariance.array() / (out.standard_error * out.standard_error.transpose()).array();
  const Eigen::VectorXd singular = Eigen::JacobiSVD<Eigen::MatrixXd>(fit.R).singularValues();
  out.condition_number = singular(0) / singular(r - 1);
  out.residual_rms = (least_squares_internal::ResidualSquares(joints, fit.beta) / static_cast<double>(N)).cwiseSqrt();
  // Step 5: warnings.
  out.warnings = base.Warnings();
  if (out.condition_number > options.condition_warning) {
    char text[160];
    std::snprintf(text, sizeof text,
                  "the log excites the base parameters poorly: the weighted regressor's condition number is %.3g",
                  out.condition_number);
    out.warnings.push_back(text);
  }
  return out;
}

}  // namespace scaratune
