#include "scaratune/identification/identify.h"

#include <chrono>
#include <cmath>
#include <stdexcept>

#include "scaratune/core/json_number.h"
#include "scaratune/identification/filter.h"
#include "scaratune/model/urdf.h"

namespace scaratune {

namespace {

std::string Text(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.6g", v);
  return text;
}

// Step 1: every interval within the filter's tolerance of the mean.
void CheckUniform(const IdentificationData& data, double tolerance) {
  const int N = data.samples();
  if (N < 2) return;
  const double mean = (data.t(N - 1) - data.t(0)) / (N - 1);
  for (int k = 1; k < N; ++k) {
    const double h = data.t(k) - data.t(k - 1);
    if (std::abs(h - mean) > tolerance * mean) {
      throw LogError(data.file, IdentificationData::LineOf(k),
                     "the sampling interval " + Text(h) + " s differs from the log's mean " + Text(mean) +
                         " s by more than " + Text(tolerance) + " of it; the derivative filter needs uniform samples");
    }
  }
}

// Steps 2 and 3: the samples the fit uses.
IdentificationSamples FilteredSamples(const Study& study, const IdentificationData& data,
                                      const DerivativeFilterOptions& filter, IdentificationResult* out) {
  const int N = data.samples();
  if (N < 8) {
    throw LogError(data.file, IdentificationData::LineOf(N - 1),
                   std::to_string(N) + " samples; the derivative filter needs at least 8");
  }
  const double rate = (N - 1) / (data.t(N - 1) - data.t(0));
  std::string error;
  if (!filter.IsValid(rate, &error)) {
    throw SpecError(study.file, "/identification/filter/cutoff_hz",
                    error + " (the log " + data.file + " is sampled at " + Text(rate) + " Hz)");
  }
  const FilteredLog position = DifferentiateLog(data.t, data.q, filter);
  IdentificationSamples all;
  all.q = position.q;
  if (data.has_dq()) {
    const FilteredLog rate_log = DifferentiateLog(data.t, data.dq, filter);
    all.dq = rate_log.q;
    all.ddq = rate_log.dq;
  } else {
    all.dq = position.dq;
    all.ddq = position.ddq;
  }
  out->sample_rate = rate;
  out->samples_logged = N;
  out->edge_samples = position.edge_samples;
  const int kept = N - 2 * position.edge_samples;
  const int needed = static_cast<int>(out->unknowns.size());
  if (kept < needed) {
    throw LogError(data.file, IdentificationData::LineOf(N - 1),
                   std::to_string(N) + " samples, of which " + std::to_string(std::max(kept, 0)) +
                       " remain after the filter's start-up (" + std::to_string(position.edge_samples) +
                       " at each end at " + Text(filter.cutoff) + " Hz), for " + std::to_string(needed) +
                       " unknowns: the log needs at least " + std::to_string(needed + 2 * position.edge_samples) +
                       " samples");
  }
  out->samples_used = kept;
  const int e = position.edge_samples;
  IdentificationSamples used;
  used.q = all.q.middleRows(e, kept);
  used.dq = all.dq.middleRows(e, kept);
  used.ddq = all.ddq.middleRows(e, kept);
  used.tau = data.tau.middleRows(e, kept);
  return used;
}

// The column indices of the requested parameters.
std::vector<int> UnknownColumns(const Chain& robot, const RegressorOptions& regressor,
                                const std::vector<std::string>& unknowns) {
  const std::vector<std::string> names = StandardParameterNames(robot, regressor);
  std::vector<int> out;
  for (const std::string& u : unknowns) {
    for (std::size_t k = 0; k < names.size(); ++k) {
      if (names[k] == u) out.push_back(static_cast<int>(k));
    }
  }
  return out;
}

}  // namespace

IdentificationResult Identify(const Study& study, const Chain& robot, const IdentificationData& data) {
  if (!study.identification) throw SpecError(study.file, "/identification", "missing; identify needs an \"identification\" block");
  const auto start = std::chrono::steady_clock::now();
  const IdentificationOptions& o = *study.identification;
  IdentificationResult out;
  out.joints = robot.JointNames();
  out.unknowns = o.unknowns;
  out.cutoff_hz = o.cutoff_hz;
  out.order = o.order;
  out.dq_logged = data.has_dq();
  DerivativeFilterOptions filter;
  filter.cutoff = o.cutoff_hz;
  filter.order = o.order;
  CheckUniform(data, filter.uniform_tolerance);                                  // step 1
  const IdentificationSamples samples = FilteredSamples(study, data, filter, &out);  // steps 2, 3
  RegressorOptions regressor;
  regressor.coulomb_velocity = study.plant.coulomb_velocity;
  const Eigen::Vector3d gravity(o.gravity[0], o.gravity[1], o.gravity[2]);
  BaseParameterOptions base_options;  // step 4
  base_options.unknowns = UnknownColumns(robot, regressor, o.unknowns);
  out.base = FindBaseParameters(robot, gravity, regressor, base_options);
  LeastSquaresOptions fit;  // step 5
  out.noise = o.sigma.empty() ? NoiseModel::kEstimated : NoiseModel::kGiven;
  fit.noise = out.noise;
  fit.sigma = o.sigma;
  try {
    out.fit = FitBaseParameters(robot, gravity, regressor, out.base, samples, fit);
  } catch (const std::invalid_argument& e) {
    throw LogError(data.file, 0, e.what());
  }
  out.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

IdentificationResult IdentifyStudy(const Study& study) {
  if (!study.identification) throw SpecError(study.file, "/identification", "missing; identify needs an \"identification\" block");
  Chain robot;
  try {
    robot = ReadUrdfChain(study.identification->robot_path);
  } catch (const RobotError& e) {
    throw SpecError(study.file, "/identification/robot", e.what());
  }
  const IdentificationData data = ReadIdentificationData(study.identification->data_path, robot);
  return Identify(study, robot, data);
}

}  // namespace scaratune
