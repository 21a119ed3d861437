// Links scaratune::scaratune from an install prefix and checks one result known
// in closed form: with the exact model, backstepping (paper Eq. (21)) from rest
// to a unit step makes e1' = −k1 e1 + e2, e2' = −k2 e2 with e1(0) = −1 and
// e2(0) = −k1, so e1 < 0 throughout and IAE = ∫|e1| dt = 1/k1 + 1/k2.
#include <cmath>
#include <cstdio>
#include <vector>

#include <nlohmann/json.hpp>

#include "scaratune/evaluation/runs.h"
#include "scaratune/study/spec.h"

int main() {
  const double k1 = 1000.0, k2 = 200000.0;
  const nlohmann::json document = {
      {"name", "consumer"},
      {"simulation", {{"duration", 0.05}, {"rtol", 1e-9}, {"atol", 1e-12}}},
      {"scenarios", {{{"name", "step"}, {"reference", {{"type", "step"}, {"target", {1.0, 1.0}}}}}}},
      {"controllers", {{{"type", "backstepping"}, {"k1", {k1, k1}}, {"k2", {k2, k2}}}}}};
  const scaratune::Study study = scaratune::ParseStudy(document, "<consumer>");
  const std::vector<scaratune::RunRecord> runs = scaratune::SimulateStudy(study, 1);
  if (runs.size() != 1 || !runs[0].metrics) {
    std::fprintf(stderr, "consumer: the run failed: %s\n", runs.empty() ? "no runs" : runs[0].result.message.c_str());
    return 1;
  }
  const double expected = 1.0 / k1 + 1.0 / k2;
  int failures = 0;
  for (int j = 0; j < 2; ++j) {
    const double iae = runs[0].metrics->joints[j].iae;
    const bool ok = std::abs(iae - expected) <= 1e-6 * expected;
    std::printf("joint %d: IAE %.9g, closed form %.9g: %s\n", j + 1, iae, expected, ok ? "ok" : "MISMATCH");
    failures += ok ? 0 : 1;
  }
  return failures == 0 ? 0 : 1;
}
