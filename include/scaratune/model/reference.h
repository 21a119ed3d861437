// Joint references qd(t) with their first two derivatives.
//  - step:   qd = target (constant; the initial state makes the step)
//  - cosine: qd = offset − amplitude·cos(ω t)   (paper Sec. V.B tracking:
//            offset = amplitude = (1, 0.5), ω = π)
#pragma once

#include <array>
#include <cmath>
#include <string>

#include "scaratune/core/scalar.h"

namespace scaratune {

enum class ReferenceType { kStep, kCosine };
const char* ToString(ReferenceType type);
bool FromString(const std::string& name, ReferenceType* type);

struct ReferenceOptions {
  ReferenceType type = ReferenceType::kStep;
  std::array<double, 2> target{1.0, 1.0};     // rad, step
  std::array<double, 2> offset{1.0, 0.5};     // rad, cosine
  std::array<double, 2> amplitude{1.0, 0.5};  // rad, cosine
  double omega = M_PI;                        // rad/s, cosine

  // The rules of the type's fields (finite angles, ω > 0); *field "omega",
  // "target/1", ... as the library's IsValid report (Simulate checks it).
  bool IsValid(std::string* error, std::string* field = nullptr) const;
};

struct ReferenceSample {
  Eigen::Vector2d qd, dqd, ddqd;
};

inline ReferenceSample EvaluateReference(const ReferenceOptions& ref, double t) {
  ReferenceSample s;
  if (ref.type == ReferenceType::kStep) {
    s.qd << ref.target[0], ref.target[1];
    s.dqd.setZero();
    s.ddqd.setZero();
  } else {
    const double c = std::cos(ref.omega * t);
    const double sn = std::sin(ref.omega * t);
    for (int j = 0; j < 2; ++j) {
      s.qd(j) = ref.offset[j] - ref.amplitude[j] * c;
      s.dqd(j) = ref.amplitude[j] * ref.omega * sn;
      s.ddqd(j) = ref.amplitude[j] * ref.omega * ref.omega * c;
    }
  }
  return s;
}

}  // namespace scaratune
