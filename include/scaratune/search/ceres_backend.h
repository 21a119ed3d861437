// The Ceres backend of tuner.h: Levenberg–Marquardt with bounds on the unit
// cube on sampled tracking-error residuals r = √w_k · e_j(t_k) (and
// √(w w_k) · tau_j(t_k)), t_k uniform at sample_step plus 20 per decade from
// 0.1 µs, w_k trapezoid weights, so ½Σr² ≈ ½(ISE + w·control energy)
// (residuals.h); derivatives from ceres::Jet through the templated simulator.
// Each iteration's point is an evaluation of the study's own cost (journaled).
#pragma once

#include "scaratune/search/tuner.h"

namespace scaratune {

// Tune's Ceres path: the iterations' points into result->history, Ceres'
// summary into result->summary.
void TuneWithCeres(const Evaluator& evaluator, const TuningOptions& tuning, const TuneControl& control,
                   TuningResult* result);

}  // namespace scaratune
