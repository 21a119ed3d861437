// Robustness runs (robustness.h) and their report (robustness_report.h): a
// metric that is a known monotone function of an uncertain load has that
// function's quantiles; results do not depend on the number of threads; the
// CLI writes the documented files and rejects a study without the block.
#include "scaratune/evaluation/robustness.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <map>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include "scaratune/evaluation/runs.h"
#include "scaratune/outputs/robustness_report.h"
#include "scaratune/uncertainty/statistics.h"
#include "settled_error.h"
#include "test_util.h"

namespace scaratune {
namespace robustness_test {

using nlohmann::json;

using scaratune_test::SettledError;

json LoadStudy(long samples, const char* sampling) {
  json doc = json::parse(R"({
    "simulation": {"duration": 0.5, "rtol": 1e-10, "atol": 1e-13},
    "scenarios": [{"name": "load", "reference": {"type": "step", "target": [1, 1]},
                   "disturbances": [{"joint": 1, "start": 0, "torque": 1.0}]}],
    "controllers": [{"name": "bs", "type": "backstepping", "k1": [100, 100], "k2": [1000, 1000]}],
    "uncertainty": {"seed": 3, "parameters": [
      {"path": "/scenarios/0/disturbances/0/torque", "distribution": "uniform", "min": 0.5, "max": 1.5}]}})");
  doc["uncertainty"]["samples"] = samples;
  doc["uncertainty"]["sampling"] = sampling;
  return doc;
}

// The load d ~ lognormal(0, 0.5) truncated to [0.5, 3]: skewed, so the mean of
// the error (near e at d = 1.1) is far from its median (e at d = 1) and the worst
// (d near 3) far from p95 (d near 2.1). Its inverse CDF, written here with
// std::erfc and bisection (not distributions.h): d(u) = exp(0.5 z),
// Φ(z) = Φ(z_lo) + u (Φ(z_hi) − Φ(z_lo)), z_lo = ln(0.5)/0.5, z_hi = ln(3)/0.5.
double SkewedLoad(double u) {
  const auto cdf = [](double z) { return 0.5 * std::erfc(-z / std::sqrt(2.0)); };
  const double lo = cdf(std::log(0.5) / 0.5), hi = cdf(std::log(3.0) / 0.5);
  const double target = lo + u * (hi - lo);
  double a = std::log(0.5) / 0.5, b = std::log(3.0) / 0.5;
  for (int i = 0; i < 200; ++i) {
    const double m = 0.5 * (a + b);
    (cdf(m) < target ? a : b) = m;
  }
  return std::exp(0.5 * 0.5 * (a + b));
}

TEST(Robustness, SteadyStateErrorUnderASkewedLoadHasTheMappedOrderStatistics) {
  const long n = 100;
  json doc = LoadStudy(n, "lhs");
  doc["uncertainty"]["parameters"][0] = {{"path", "/scenarios/0/disturbances/0/torque"}, {"distribution", "lognormal"},
                                         {"mu", 0.0}, {"sigma", 0.5}, {"lower", 0.5}, {"upper", 3.0}};
  const Study study = ParseStudy(doc, "load.json");
  const SampleSet samples(study);
  const RobustnessResult result = RunRobustness(study, samples, RobustnessOptions{});
  const json report = RobustnessJson(study, samples, result);
  ASSERT_EQ(report["runs"].size(), 1u);
  const json& run = report["runs"][0];
  EXPECT_EQ(run["failures"]["total"], 0);
  const Eigen::Vector2d qd(1.0, 1.0);
  for (int j = 0; j < 2; ++j) {
    SCOPED_TRACE("joint " + std::to_string(j + 1));
    const auto error = [&](double u) { return std::abs(SettledError(SkewedLoad(u), 1e5, qd)(j)); };
    const json& s = run["statistics"]["steady_state_error"][j];
    ASSERT_EQ(s["count"], n);
    // LHS puts exactly one unit value in each [k/N, (k+1)/N), so the k-th smallest
    // lies there; the error rises with the load, so every order statistic of the
    // error lies in [error(k/N), error((k+1)/N)], a type-7 quantile at h = (N − 1)p
    // in [error(h/N), error((h + 1)/N)], and the mean between the means of the
    // strata's ends. The rest (1e-9 relative) is the solver's (rtol 1e-10).
    const auto bounds = [&](double u_lo, double u_hi) { return std::make_pair(error(u_lo), error(u_hi)); };
    std::map<std::string, std::pair<double, double>> expected;
    for (const auto& [key, p] : {std::pair<const char*, double>{"p5", 0.05}, {"p50", 0.5}, {"p95", 0.95}}) {
      const double h = (n - 1) * p;
      expected[key] = bounds(h / n, (h + 1) / n);
    }
    expected["min"] = bounds(0.0, 1.0 / n);
    expected["max"] = bounds((n - 1.0) / n, 1.0);
    double mean_lo = 0.0, mean_hi = 0.0;
    for (long k = 0; k < n; ++k) {
      mean_lo += error(static_cast<double>(k) / n) / n;
      mean_hi += error(static_cast<double>(k + 1) / n) / n;
    }
    expected["mean"] = {mean_lo, mean_hi};
    for (const auto& [key, range] : expected) {
      const double got = s[key].get<double>(), slack = 1e-9 * range.second;
      EXPECT_GE(got, range.first - slack) << key;
      EXPECT_LE(got, range.second + slack) << key;
    }
    // The ranges are apart: a median that is the mean, or a p95 that is the worst, fails.
    EXPECT_LT(expected["p50"].second, expected["mean"].first);
    EXPECT_LT(expected["p95"].second, expected["max"].first);
  }
  // The load drives the error: rank correlation 1 on joint 1 (monotone), SRC near 1 (affine to 1e-3).
  bool found = false;
  for (const json& e : run["sensitivity"]) {
    if (e["metric"] == "steady_state_error" && e["joint"] == 1) {
      found = true;
      EXPECT_NEAR(e["spearman"].get<double>(), 1.0, 1e-12);
      EXPECT_NEAR(e["src"].get<double>(), 1.0, 1e-3);
    }
  }
  EXPECT_TRUE(found);
}

// constraint_yield by hand: d = 0.5 + u ~ U(0.5, 1.5) on 10 LHS samples, one u in
// each [k/10, (k+1)/10); e_1 rises and e_2 rises in magnitude with d
// (settled_error.h), so "e_1 ≤ e_1(1.2)" holds for the 7 samples with u < 0.7,
// "e_2 ≥ |e_2(0.8)|" for the 7 with u > 0.3, and both for the 4 with 0.3 < u < 0.7:
// yields 0.7 and 0.4, whatever the jitter (each sample is checked to lie off the
// two boundaries by more than the solver's error).
TEST(Robustness, ConstraintYieldIsTheHandCountedShareOfSamples) {
  const Eigen::Vector2d qd(1.0, 1.0);
  const auto e = [&](double d, int j) { return std::abs(SettledError(d, 1e5, qd)(j)); };
  json doc = LoadStudy(10, "lhs");
  doc["tuning"] = {{"parameters", json::array({{{"path", "/controllers/0/k1/0"}, {"lower", 10}, {"upper", 1000}}})},
                   {"objective", json::array({{{"metric", "steady_state_error"}, {"joint", 1}}})},
                   {"constraints", json::array({{{"metric", "steady_state_error"}, {"joint", 1}, {"max", e(1.2, 0)}}})}};
  const auto yield = [&](const json& d) {
    const Study study = ParseStudy(d, "yield.json");
    const SampleSet samples(study);
    for (std::size_t i = 0; i < samples.size(); ++i) {
      const double load = samples.values(i)[0];
      EXPECT_GT(std::min(std::abs(load - 1.2), std::abs(load - 0.8)), 1e-6) << "sample " << i << " on a boundary";
    }
    return RobustnessJson(study, samples, RunRobustness(study, samples, RobustnessOptions{}))["runs"][0]["constraint_yield"];
  };
  EXPECT_EQ(yield(doc), 0.7);
  doc["tuning"]["constraints"].push_back({{"metric", "steady_state_error"}, {"joint", 2}, {"min", e(0.8, 1)}});
  EXPECT_EQ(yield(doc), 0.4);
  doc["tuning"].erase("constraints");
  EXPECT_TRUE(yield(doc).is_null()) << "no constraint, no yield";
}

TEST(Robustness, LhsEstimatesTheMeanWithLessSpreadThanRandomSampling) {
  // Mean steady-state error of joint 1 over N = 16 samples, for 20 seeds each.
  std::map<std::string, std::vector<double>> means;
  for (const char* plan : {"lhs", "random"}) {
    for (int seed = 1; seed <= 20; ++seed) {
      json doc = LoadStudy(16, plan);
      doc["uncertainty"]["seed"] = seed;
      doc["simulation"]["rtol"] = 1e-7;
      const Study study = ParseStudy(doc, "load.json");
      const SampleSet samples(study);
      const json r = RobustnessJson(study, samples, RunRobustness(study, samples, RobustnessOptions{}));
      means[plan].push_back(r["runs"][0]["statistics"]["steady_state_error"][0]["mean"].get<double>());
    }
  }
  const double sd_lhs = Summarize(means["lhs"]).std, sd_random = Summarize(means["random"]).std;
  const auto shown = [](double v) {
    std::ostringstream out;
    out.precision(3);
    out << v;
    return out.str();
  };
  RecordProperty("sd_lhs", shown(sd_lhs));
  RecordProperty("sd_random", shown(sd_random));
  // For a near-affine metric LHS's error is O(N^-3/2) against random's N^-1/2.
  EXPECT_LT(sd_lhs, 0.2 * sd_random) << "lhs " << sd_lhs << ", random " << sd_random;
}

json NoisyStudy() {
  return json::parse(R"({
    "simulation": {"duration": 0.3},
    "scenarios": [{"name": "s", "reference": {"type": "step"}, "sample_time": 0.001, "torque_limit": 20,
                   "sensor": {"noise_std": [2e-5, 2e-5], "resolution": [4.8e-5, 4.8e-5], "velocity": "difference",
                              "seed": 5}}],
    "controllers": [{"name": "slow", "type": "backstepping", "k1": [20, 20], "k2": [50, 50]},
                    {"name": "h", "type": "hybrid", "backstepping": {"k1": [20, 20], "k2": [50, 50]},
                     "pch": {"KP": [2, 2], "KD": [0.5, 0.5], "a": [0.07, 0.03, 0.03]}}],
    "uncertainty": {"samples": 6, "sampling": "sobol", "seed": 9, "parameters": [
      {"path": "/plant/inertia_scale", "distribution": "normal", "mean": 1.0, "std": 0.1, "lower": 0.8, "upper": 1.2},
      {"path": "/scenarios/0/sensor/noise_std/0", "distribution": "uniform", "min": 0, "max": 1e-4}]}})");
}

TEST(Robustness, SameSamplesAndResultsOnOneAndTwoThreads) {
  const Study study = ParseStudy(NoisyStudy(), "noisy.json");
  const SampleSet samples(study);
  RobustnessOptions one, two;
  one.threads = 1;
  two.threads = 2;
  const RobustnessResult a = RunRobustness(study, samples, one);
  const RobustnessResult b = RunRobustness(study, samples, two);
  const std::string csv = SamplesCsv(study, samples, a);
  EXPECT_EQ(csv, SamplesCsv(study, samples, b));
  EXPECT_EQ(scaratune_test::Lines(csv).size(), 1 + 6 * 2u);
}

// The noise is keyed by the sample index (uncertainty.h, sensor.h): the uncertain
// parameter is the inertia of a second scenario, so the noisy scenario's runs of
// two samples differ in nothing but the index, and still see other noise; sample
// 0's is the nominal study's (its index is 0 too), bit for bit.
TEST(Robustness, NoiseIsKeyedByTheSampleIndexAlone) {
  json doc = NoisyStudy();
  doc["scenarios"].push_back({{"name", "quiet"}, {"reference", {{"type", "step"}}}});
  doc["controllers"].erase(1);
  doc["uncertainty"] = {{"samples", 3}, {"seed", 9}, {"parameters", json::array({
      {{"path", "/scenarios/1/plant/inertia_scale"}, {"distribution", "uniform"}, {"min", 0.8}, {"max", 1.2}}})}};
  const Study study = ParseStudy(doc, "keyed.json");
  const SampleSet samples(study);
  ASSERT_NE(samples.values(0), samples.values(1));
  const RobustnessResult r = RunRobustness(study, samples, RobustnessOptions{});
  ASSERT_EQ(r.runs.size(), 2u);
  ASSERT_EQ(r.runs[0].scenario, 0u);
  const std::vector<SampleOutcome>& noisy = r.runs[0].samples;
  for (const SampleOutcome& o : noisy) ASSERT_TRUE(o.metrics) << o.status << ": " << o.message;
  for (int j = 0; j < 2; ++j) {
    EXPECT_NE(noisy[0].metrics->joints[j].iae, noisy[1].metrics->joints[j].iae) << "joint " << j + 1;
    EXPECT_NE(noisy[1].metrics->joints[j].iae, noisy[2].metrics->joints[j].iae) << "joint " << j + 1;
  }
  const std::vector<RunRecord> nominal = SimulateStudy(study, 1);
  ASSERT_TRUE(nominal[0].metrics);
  EXPECT_EQ(nominal[0].scenario, 0u);
  for (int j = 0; j < 2; ++j) {
    EXPECT_EQ(noisy[0].metrics->joints[j].iae, nominal[0].metrics->joints[j].iae) << "joint " << j + 1;
    EXPECT_EQ(noisy[0].metrics->joints[j].max_abs_error, nominal[0].metrics->joints[j].max_abs_error);
  }
}

class RobustnessCli : public scaratune_test::CliTest {};

TEST_F(RobustnessCli, WritesTheDocumentedFilesAndComparesTwoResults) {
  Write("noisy.json", NoisyStudy().dump(2));
  const scaratune_test::CliResult r = Run("robustness noisy.json --out out --threads 2");
  ASSERT_EQ(r.code, 0) << r.err;
  const json doc = json::parse(scaratune_test::ReadText(dir_ + "/out/robustness.json"));
  for (const char* key : {"name", "samples", "sampling", "seed", "parameters", "runs", "provenance"}) {
    EXPECT_TRUE(doc.contains(key)) << key;
  }
  EXPECT_EQ(doc["parameters"], json::array({"/plant/inertia_scale", "/scenarios/0/sensor/noise_std/0"}));
  const json& run = doc["runs"][0];
  for (const char* key : {"scenario", "controller", "failures", "failure_rate", "constraint_yield", "statistics", "sensitivity"}) {
    EXPECT_TRUE(run.contains(key)) << key;
  }
  for (const char* key : {"mean", "std", "min", "p5", "p50", "p95", "max"}) {
    EXPECT_TRUE(run["statistics"]["iae"][0].contains(key)) << key;
    EXPECT_TRUE(run["statistics"]["control_energy"].contains(key)) << key;
  }
  const std::string header = scaratune_test::Lines(scaratune_test::ReadText(dir_ + "/out/samples.csv"))[0];
  EXPECT_EQ(header.rfind("sample,scenario,controller,status,/plant/inertia_scale,/scenarios/0/sensor/noise_std/0,rise_time_1,rise_time_2,", 0), 0u) << header;
  EXPECT_NE(header.find(",control_energy"), std::string::npos);
  // The same samples on one thread: the same files but for the wall time.
  ASSERT_EQ(Run("robustness noisy.json --out out1 --threads 1").code, 0);
  EXPECT_EQ(scaratune_test::ReadText(dir_ + "/out/samples.csv"), scaratune_test::ReadText(dir_ + "/out1/samples.csv"));
  const scaratune_test::CliResult c = Run("compare out/robustness.json out1/robustness.json --out cmp");
  ASSERT_EQ(c.code, 0) << c.err;
  EXPECT_NE(c.out.find("p95"), std::string::npos) << c.out;
  EXPECT_TRUE(std::filesystem::exists(dir_ + "/cmp/compare.json"));
  // One result and one study: an error.
  EXPECT_EQ(Run("compare out/robustness.json noisy.json").code, 2);
}

// Numbers within rtol of each other, everything else equal (wall_time_s and provenance aside).
void ExpectSameJson(const json& got, const json& want, double rtol, const std::string& at = "") {
  if (want.is_number() && got.is_number()) {
    const double a = got.get<double>(), b = want.get<double>();
    EXPECT_LE(std::abs(a - b), rtol * std::max(std::abs(a), std::abs(b))) << at << ": " << a << " vs " << b;
    return;
  }
  ASSERT_EQ(got.type(), want.type()) << at;
  if (want.is_object()) {
    for (const auto& [key, value] : want.items()) {
      if (key == "wall_time_s" || key == "provenance") continue;
      ASSERT_TRUE(got.contains(key)) << at << "/" << key;
      ExpectSameJson(got[key], value, rtol, at + "/" + key);
    }
    EXPECT_EQ(got.size(), want.size()) << at;
  } else if (want.is_array()) {
    ASSERT_EQ(got.size(), want.size()) << at;
    for (std::size_t i = 0; i < want.size(); ++i) ExpectSameJson(got[i], want[i], rtol, at + "/" + std::to_string(i));
  } else {
    EXPECT_EQ(got, want) << at;
  }
}

// The pinned noisy study (data/regression/robustness/README.md): robustness.json and
// samples.csv as recorded, to 1e-9 relative (the timing and provenance fields
// aside); the parameter columns of samples.csv are checked against SciPy's
// quantiles by tests/stochastic_goldens.py (ctest stochastic_goldens.check).
TEST_F(RobustnessCli, PinnedNoisyStudyGivesItsRecordedFiles) {
  const std::string pinned = std::string(SCARATUNE_SOURCE_DIR) + "/data/regression/robustness/";
  const scaratune_test::CliResult r =
      Run("robustness " + scaratune_test::Quote(pinned + "noisy_study.json") + " --out out --threads 2");
  ASSERT_EQ(r.code, 0) << r.err;
  ExpectSameJson(json::parse(scaratune_test::ReadText(dir_ + "/out/robustness.json")),
                 json::parse(scaratune_test::ReadText(pinned + "robustness.json")), 1e-9);
  const std::vector<std::string> got = scaratune_test::Lines(scaratune_test::ReadText(dir_ + "/out/samples.csv"));
  const std::vector<std::string> want = scaratune_test::Lines(scaratune_test::ReadText(pinned + "samples.csv"));
  ASSERT_EQ(got.size(), want.size());
  ASSERT_EQ(got[0], want[0]);
  for (std::size_t i = 1; i < want.size(); ++i) {
    const std::vector<std::string> a = scaratune_test::Split(got[i], ','), b = scaratune_test::Split(want[i], ',');
    ASSERT_EQ(a.size(), b.size()) << "line " << i + 1;
    for (std::size_t k = 0; k < b.size(); ++k) {
      char* end = nullptr;
      const double x = std::strtod(b[k].c_str(), &end);
      if (b[k].empty() || *end != '\0') {
        EXPECT_EQ(a[k], b[k]) << "line " << i + 1 << ", field " << k + 1;
      } else {
        const double y = std::strtod(a[k].c_str(), nullptr);
        EXPECT_LE(std::abs(x - y), 1e-9 * std::max(std::abs(x), std::abs(y))) << "line " << i + 1 << ", field " << k + 1;
      }
    }
  }
}

TEST_F(RobustnessCli, BadInputExitsTwoNamingThePointer) {
  json doc = NoisyStudy();
  doc.erase("uncertainty");
  Write("plain.json", doc.dump());
  scaratune_test::CliResult r = Run("robustness plain.json --out out");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("plain.json: /uncertainty"), std::string::npos) << r.err;
  doc = NoisyStudy();
  doc["uncertainty"]["parameters"][0]["path"] = "/controllers/1/T_C";
  Write("gain.json", doc.dump());
  r = Run("robustness gain.json --out out");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("gain.json: /uncertainty/parameters/0/path"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir_ + "/out"));
  Write("noisy.json", NoisyStudy().dump());
  EXPECT_EQ(Run("robustness noisy.json --out out --threads -1").code, 2);
  EXPECT_EQ(Run("robustness noisy.json --out out --max-samples 0").code, 2);
  EXPECT_FALSE(std::filesystem::exists(dir_ + "/out"));
  ASSERT_EQ(Run("robustness noisy.json --out small --max-samples 2").code, 0);
  EXPECT_EQ(json::parse(scaratune_test::ReadText(dir_ + "/small/robustness.json"))["samples"], 2);
  EXPECT_EQ(Run("simulate noisy.json --out out --threads x").code, 2);
}

}  // namespace robustness_test
}  // namespace scaratune
