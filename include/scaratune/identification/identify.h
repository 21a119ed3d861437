// `scaratune identify` with "method": "inverse_dynamics": a study's
// identification block (study/identification_options.h) and its log
// (study/identification_data.h) to base-parameter estimates with their
// standard errors, as a list of named steps:
//  1. the log's sampling must be uniform (the filter's premise);
//  2. q, q̇ and q̈ through the zero-phase low-pass (filter.h): q̇ and q̈ as
//     the first and second derivatives of the filtered q, or, where the log
//     has dq columns, q̇ the filtered dq and q̈ its derivative (one
//     differentiation fewer, so less noise); τ is not filtered (its noise
//     stays white, least_squares.h);
//  3. the filter's edge samples dropped at each end (its start-up transient);
//  4. the base parameters of the robot with the requested unknowns
//     (base_parameters.h), the rest known at the URDF's values;
//  5. weighted least squares (least_squares.h), σ given or estimated.
// The Coulomb smoothing v_s is the study plant's coulomb_velocity (the plant
// that made the log, when it is a simulated one).
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "scaratune/identification/base_parameters.h"
#include "scaratune/identification/least_squares.h"
#include "scaratune/model/chain.h"
#include "scaratune/study/identification_data.h"
#include "scaratune/study/spec.h"

namespace scaratune {

struct IdentificationResult {
  std::vector<std::string> joints;    // the robot's joint names
  std::vector<std::string> unknowns;  // the requested standard parameters
  BaseParameters base;
  LeastSquaresResult fit;
  NoiseModel noise = NoiseModel::kEstimated;
  double cutoff_hz = 0.0;
  int order = 0;
  bool dq_logged = false;
  double sample_rate = 0.0;  // Hz
  int samples_logged = 0;
  int edge_samples = 0;  // dropped at each end
  int samples_used = 0;
  double wall_time_s = 0.0;  // of the steps above
};

// The steps above. Throws LogError (file and line) for a log the method
// cannot use: non-uniform sampling, fewer samples left after the filter's
// edges than unknowns, a log that leaves a base parameter unexcited;
// SpecError at /identification/filter/cutoff_hz for a cut-off at or above
// the log's Nyquist frequency.
IdentificationResult Identify(const Study& study, const Chain& robot, const IdentificationData& data);

// Reads the study's robot and log and identifies (the study must have an
// identification block: SpecError at /identification otherwise).
IdentificationResult IdentifyStudy(const Study& study);

}  // namespace scaratune
