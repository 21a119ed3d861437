// The distributions of uncertain parameters (uncertainty_options.h): CDF and
// inverse CDF, with optional truncation to [lower, upper]. A unit value u in
// (0, 1) from the sampling plan maps to
//   value = F⁻¹(F(lower) + u·(F(upper) − F(lower)))
// (F(lower) = 0, F(upper) = 1 where not truncated), so stratified unit
// samples (LHS, Sobol) stay stratified in the parameter's own distribution.
#pragma once

#include "scaratune/study/uncertainty_options.h"

namespace scaratune {

// Φ(z), the standard normal CDF.
double NormalCdf(double z);
// Φ⁻¹(p) for p in (0, 1): Acklam's rational approximation refined by one
// Halley step on erfc (relative error near 1e-15).
double NormalQuantile(double p);

// F(x) of the parameter's distribution without truncation.
double ParameterCdf(const UncertainParameter& p, double x);
// The truncated distribution's value at unit value u in (0, 1).
double ParameterValue(const UncertainParameter& p, double u);
// Probability mass the untruncated distribution puts on [lower, upper].
double TruncationMass(const UncertainParameter& p);

}  // namespace scaratune
