#include "scaratune/identification/base_parameters.h"

#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <stdexcept>

namespace scaratune {

namespace base_parameters_internal {

// Uniform in [lo, hi] from the generator's raw 32-bit output (std::uniform_real_distribution
// is not the same sequence on every standard library; mt19937 is).
double UniformIn(std::mt19937& rng, double lo, double hi) {
  const double u = (static_cast<double>(rng()) + 0.5) / 4294967296.0;
  return lo + (hi - lo) * u;
}

std::pair<double, double> PositionRange(const ChainJoint& joint) {
  const bool prismatic = joint.type == JointType::kPrismatic;
  const double lo = std::isfinite(joint.limits.lower) ? joint.limits.lower : (prismatic ? -0.5 : -M_PI);
  const double hi = std::isfinite(joint.limits.upper) ? joint.limits.upper : (prismatic ? 0.5 : M_PI);
  return {lo, hi};
}

// "0.04·link2.m", "- 0.2·link2.mx", "link1.Izz": one term of a combination.
std::string Term(double coefficient, const std::string& name, bool first) {
  const double magnitude = std::abs(coefficient);
  std::string out = first ? (coefficient < 0 ? "-" : "") : (coefficient < 0 ? " - " : " + ");
  char number[32];
  std::snprintf(number, sizeof number, "%.6g", magnitude);
  if (std::string(number) != "1") out += std::string(number) + "·";
  return out + name;
}

std::vector<int> AllColumns(int p) {
  std::vector<int> all(static_cast<std::size_t>(p));
  for (int k = 0; k < p; ++k) all[static_cast<std::size_t>(k)] = k;
  return all;
}

}  // namespace base_parameters_internal

bool BaseParameterOptions::IsValid(std::string* error) const {
  const auto fail = [&](const std::string& what) {
    *error = what;
    return false;
  };
  if (states < 0) return fail("states must be 0 (automatic) or positive");
  if (!(velocity_range > 0.0) || !std::isfinite(velocity_range))
    return fail("velocity_range must be positive and finite");
  if (!(acceleration_range > 0.0) || !std::isfinite(acceleration_range)) {
    return fail("acceleration_range must be positive and finite");
  }
  if (!(rank_tolerance > 0.0) || !(rank_tolerance < 1.0)) return fail("rank_tolerance must lie in (0, 1)");
  return true;
}

bool BaseParameters::Identifiable(int k) const {
  if (std::find(independent.begin(), independent.end(), k) == independent.end()) return false;
  return CombinationsOf(k).size() == 1 && (K.row(CombinationsOf(k)[0]).array() != 0.0).count() == 1;
}

std::vector<int> BaseParameters::CombinationsOf(int k) const {
  std::vector<int> rows;
  for (int r = 0; r < K.rows(); ++r) {
    if (K(r, k) != 0.0) rows.push_back(r);
  }
  return rows;
}

std::vector<std::string> BaseParameters::Warnings() const {
  std::vector<std::string> warnings;
  for (int k : unknowns) {
    if (Identifiable(k)) continue;
    const std::string name = "'" + standard_names[static_cast<std::size_t>(k)] + "'";
    const std::vector<int> rows = CombinationsOf(k);
    if (rows.empty()) {
      warnings.push_back(name + " is not identifiable: it has no effect on the joint torques");
      continue;
    }
    std::string through;
    for (std::size_t i = 0; i < rows.size(); ++i) {
      through += (i == 0 ? "" : (i + 1 == rows.size() ? " and " : ", ")) +
                 ("'" + names[static_cast<std::size_t>(rows[i])] + "'");
    }
    warnings.push_back(name + " is not identifiable: it enters only through " + through);
  }
  return warnings;
}

BaseParameters BaseParametersOfRegressor(const Eigen::MatrixXd& W, const std::vector<std::string>& names,
                                         const std::vector<int>& unknowns_in, double rank_tolerance) {
  const int p = static_cast<int>(W.cols());
  if (static_cast<int>(names.size()) != p) {
    throw std::invalid_argument("BaseParametersOfRegressor: " + std::to_string(names.size()) + " names for " +
                                std::to_string(p) + " columns");
  }
  BaseParameters out;
  out.standard_names = names;
  out.unknowns = unknowns_in.empty() ? base_parameters_internal::AllColumns(p) : unknowns_in;
  std::sort(out.unknowns.begin(), out.unknowns.end());
  out.unknowns.erase(std::unique(out.unknowns.begin(), out.unknowns.end()), out.unknowns.end());
  for (int k : out.unknowns) {
    if (k < 0 || k >= p)
      throw std::invalid_argument("BaseParametersOfRegressor: no standard parameter " + std::to_string(k));
  }
  const int u = static_cast<int>(out.unknowns.size());
  if (W.rows() < u) {
    throw std::invalid_argument("BaseParametersOfRegressor: " + std::to_string(W.rows()) + " rows for " +
                                std::to_string(u) + " unknowns");
  }
  // Step 1: QR with column pivoting of the unknowns' columns.
  Eigen::MatrixXd Wu(W.rows(), u);
  for (int c = 0; c < u; ++c) Wu.col(c) = W.col(out.unknowns[static_cast<std::size_t>(c)]);
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(Wu);
  const Eigen::MatrixXd R =
      qr.matrixR().topRows(std::min<Eigen::Index>(u, W.rows())).template triangularView<Eigen::Upper>();
  const double R00 = std::abs(R(0, 0));
  if (!(R00 > 0.0)) throw std::invalid_argument("BaseParametersOfRegressor: the regressor is zero");
  // Step 2: the rank, where |R_kk| falls below the tolerance (|R_kk| decreases along the pivots).
  out.rank_tolerance = rank_tolerance * R00;
  int r = 0;
  while (r < u && std::abs(R(r, r)) > out.rank_tolerance) ++r;
  out.smallest_independent = std::abs(R(r - 1, r - 1)) / R00;
  out.largest_dependent = r < u ? std::abs(R(r, r)) / R00 : 0.0;
  const Eigen::VectorXi perm = qr.colsPermutation().indices();
  for (int c = 0; c < r; ++c) out.independent.push_back(out.unknowns[static_cast<std::size_t>(perm(c))]);
  for (int c = r; c < u; ++c) out.dependent.push_back(out.unknowns[static_cast<std::size_t>(perm(c))]);
  // Step 3: B = R11⁻¹ R12, entries acting below the tolerance dropped (round-off of zero columns).
  // (No solve when every unknown is independent: Eigen's triangular solve reads coeff(0, 0) of
  // an empty right-hand side, which UBSan reports.)
  const Eigen::MatrixXd B = u > r ? Eigen::MatrixXd(R.topLeftCorner(r, r).triangularView<Eigen::Upper>().solve(
                                        R.topRightCorner(r, u - r)))
                                  : Eigen::MatrixXd(r, 0);
  out.K = Eigen::MatrixXd::Zero(r, p);
  for (int k = 0; k < r; ++k) out.K(k, out.independent[static_cast<std::size_t>(k)]) = 1.0;
  for (int d = 0; d < u - r; ++d) {
    const int column = out.dependent[static_cast<std::size_t>(d)];
    bool acts = false;
    for (int k = 0; k < r; ++k) {
      const double acting = std::abs(B(k, d)) * Wu.col(perm(k)).norm();
      if (acting > out.rank_tolerance) {
        out.K(k, column) = B(k, d);
        acts = true;
      }
    }
    if (!acts) out.no_effect.push_back(column);
  }
  std::sort(out.dependent.begin(), out.dependent.end());
  std::sort(out.no_effect.begin(), out.no_effect.end());
  // Step 4: the names, the independent member first, then the others in column order.
  for (int k = 0; k < r; ++k) {
    const int lead = out.independent[static_cast<std::size_t>(k)];
    std::string name = names[static_cast<std::size_t>(lead)];
    for (int c = 0; c < p; ++c) {
      if (c != lead && out.K(k, c) != 0.0)
        name += base_parameters_internal::Term(out.K(k, c), names[static_cast<std::size_t>(c)], false);
    }
    out.names.push_back(name);
  }
  return out;
}

BaseParameters FindBaseParameters(const Chain& chain, const Eigen::Vector3d& gravity, const RegressorOptions& regressor,
                                  const BaseParameterOptions& options) {
  std::string error;
  if (!regressor.IsValid(&error)) throw std::invalid_argument("FindBaseParameters: " + error);
  if (!options.IsValid(&error)) throw std::invalid_argument("FindBaseParameters: " + error);
  const int n = chain.dof();
  const int p = StandardParameterCount(n, regressor);
  const int states = options.states > 0 ? options.states : 4 * p / n + 20;
  std::mt19937 rng(options.seed);
  Eigen::MatrixXd W(static_cast<Eigen::Index>(states) * n, p);
  Eigen::VectorXd q(n), dq(n), ddq(n);
  for (int s = 0; s < states; ++s) {
    for (int j = 0; j < n; ++j) {
      const auto range = base_parameters_internal::PositionRange(chain.joints[static_cast<std::size_t>(j)]);
      q(j) = base_parameters_internal::UniformIn(rng, range.first, range.second);
      dq(j) = base_parameters_internal::UniformIn(rng, -options.velocity_range, options.velocity_range);
      ddq(j) = base_parameters_internal::UniformIn(rng, -options.acceleration_range, options.acceleration_range);
    }
    auto rows = W.middleRows(static_cast<Eigen::Index>(s) * n, n);
    if (n <= kMaxFixedDof) {
      JointTorqueRegressor<double, kMaxFixedDof>(chain, q, dq, ddq, gravity, regressor, &rows);
    } else {
      JointTorqueRegressor<double, Eigen::Dynamic>(chain, q, dq, ddq, gravity, regressor, &rows);
    }
  }
  return BaseParametersOfRegressor(W, StandardParameterNames(chain, regressor), options.unknowns,
                                   options.rank_tolerance);
}

}  // namespace scaratune
