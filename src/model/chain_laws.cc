// ChainControllerParams::IsValid's rules (chain_laws.h), on the gains' values.
#include "scaratune/model/chain_laws.h"

#include "core/options_check.h"

namespace scaratune {
namespace {

// One gain per joint, finite, positive (or non-negative).
bool GainsValid(const JointVector<double>& v, const std::string& name, bool positive, int n,
                const OptionsCheck& check) {
  if (v.size() != n) {
    return check.Fail(name, name + " has " + std::to_string(v.size()) + " entries for " + std::to_string(n) + " joints");
  }
  for (int i = 0; i < n; ++i) {
    if (!std::isfinite(v(i)) || !(positive ? v(i) > 0.0 : v(i) >= 0.0)) {
      return check.Fail(name + "/" + std::to_string(i),
                        name + " must be " + (positive ? "positive" : "non-negative") + " and finite", v(i));
    }
  }
  return true;
}

// a of n(n+1)/2 finite entries whose Md is positive definite.
bool MdValid(const ChainPchGains<double>& pch, int n, const OptionsCheck& check) {
  if (pch.a.size() != MdEntryCount(n)) {
    return check.Fail("pch/a", "pch/a has " + std::to_string(pch.a.size()) + " entries; Md's upper triangle for " +
                                   std::to_string(n) + " joints has n(n+1)/2 = " + std::to_string(MdEntryCount(n)));
  }
  for (int k = 0; k < pch.a.size(); ++k) {
    if (!std::isfinite(pch.a(k))) return check.Fail("pch/a/" + std::to_string(k), "pch/a must be finite", pch.a(k));
  }
  if (!IsMdPositiveDefinite(pch)) {
    std::string shown;
    for (int k = 0; k < pch.a.size(); ++k) shown += (k ? ", " : "") + ShownNumber(pch.a(k));
    return check.Fail("pch/a", "pch/a = [" + shown + "] (Md's upper triangle, row by row) is not positive definite");
  }
  return true;
}

}  // namespace

bool ChainControllerParamsValid(const ChainControllerParams<double>& c, std::string* error, std::string* field) {
  const OptionsCheck check(error, field);
  const bool uses_bs = c.type != ControllerType::kPch;
  const bool uses_pch = c.type != ControllerType::kBackstepping;
  const int n = c.dof();
  const std::string first = uses_bs ? "backstepping/k1" : "pch/KP";
  if (n < 1 || n > kMaxFixedDof) {
    return check.Fail(first, first + " has " + std::to_string(n) + " entries; expected one per joint, 1 to " +
                                 std::to_string(kMaxFixedDof) + " joints");
  }
  if (uses_bs) {
    if (!GainsValid(c.backstepping.k1, "backstepping/k1", true, n, check)) return false;
    if (!GainsValid(c.backstepping.k2, "backstepping/k2", true, n, check)) return false;
  }
  if (uses_pch) {
    if (!GainsValid(c.pch.KP, "pch/KP", true, n, check)) return false;
    if (!GainsValid(c.pch.KD, "pch/KD", false, n, check)) return false;
    if (!MdValid(c.pch, n, check)) return false;
  }
  if (c.type == ControllerType::kHybrid) {
    if (!(c.T_C > 0.0) || !std::isfinite(c.T_C)) return check.Fail("T_C", "T_C must be positive and finite", c.T_C);
    if (!(c.t1 >= 0.0) || !std::isfinite(c.t1)) return check.Fail("t1", "t1 must be non-negative and finite", c.t1);
    if (c.beta && (!(*c.beta > 0.0) || !std::isfinite(*c.beta))) {
      return check.Fail("beta", "beta must be positive and finite", *c.beta);
    }
  }
  return true;
}

}  // namespace scaratune
