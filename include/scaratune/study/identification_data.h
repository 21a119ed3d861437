// The identification log `identify` reads (docs/reference/output-files.md):
// a CSV whose first line names the columns, one sample per line after it.
//
// Columns by header name, in any order: t (s), q1..qn, tau1..taun and,
// optionally, dq1..dqn, with n the robot's joint count; instead of the index
// a column may carry the URDF joint's name: q_<joint>, tau_<joint>,
// dq_<joint>. Other columns are ignored (a logger's extra channels).
//
// Every fault throws LogError naming the file and the line (1 the header):
// a missing column (or one given twice), a joint count other than the
// robot's, a line with another number of fields than the header, a field that
// is not a number, a NaN or infinity, a time that does not increase, no
// samples. Units: rad, rad/s, N·m for revolute joints; m, m/s, N for prismatic.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "scaratune/model/chain.h"

namespace scaratune {

// A bad log: what() is "<file>:<line>: <message>" (no line part for 0). The CLI exits 2.
class LogError : public std::runtime_error {
 public:
  LogError(const std::string& file, int line, const std::string& message);
  const std::string& file() const { return file_; }
  int line() const { return line_; }

 private:
  std::string file_;
  int line_;
};

struct IdentificationData {
  std::string file;
  Eigen::VectorXd t;     // N
  Eigen::MatrixXd q;     // N × n
  Eigen::MatrixXd tau;   // N × n
  Eigen::MatrixXd dq;    // N × n, or 0 × 0 without dq columns
  bool has_dq() const { return dq.rows() > 0; }
  int samples() const { return static_cast<int>(t.size()); }
  // The file line of sample k (0-based): the header is line 1.
  static int LineOf(int k) { return k + 2; }
};

// Parses CSV `text` for a robot of `chain`'s joints; `file` names it in errors.
IdentificationData ParseIdentificationData(const std::string& text, const Chain& chain, const std::string& file);

// Reads the file at `path` (LogError if it cannot be read).
IdentificationData ReadIdentificationData(const std::string& path, const Chain& chain);

}  // namespace scaratune
