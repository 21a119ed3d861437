// The base parameters of a chain: the combinations of its standard
// parameters (regressor.h) that the joint torques determine.
//
// Many standard parameters never act on the joints alone: a SCARA's second
// mass m2 moves joint 1 only as m2 l1² beside link 1's Izz, and link 1's
// Ixx not at all. The columns of the regressor Y (stacked over states) that
// are linear combinations of others are found by a QR decomposition with
// column pivoting (Gautier, "Numerical calculation of the base inertial
// parameters of robots", J. Robotic Systems 8(4), 1991; ICRA 1990):
//     W P = Q [R11 R12; 0 R22],  |diag R22| ≤ tolerance · |R(0,0)|,
// so that, with b the r independent (pivoted-first) columns and d the rest,
//     W_d = W_b B,  B = R11⁻¹ R12,  and  W π = W_b (π_b + B π_d) = W_b β.
// The base parameters are β = K π with K(:, b) = 1 and K(:, d) = B (K has a
// column per standard parameter; a known, i.e. not requested, parameter has a
// zero column: its torque is subtracted from the log before the fit).
//
// W is the regressor at random states (structural identifiability: what a
// rich enough motion could determine), not the log's: whether a log excites
// every base parameter is the fit's condition number (least_squares.h).
// Which columns are independent follows the pivoting on the unscaled columns,
// so a combination is named after its largest-acting member: the SCARA's
// first base parameter is "link1.Izz + 0.04·link2.m" (l1² = 0.04 m²).
//
// Rank tolerance: a column is dependent when its remaining norm |R_kk| is
// below rank_tolerance · |R_00| (default 1e-9: on the shipped robots, with
// friction, the largest dependent |R_kk| is 4e-16 of R_00 (round-off) and the
// smallest independent one 0.029; `smallest_independent` and
// `largest_dependent` report the two, so a user sees how clear the decision
// was). The six-axis ur5_like.urdf has 36 base inertial parameters of 60,
// planar3.urdf 9 of 30, the paper SCARA 4 of 20; each joint's Fv and Fc are
// base parameters of their own.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "scaratune/model/chain.h"
#include "scaratune/model/regressor.h"

namespace scaratune {

struct BaseParameterOptions {
  int states = 0;  // random states stacked; 0: 4 p / n + 20 for p standard parameters
  unsigned seed = 29;
  // State ranges: positions within the joint limits where finite, else
  // [−π, π] rad (revolute) or [−0.5, 0.5] m (prismatic); rates and
  // accelerations uniform in ±velocity_range, ±acceleration_range.
  double velocity_range = 2.0;
  double acceleration_range = 5.0;
  double rank_tolerance = 1e-9;  // relative to |R_00|, see the top
  // Indices of the requested (unknown) standard parameters; empty: all of them.
  std::vector<int> unknowns;

  bool IsValid(std::string* error) const;
};

struct BaseParameters {
  std::vector<std::string> standard_names;  // p names (StandardParameterNames)
  std::vector<int> unknowns;                // requested standard parameters, ascending
  std::vector<int> independent;             // r columns b, in pivot order
  std::vector<int> dependent;               // the other unknowns d, ascending
  std::vector<int> no_effect;               // unknowns whose column is zero (part of dependent)
  Eigen::MatrixXd K;                        // r x p: β = K π
  std::vector<std::string> names;           // r readable combinations, "link1.Izz + 0.04·link2.m"
  double rank_tolerance = 0.0;              // the absolute threshold used on |R_kk|
  double smallest_independent = 0.0;        // min |R_kk| kept, over |R_00|
  double largest_dependent = 0.0;           // max |R_kk| dropped, over |R_00| (0 if none)

  int rank() const { return static_cast<int>(independent.size()); }

  // β = K π.
  Eigen::VectorXd Values(const Eigen::VectorXd& pi) const { return K * pi; }

  // Whether standard parameter k is identifiable alone: e_k lies in the row
  // space of K, i.e. k is independent and no dependent parameter joins its
  // combination.
  bool Identifiable(int k) const;

  // The rows of K (base parameters) in which standard parameter k appears.
  std::vector<int> CombinationsOf(int k) const;

  // One line per requested standard parameter that is not identifiable alone:
  // "'link2.m' is not identifiable: it enters only through
  // 'link1.Izz + 0.04·link2.m'", or "... has no effect on the joint torques".
  std::vector<std::string> Warnings() const;
};

// The base parameters of `chain` under gravity a_g, from the regressor at
// random states. Throws std::invalid_argument on invalid options (naming the
// field) or an unknown index out of range.
BaseParameters FindBaseParameters(const Chain& chain, const Eigen::Vector3d& gravity,
                                  const RegressorOptions& regressor = {}, const BaseParameterOptions& options = {});

// The same from a given stacked regressor W (rows: samples × joints, columns:
// the standard parameters named `names`), e.g. a log's.
BaseParameters BaseParametersOfRegressor(const Eigen::MatrixXd& W, const std::vector<std::string>& names,
                                         const std::vector<int>& unknowns, double rank_tolerance);

}  // namespace scaratune
