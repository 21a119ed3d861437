// The study's "identification" block: what `scaratune identify` fits, from
// which log, with which robot (docs/reference/study-format.md).
//
// The robot is a URDF path (by default the plant's, plant.robot: the file as
// the vendor gives it, without the study's payload or links). The chain's
// joint and link names give the unknowns' names (model/regressor.h):
// "<link>.<m|mx|my|mz|Ixx|Ixy|Iyy|Ixz|Iyz|Izz>" and "<joint>.<Fv|Fc>".
#pragma once

#include <array>
#include <string>
#include <vector>

namespace scaratune {

enum class IdentificationMethod { kInverseDynamics, kOutputError };
const char* ToString(IdentificationMethod method);  // "inverse_dynamics", "output_error"
bool FromString(const std::string& text, IdentificationMethod* method);

struct IdentificationOptions {
  std::string data;        // the log CSV, as the study file gives it (relative to the study file)
  std::string robot;       // the URDF, likewise
  std::string data_path;   // `data` resolved against the study file's folder
  std::string robot_path;  // `robot` likewise
  // Standard parameter names, in the regressor's column order; the reader
  // expands a link name to its ten, a joint name to its Fv and Fc, "all" (the
  // default) to every one.
  std::vector<std::string> unknowns;
  IdentificationMethod method = IdentificationMethod::kInverseDynamics;
  double cutoff_hz = 10.0;  // the zero-phase filter's f_c (identification/filter.h)
  int order = 4;            // its Butterworth order per pass
  // σ_j per joint, N·m or N; empty: estimated from the residuals.
  std::vector<double> sigma;
  std::array<double, 3> gravity{{0.0, 0.0, -9.81}};  // a_g in the robot's root frame, m/s²

  // data and robot non-empty, method inverse_dynamics (output_error is not
  // yet implemented), cutoff_hz finite and positive, order in 1..8, every σ
  // finite and positive, gravity finite. The rules that need the robot (the
  // unknowns' names, σ's length) are the reader's.
  bool IsValid(std::string* error, std::string* field = nullptr) const;
};

}  // namespace scaratune
